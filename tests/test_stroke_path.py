"""Strokes from a hold (slcompile/solve/stroke_path.py stroke_chain, chained_runs; samples.py
twist_axis): the hand's centre goes the arrow's way from where the hold was solved, each sample
from the one before; a turn in place pivots about the hand's point; twists turn the hand about
the forearm's own axis."""

from __future__ import annotations

import numpy as np

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.plan import Stroke
from slcompile.solve.quaternions import axis_angle_matrices
from slcompile.solve.samples import twist_axis
from slcompile.solve.stroke_path import chained_runs, stroke_chain
from slcompile.syntax import parse

KNUCKLE = np.array([-0.016, -0.111, 0.007])


def _turning(degrees: list[float]) -> np.ndarray:
    """Hands turned about the forward axis by ``degrees`` (one per row)."""
    return axis_angle_matrices(np.tile([0.0, 0.0, 1.0], (len(degrees), 1)),
                               np.radians(degrees))


def _run(turns, steps, pivots, travels, reached=None):
    """A hold (row 0) and a run of strokes after it: their wrist targets as chained."""
    n = len(turns)
    hands = _turning(turns)
    places = np.array([0.1, 1.3, 0.3]) + np.cumsum(np.array(steps, float), axis=0)
    anchors = np.array([-1] + [0] * (n - 1))
    stroke = anchors >= 0
    reached_wrist = np.zeros((n, 3))
    reached_wrist[0] = [0.12, 1.4, 0.28]
    reached_hand = np.zeros((n, 3, 3))
    reached_hand[0] = hands[0] if reached is None else reached
    rows, targets, wanted = stroke_chain(hands, places, np.array(pivots, float),
                                         np.array(travels), anchors, stroke, reached_wrist,
                                         reached_hand)
    return hands, places, rows, targets, wanted, reached_wrist[0]


def test_a_travelling_stroke_carries_the_hands_centre_along_its_path_as_the_hand_turns():
    turns = [0.0, 30.0, 60.0, 90.0]
    steps = [(0, 0, 0), (0, -0.02, 0), (0, -0.02, 0), (0, -0.02, 0)]
    hands, places, rows, targets, wanted, start = _run(turns, steps, [KNUCKLE] * 4,
                                                       [False, True, True, True])
    assert rows.tolist() == [1, 2, 3]
    centre = targets + np.einsum("nij,j->ni", hands[rows], KNUCKLE)
    expected = start + hands[0] @ KNUCKLE + (places[rows] - places[0])
    np.testing.assert_allclose(centre, expected, atol=1e-12)
    np.testing.assert_allclose(wanted, centre, atol=1e-12)
    # placed by its wrist instead, the hand's centre would sweep sideways as the hand turns
    assert np.linalg.norm(centre[-1] - (start + places[3] - places[0] + hands[3] @ KNUCKLE)) \
        > 0.05


def test_each_sample_goes_on_from_the_one_before_where_a_turn_in_place_comes_first():
    tip = np.array([0.0, -0.18, 0.0])
    turns = [0.0, 45.0, 90.0, 90.0, 90.0]
    steps = [(0, 0, 0), (0, 0, 0), (0, 0, 0), (0.03, 0, 0), (0.03, 0, 0)]
    pivots = [tip, tip, tip, KNUCKLE, KNUCKLE]
    travels = [False, False, False, True, True]
    hands, places, rows, targets, _, start = _run(turns, steps, pivots, travels)
    # the turn in place keeps its point where the hold put it
    for k in (0, 1):
        np.testing.assert_allclose(targets[k] + hands[rows[k]] @ tip, start + hands[0] @ tip,
                                   atol=1e-12)
    # the travel starts where the turn ended, with no jump: its centre moves by the path only
    before = targets[1] + hands[2] @ KNUCKLE
    np.testing.assert_allclose(targets[3] + hands[4] @ KNUCKLE - before, [0.06, 0, 0],
                               atol=1e-12)


def test_a_travel_takes_the_hand_as_turned_the_way_the_arms_limits_turned_its_hold():
    turns = [0.0, 40.0, 80.0]
    steps = [(0, 0, 0), (0, 0, 0.03), (0, 0, 0.03)]
    reached = axis_angle_matrices(np.array([[0.0, 1.0, 0.0]]), np.radians([30.0]))[0]
    hands, places, rows, targets, wanted, start = _run(turns, steps, [KNUCKLE] * 3,
                                                       [False, True, True], reached)
    correction = reached @ hands[0].T
    centre = targets + np.einsum("ij,njk,k->ni", correction, hands[rows], KNUCKLE)
    np.testing.assert_allclose(centre, start + reached @ KNUCKLE + places[rows] - places[0],
                               atol=1e-12)
    np.testing.assert_allclose(wanted, centre, atol=1e-12)


def test_only_whole_runs_are_chained():
    anchors = np.array([-1, 0, 0, 0, -1, 4, 4])
    stroke = anchors >= 0
    usable = np.array([True, True, True, True, True, True, False])
    assert chained_runs(anchors, stroke, usable).tolist() == [False, True, True, True,
                                                               False, False, False]
    # a stroke with no hold before it is never chained
    assert not chained_runs(np.array([-1, -1]), np.array([False, True]),
                            np.array([True, True])).any()


def test_a_twist_turns_the_hand_about_the_forearms_own_axis():
    twist = Stroke(path=((0.0, 0.0, 0.0),) * 3, turn_axis=(0.0, 0.0, 1.0),
                   turn=(0.0, 45.0, 90.0))
    # fingers up, a floor-plane rotation (its line drawn forward): about the fingers
    assert twist_axis(twist, (0.0, 1.0, 0.0)) == (0.0, 1.0, 0.0)
    # the same way about the fingers as about the line
    assert twist_axis(twist, (0.0, 0.8, -0.6)) == (-0.0, -0.8, 0.6)
    # a line drawn along the fingers is the forearm's axis as it is
    assert twist_axis(twist, (0.0, 0.0, -1.0)) == (0.0, 0.0, 1.0)
    assert twist_axis(twist, (0.0, 0.6, 0.8)) == (0.0, 0.0, 1.0)
    # a flex bends the fingers toward the arrow, and no turn is no turn
    flex = Stroke(path=twist.path, turn_axis=(0.0, 1.0, 0.0), turn=(0.0, 20.0, 0.0),
                  turn_toward=True)
    assert twist_axis(flex, (0.0, 0.0, 1.0)) == (0.0, 1.0, 0.0)
    still = Stroke(path=twist.path)
    assert twist_axis(still, (0.0, 1.0, 0.0)) == (0.0, 0.0, 0.0)


def _movement_failures(fsw: str) -> list[str]:
    out = compile_to_gltf([parse(fsw)], avatar=choose_avatar("man"), mesh=False)
    return judge(out.gltf.glb(), only=["movement"], examples=100)["movement"].failures


def test_strokes_that_turn_the_hand_as_they_go_travel_the_way_their_arrows_point():
    # DIME: a fingertip at the temple, then forward and to the right while the hand turns;
    # placed by the fingertip the knuckles swept back across the face (142 degrees off)
    dime = ("AS10011S20500S26507S1f510S2a408S30007M605x518S30007482x483S20500512x475"
            "S10011523x488S26507542x486S1f510560x468S2a408580x431")
    # NOT OFTEN: a brush on the chest, then down while the hand turns to palm down
    not_often = ("AS1f540S38404S30126S30e00S20e00S22a04S18051S15d38S20600S26500M544x615"
                 "S30e00482x489S22a04496x566S1f540495x525S20e00496x551S15d38486x587"
                 "S20600522x604S26500526x585S18051498x588S30126482x476")
    assert _movement_failures(dime) == []
    assert _movement_failures(not_often) == []


def test_a_rotation_written_across_the_fingers_turns_the_hand():
    # BLUE: a flat hand, fingers up, rotating (a floor-plane rotation arrow)
    assert _movement_failures("AS14710S2e100M512x527S14710493x505S2e100489x474") == []
