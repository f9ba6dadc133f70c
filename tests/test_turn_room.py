"""Turns in place the arm's limits stop (slcompile/solve/stroke_path.py roomier_turns): taken
the other way round, or about the forearm as its hold is solved, where that turns the hand
further; a turn the arm makes as asked is left as it is."""

from __future__ import annotations

import numpy as np

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.solve.arm_rows import ArmRows, sample_orientations
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.kinematics import q_wxyz_from_matrix
from slcompile.solve.quaternions import axis_angle_matrices, matrix_angles
from slcompile.solve.samples import Sample
from slcompile.solve.stroke_path import _forearm_axes, roomier_turns
from slcompile.syntax import parse

PALM_UP = (0.7, 0.7, 0.0)
"""Up and toward the signer's left: a right palm supinated past up."""
FORWARD = (0.0, 0.0, 1.0)


def _body() -> BodyModel:
    return BodyModel(choose_avatar("man").skeleton)


def _samples(turns: list[float]) -> list[Sample]:
    """A hold, palm ``PALM_UP`` and fingers forward, then a twist about the fingers by
    ``turns``."""
    hold = Sample(phase=0, fraction=1.0, site="neutral", offset=(0.0, 0.0, 0.0), point="palm",
                  palm_start=PALM_UP, finger_start=FORWARD, palm=PALM_UP, finger=FORWARD,
                  blend=1.0, handshape="flat", curl=0.0, turn_axis=(0.0, 0.0, 0.0), turn=0.0,
                  turn_toward=False, contact=False)
    return [hold] + [Sample(phase=1, fraction=(i + 1) / len(turns), site="neutral",
                            offset=(0.0, 0.0, 0.0), point="palm", palm_start=PALM_UP,
                            finger_start=FORWARD, palm=PALM_UP, finger=FORWARD, blend=1.0,
                            handshape="flat", curl=0.0, turn_axis=FORWARD, turn=t,
                            turn_toward=False, contact=False, stroke=True)
                     for i, t in enumerate(turns)]


def _chosen(side: str, turns: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hands asked, the hands chosen, and how far (degrees) the arm turns each from the
    hold, as asked and as chosen (2, n), solved at the hold's wrist with its candidate."""
    body = _body()
    rows = _samples(turns)
    hands = sample_orientations(body, side, rows)
    x = -0.2 if side == "right" else 0.2
    held = ArmRows.of(solve_arms(body.skeleton, side, np.array([[x, 1.25, 0.3]]),
                                 hands[:1]), side)
    anchors = np.array([-1] + [0] * len(turns))
    chosen = roomier_turns(body, side, rows, hands, anchors >= 0, anchors, held, np.array([0]))
    n = len(turns)
    solved = solve_arms(body.skeleton, side, np.tile(held.wrist, (2 * n, 1)),
                        np.concatenate([hands[1:], chosen[1:]]),
                        swivel=np.tile(held.swivel, 2 * n),
                        pronation=np.tile(held.pronation, 2 * n))
    reached = np.degrees(matrix_angles(solved.hand, held.hand[0])).reshape(2, n)
    return hands, chosen, reached


def test_a_twist_past_the_forearms_limits_goes_another_way():
    # a right palm up turned further up about the forward fingers (past supination, as
    # FINISH's right hand was: 9 degrees): turned another way it turns
    hands, chosen, reached = _chosen("right", [45.0, 90.0])
    assert reached[0].max() < 0.5 * 90.0
    assert reached[1].max() > 80.0
    np.testing.assert_array_equal(chosen[0], hands[0])   # the hold is not a turn


def test_a_twist_the_arm_makes_as_asked_is_left_as_it_is():
    # the same turn for the left hand (whose palm that is pronated) it makes
    hands, chosen, reached = _chosen("left", [45.0, 90.0])
    assert reached[0].max() > 0.5 * 90.0
    np.testing.assert_array_equal(chosen, hands)


def test_no_turning_rows_leave_the_hands_as_they_are():
    body = _body()
    hands = np.tile(np.eye(3), (2, 1, 1))
    same = roomier_turns(body, "right", _samples([0.0])[:2], hands, np.zeros(2, bool),
                         np.array([-1, 0]), None, np.array([0]))
    assert same is hands


def test_the_forearm_runs_along_the_wrists_offset_whatever_the_wrist_bends():
    body = _body()
    along = np.asarray(body.skeleton.offset("r_wrist"), float)
    along /= np.linalg.norm(along)
    bent = axis_angle_matrices(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
                               np.radians([40.0, -30.0]))
    turned = axis_angle_matrices(np.array([[0.0, 1.0, 0.0]] * 2), np.radians([90.0] * 2))
    # hand = forearm @ wrist: the forearm turned 90 degrees about up, the wrist bent
    axes = _forearm_axes(body, "right", turned @ bent, q_wxyz_from_matrix(bent))
    np.testing.assert_allclose(axes, turned @ along, atol=1e-9)


def _movement_failures(fsw: str) -> list[str]:
    out = compile_to_gltf([parse(fsw)], avatar=choose_avatar("man"), mesh=False)
    return judge(out.gltf.glb(), only=["movement"], examples=100)["movement"].failures


def test_twists_shakes_and_flexes_stopped_by_the_limits_turn_the_hand():
    # FINISH: both hands palm up twist (the right one turned past supination, 9 degrees)
    finish = ("AS14c30S14c38S2a204S2a21cS2fb04S2f710S30300S30a00M534x626S14c30510x527"
              "S14c38471x529S30a00482x488S30300482x477S2a204511x570S2a21c471x571S2f710497x619"
              "S2fb04495x605")
    # HOORAY: both hands up shake about the fingers, while the forearms lean (10 degrees)
    hooray = ("AS14c10S14c18S2e204S2e21cS37700S37700M548x538S14c10505x483S14c18473x484"
              "S37700480x513S37700519x513S2e204528x462S2e21c451x464S2fb00492x465")
    # NOT YET: a wrist flex toward the back from a hold at the wrist's limit (6 degrees)
    not_yet = ("AS15a04S26b04S36e10S35a04M543x589S35a04478x482S36e10481x519S15a04521x536"
               "S26b04516x571")
    # MIND BLOWN: a flex of the hand placed on the other hand, from the wrist's limit (0)
    mind_blown = "M528x524S20320490x477S16d0a487x497S26904512x479S37800496x492S20800472x499"
    for fsw in (finish, not_yet, mind_blown):
        assert _movement_failures(fsw) == []
    assert not [f for f in _movement_failures(hooray) if "hand turns" in str(f)]
