"""Layout: the joint-speed bound of a move phase slows only the steps that turn far
(solve/layout.py ``_stroke_frames``), not every step of the movement as much as its largest."""

from __future__ import annotations

import numpy as np

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance.gltfread import read_gltf_file
from slcompile.solve import timing
from slcompile.solve.layout import _stroke_frames
from slcompile.syntax import parse

THURSDAY = "M518x529S1fb20499x472S11502483x495S2ea06493x514"
"""sgn4 THURSDAY-5: a hand changing shape (symbol 0 to 1) along a short back-and-forth
stroke; at the step where it changes, an index joint turns 100 degrees (the other 23 steps at
most 10): bounding every step by that one made its 19 cm of path last 2.7 s."""


def test_one_far_step_slows_that_step_only():
    fps = 30.0
    steps = np.array([8.0] * 11 + [100.0] + [8.0] * 12)
    at = _stroke_frames([(0.19, 0.0, 2)], steps, 1.0, 1.0, fps)
    even = timing.stroke_s(0.19, 0.0, 2, 1.0) / len(steps)
    assert len(at) == len(steps) and (np.diff(np.concatenate([[0], at])) >= 1).all()
    assert at[-1] / fps < (len(steps) - 1) * even + 100.0 / timing.PEAK_DEGREES_S + 2 / fps
    big = at[11] - at[10]
    assert big / fps >= 100.0 / timing.PEAK_DEGREES_S - 1 / fps   # the far step stays bounded


def test_even_steps_are_timed_as_the_stroke_asks():
    fps = 30.0
    at = _stroke_frames([(0.3, 0.0, 1)], np.full(12, 5.0), 1.0, 1.0, fps)
    duration = timing.frames(timing.stroke_s(0.3, 0.0, 1, 1.0), fps)
    assert at.tolist() == [round(duration * (k + 1) / 12) for k in range(12)]


def test_a_shape_change_along_a_stroke_does_not_stretch_the_movement():
    glb = compile_to_gltf([parse(THURSDAY)], avatar=choose_avatar("man"), mesh=False).gltf.glb()
    segments = read_gltf_file(glb).animations[0].extras["segments"]
    move = next(s for s in segments if s["kind"] == "move")
    assert move["t1"] - move["t0"] < 1.5   # 2.67 s when every step was bounded by the largest
