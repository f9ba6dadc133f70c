"""The hold leeway keeps a hand beside the face on its side (slcompile/solve/reach.py
``_keeps_side``): a hand written beside the head circle is not moved in front of the face to
turn it nearer its written orientation (INFORM, TELESCOPE), while a hand in neutral space, or
one near the middle of the face, may move across."""

from __future__ import annotations

import numpy as np

from slcompile.body.skeleton import load_skeleton
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.lexicon.settings import load_reading_settings
from slcompile.solve.body import BodyModel
from slcompile.solve.reach import KEEP_SIDE_SHARE, LEEWAY_M, _keeps_side
from slcompile.syntax import parse

INFORM_ALL = ("AS18517S1851fS2d60eS2d616S14c30S14c38S2ff00S2fb00M546x533S2ff00482x482"
              "S18517520x485S1851f463x506S14c30522x432S14c38450x447S2d60e497x446"
              "S2d616479x456S2fb00488x433")


CLEAR_OF_HEAD_M = load_reading_settings().clear_of_head_m


def _body() -> BodyModel:
    return BodyModel(load_skeleton())


def _moves() -> np.ndarray:
    d = LEEWAY_M
    return np.array([(0, 0, 0), (d, 0, 0), (-d, 0, 0), (0, d, 0), (0, 0, d)], float)


def test_a_place_beside_the_face_keeps_its_side():
    body = _body()
    skull = np.asarray(body.skeleton["skullbase"].center)
    right_of_face = skull + (-0.08, 0.05, 0.07)   # the signer's right, -X
    keeps = _keeps_side(body, right_of_face[None], _moves())[:, 0]
    # moving in by LEEWAY_M would put it on the middle of the face: refused; others allowed
    assert keeps.tolist() == [True, False, True, True, True]


def test_the_left_side_mirrors():
    body = _body()
    skull = np.asarray(body.skeleton["skullbase"].center)
    left_of_face = skull + (0.08, 0.05, 0.07)
    keeps = _keeps_side(body, left_of_face[None], _moves())[:, 0]
    assert keeps.tolist() == [True, True, False, True, True]


def test_near_the_middle_of_the_face_or_far_below_the_chin_a_hold_moves_freely():
    body = _body()
    skull = np.asarray(body.skeleton["skullbase"].center)
    chin = np.asarray(body.skeleton["chin_bottom"].center)
    near_middle = skull + (-(KEEP_SIDE_SHARE * CLEAR_OF_HEAD_M - 0.01), 0.05, 0.07)
    neutral = np.array([-0.01, chin[1] - 0.3, 0.3])   # crossing the body's middle too
    keeps = _keeps_side(body, np.stack([near_middle, neutral]), _moves())
    assert keeps.all()


def test_a_place_below_the_chin_is_not_raised_to_it():
    body = _body()
    chin = np.asarray(body.skeleton["chin_bottom"].center)
    under = np.array([0.0, chin[1] - CLEAR_OF_HEAD_M - 0.02, 0.2])
    keeps = _keeps_side(body, under[None], _moves())[:, 0]
    # up by LEEWAY_M would leave it 2 cm below the chin: refused
    assert keeps.tolist() == [True, True, True, False, True]


def test_inform_s_hands_stay_beside_the_head():
    out = compile_to_gltf([parse(INFORM_ALL)], avatar=choose_avatar("man"), mesh=False)
    report = judge(out.gltf.glb(), only=["location"], examples=10)
    assert report["location"].failures == []
    assert report["location"].passed >= 4
