"""Strokes from a hold (slcompile/solve/stroke_path.py stroke_chain, chained_runs; samples.py
twist_axis, unflipped_runs): the hand's centre goes the arrow's way from where the hold was
solved, each sample from the one before; a turn in place pivots about the hand's point; twists
turn the hand about the forearm's own axis; a hand the arm flips over mid-stroke is kept as it
was before the flip, and so is one the arm leaves off its way."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.plan import Stroke
from slcompile.solve.quaternions import axis_angle_matrices
from slcompile.solve.samples import twist_axis
from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.stroke_path import (off_way, chained_runs, stroke_chain, stroke_hand_point,
                                         unflipped_runs)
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


TURNING_STROKES = {
    # DIME: a fingertip at the temple, then forward and to the right while the hand turns;
    # placed by the fingertip the knuckles swept back across the face (142 degrees off)
    "dime": ("AS10011S20500S26507S1f510S2a408S30007M605x518S30007482x483S20500512x475"
             "S10011523x488S26507542x486S1f510560x468S2a408580x431"),
    # NOT OFTEN: a brush on the chest, then down while the hand turns to palm down
    "not often": ("AS1f540S38404S30126S30e00S20e00S22a04S18051S15d38S20600S26500M544x615"
                  "S30e00482x489S22a04496x566S1f540495x525S20e00496x551S15d38486x587"
                  "S20600522x604S26500526x585S18051498x588S30126482x476"),
    # EARLY: a fingertip brushes the chest, then forward while the fingers turn to the side;
    # the hold's forearm, turned the long way round, flipped the hand at the last sample and
    # its centre went 19 cm up
    "early": "M526x533S15a56475x487S1c550496x505S20e00486x503S26500484x467",
    # POP (soda): knuckles on the other hand's palm, up and down again while the fingers turn
    # from up to forward; placed by the knuckles the hand's centre swung back and up (135
    # degrees off the down arrow)
    "pop": ("M543x535S1ce40472x485S20310471x518S22a00473x466S20310515x520S20500457x507"
            "S22a04517x500S14c58511x466S20500533x509"),
    # EIGHT O'CLOCK: the index tip on the back of the other hand (the watch), up while the
    # fingers turn from down to up; carried by its centre, the arm flipped the hand over
    # partway and its centre went forward instead (111 degrees off)
    "eight o'clock": ("AS10013S15a1aS20500S22a00S1bb20S27106M533x546S10013479x511S15a1a481x534"
                      "S20500467x531S22a00493x491S27106518x454S1bb20491x459"),
}


# DIME's twist is the mirrored glyph (S2a408): the turn and the travel forward from the temple
# are more than the arm follows with its hold's elbow and forearm, so the run falls back to the
# hand placed by its fingertip, which must still go the arrow's way (stroke_path.steadier_runs)
@pytest.mark.parametrize("name", list(TURNING_STROKES))
def test_strokes_that_turn_the_hand_as_they_go_travel_the_way_their_arrows_point(name):
    assert _movement_failures(TURNING_STROKES[name]) == []


def test_a_rotation_written_across_the_fingers_turns_the_hand():
    # BLUE: a flat hand, fingers up, rotating (a floor-plane rotation arrow)
    assert _movement_failures("AS14710S2e100M512x527S14710493x505S2e100489x474") == []


def test_a_curve_whose_hand_turns_past_the_arms_limits_stays_in_its_plane():
    # DON'T WANT: both hands palm up curve down and turn palm down (a 180-degree turn the
    # forearm cannot make); the arm flipped the hand over at the last sample and its centre
    # swung 20 cm back toward the chest (spread 225% of the curve)
    do_not_want = ("AS15030S15038S28804S2881cS15050S15058S2fb04M531x549S15030505x452"
                   "S15038469x452S15050505x518S15058470x518S28804508x487S2881c478x486"
                   "S2fb04492x510")
    # RESEARCH: a circle in the wall plane on the other hand's palm while the hand turns
    research = ("AS11a50S15a06S2e506S30a00S33e00M544x579S30a00482x482S33e00482x482"
                "S15a06486x533S11a50495x549S2e506517x546")
    assert _movement_failures(do_not_want) == []
    assert _movement_failures(research) == []


def test_a_run_is_solved_again_from_its_first_flip_with_the_hand_kept_as_it_was():
    body = _man_body()
    side = "right"
    hold_hand = np.eye(3)
    n = 4
    pivots = np.tile(stroke_hand_point(body, side), (n, 1))
    wanted = np.array([0.15, 1.3, 0.35]) + np.outer(np.arange(n), [0.0, -0.02, 0.0])
    asked = np.stack([hold_hand] * n)
    swivel, pronation = np.full(n, -1), np.full(n, np.nan)
    first = ArmRows.of(solve_arms(body.skeleton, side,
                                  wanted - np.einsum("nij,nj->ni", asked, pivots), asked,
                                  swivel=swivel, pronation=pronation), side)
    # the way starts where the arm put the hand's centre (as it does from a solved hold)
    wanted = first.wrist + np.einsum("nij,nj->ni", first.hand, pivots)
    # the arm "flipped" the last two samples: their hands turned 180 degrees about the fingers
    flip = _turning([0.0, 0.0, 180.0, 180.0])
    solved = ArmRows(*(getattr(first, f).copy() for f in ARM_ROW_FIELDS))
    solved.hand[:] = np.einsum("nij,njk->nik", first.hand, flip)
    followed = np.arange(1, n + 1)
    anchors = np.array([-1] + [0] * n)
    reached_hand = np.zeros((n + 1, 3, 3))
    reached_hand[0] = first.hand[0]
    travels = np.array([False] + [True] * n)
    flipped_centre = solved.wrist + np.einsum("nij,nj->ni", solved.hand, pivots)
    unflipped_runs(body, side, solved, np.arange(n), followed, anchors, reached_hand,
                   travels, pivots, wanted, swivel, pronation)
    centre = solved.wrist + np.einsum("nij,nj->ni", solved.hand, pivots)
    kept = np.degrees(np.arccos(np.clip(
        (np.einsum("nij,ij->n", solved.hand[2:], first.hand[1]) - 1) / 2, -1.0, 1.0)))
    assert kept.max() < 30.0   # about the hand before the flip (the arm's limits), not flipped
    miss = np.linalg.norm(centre[2:] - wanted[2:], axis=1)
    assert miss.max() < 0.02   # the arm's limits, not the flip's sweep
    assert (miss < np.linalg.norm(flipped_centre[2:] - wanted[2:], axis=1) - 0.03).all()
    assert np.allclose(solved.hand[:2], first.hand[:2] @ flip[:2])   # before it: untouched
    # a turn in place (not travelling) keeps its turn
    again = ArmRows(*(getattr(first, f).copy() for f in ARM_ROW_FIELDS))
    again.hand[:] = np.einsum("nij,njk->nik", first.hand, flip)
    unflipped_runs(body, side, again, np.arange(n), followed, anchors, reached_hand,
                   np.zeros(n + 1, bool), pivots, wanted, swivel, pronation)
    assert np.allclose(again.hand, np.einsum("nij,njk->nik", first.hand, flip))
    # in a run that flips, a sample that turns in place after the flip keeps its own turn
    mixed = ArmRows(*(getattr(first, f).copy() for f in ARM_ROW_FIELDS))
    mixed.hand[:] = np.einsum("nij,njk->nik", first.hand, flip)
    in_place = travels.copy()
    in_place[n] = False   # the last sample (row n - 1) turns in place
    unflipped_runs(body, side, mixed, np.arange(n), followed, anchors, reached_hand,
                   in_place, pivots, wanted, swivel, pronation)
    assert np.allclose(mixed.hand[n - 1], first.hand[n - 1] @ flip[n - 1])
    assert np.allclose(mixed.hand[2], solved.hand[2])   # the travelling one as above



def test_a_sample_whose_hand_the_arm_leaves_off_its_way_is_solved_again_as_a_flip_is():
    # the arm left the last two samples' hands 15 cm forward of their way, barely turned (no
    # flip): they are solved again with the hand kept as the sample before them reached it
    body = _man_body()
    side = "right"
    n = 4
    pivots = np.tile(stroke_hand_point(body, side), (n, 1))
    wanted = np.array([0.15, 1.3, 0.35]) + np.outer(np.arange(n), [0.0, -0.02, 0.0])
    asked = np.stack([np.eye(3)] * n)
    swivel, pronation = np.full(n, -1), np.full(n, np.nan)
    first = ArmRows.of(solve_arms(body.skeleton, side,
                                  wanted - np.einsum("nij,nj->ni", asked, pivots), asked,
                                  swivel=swivel, pronation=pronation), side)
    wanted = first.wrist + np.einsum("nij,nj->ni", first.hand, pivots)   # where the arm goes
    lost = ArmRows(*(getattr(first, f).copy() for f in ARM_ROW_FIELDS))
    lost.wrist[2:] += [0.0, 0.0, 0.15]
    anchors = np.array([-1] + [0] * n)
    reached_hand = np.zeros((n + 1, 3, 3))
    reached_hand[0] = first.hand[0]
    travels = np.array([False] + [True] * n)
    unflipped_runs(body, side, lost, np.arange(n), np.arange(1, n + 1), anchors, reached_hand,
                   travels, pivots, wanted, swivel, pronation)
    centre = lost.wrist + np.einsum("nij,nj->ni", lost.hand, pivots)
    assert np.linalg.norm(centre - wanted, axis=1).max() < 0.02
    # a turn in place is its own: it stays where the arm left it
    still = ArmRows(*(getattr(first, f).copy() for f in ARM_ROW_FIELDS))
    still.wrist[2:] += [0.0, 0.0, 0.15]
    unflipped_runs(body, side, still, np.arange(n), np.arange(1, n + 1), anchors, reached_hand,
                   np.zeros(n + 1, bool), pivots, wanted, swivel, pronation)
    assert np.allclose(still.wrist[2:], first.wrist[2:] + [0.0, 0.0, 0.15])


def test_a_curve_the_arm_swung_forward_midway_stays_in_its_plane():
    # WELCOME: both hands curve down and in while they turn from fingers forward to fingers
    # back; the arm left the sixth sample's hand 15 cm forward of the curve (barely turned:
    # no flip), and the curve spread 157% out of the wall plane
    welcome = ("AS18241S18249S2880dS28815S1823dS18235M533x532S18235472x515S1823d500x515"
               "S2880d499x490S28815473x490S18241508x468S18249467x468")
    assert _movement_failures(welcome) == []

def _man_body() -> BodyModel:
    return BodyModel(choose_avatar("man").skeleton)


def test_a_run_is_off_its_way_by_its_worst_travelling_sample_from_its_first():
    # two runs of three samples: the first goes down as asked, the second sideways instead of
    # down; a turn in place (no travel) and samples near the run's start are not measured
    wanted = np.array([[0, 0, 0], [0, -0.05, 0], [0, -0.10, 0]] * 2, float)
    went = wanted.copy()
    went[4:] = [[0.05, -0.01, 0], [0.10, -0.01, 0]]
    runs = np.array([0, 0, 0, 5, 5, 5])
    off = off_way(went, wanted, np.ones(6, bool), runs)
    assert np.allclose(off[:3], 0.0)
    assert np.allclose(off[3:], np.degrees(np.arctan2(0.10, 0.01)) / 45.0, atol=1e-6)
    assert np.allclose(off_way(went, wanted, np.zeros(6, bool), runs), 0.0)
    near = wanted * 0.1   # all within 2 cm of the first sample
    assert np.allclose(off_way(went * 0.1, near, np.ones(6, bool), runs), 0.0)
