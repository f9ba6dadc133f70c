"""Layout: a hand that a move phase places without a stroke of its own reaches its place before
the other hand's stroke starts (solve/layout.py ``_settled``), and stays there while it moves."""

from __future__ import annotations

import numpy as np

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance.gltfread import read_gltf_file
from slcompile.conformance.view import Body, SignView, pose_views, read_sign
from slcompile.solve.layout import _settled
from slcompile.syntax import parse

CAROSEL = ("M543x634S2ff00482x483S13410520x477S13418456x477S10014495x554S10018495x604"
           "S2b700518x582S2b704461x582")
"""sgn4 CAROSEL: both hands at the temples, then the left index placed low (symbol 4, no arrow)
while the right index moves down and circles (the arrows)."""


def test_settled_takes_the_placed_joints_and_keeps_the_others():
    last = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    placed = np.tile([0.0, 1.0, 0.0, 0.0], (3, 1))
    lead = _settled(last, placed, np.array([False, True, False]))
    assert np.allclose(lead[1], placed[1]) and np.allclose(lead[[0, 2]], last[[0, 2]])


def test_a_hand_placed_in_a_move_is_there_when_the_move_starts():
    glb = compile_to_gltf([parse(CAROSEL)], avatar=choose_avatar("man"), mesh=False).gltf.glb()
    file = read_gltf_file(glb)
    body = Body.of(file)
    animation = file.animations[0]
    view = SignView(body, animation, read_sign(animation.extras.get("source")), pose=False)
    pose_views([view])
    move = next(s for s in view.listing(4) if s.kind == "move")
    start, end = view.at([move.t0, move.t1])
    knuckle = body.hand["left"]["middle1"]
    at_start = view.point(knuckle, np.array([start]))[0]
    at_end = view.point(knuckle, np.array([end]))[0]
    assert np.linalg.norm(at_start - at_end) < 0.01
