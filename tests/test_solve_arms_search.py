"""The batched arm solver's candidate search (slcompile.solve.arms): the rows left far from
the hand asked for try more forearm twists and finer elbow swivels, never to their loss, and
a candidate found that way keeps the forearm turning smoothly along a stroke."""

from __future__ import annotations

import numpy as np
import pytest

import reference_arms
from slcompile.body import load_skeleton
from slcompile.solve import arms
from slcompile.solve.arm import hand_axes
from slcompile.solve.arms import hand_orientations, solve_arms
from slcompile.solve.kinematics import matrix_from_q_wxyz, q_wxyz_from_axis_angle
from slcompile.solve.quaternions import angles_between

SKELETON = load_skeleton()


def axes_degrees(side: str, reached: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """(finger, palm) angles in degrees (N, 2) between reached and wanted hands (N, 3, 3)."""
    out = []
    for axis in hand_axes(SKELETON, side):
        cos = np.einsum("ni,ni->n", reached @ axis, wanted @ axis)
        out.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.stack(out, axis=1)


def first_round_only(monkeypatch) -> None:
    """No row is far enough from its hand to try more candidates."""
    monkeypatch.setattr(arms, "FAR_FROM_ASKED", np.inf)


def test_a_low_hello_hand_is_reached_within_45_degrees_only_by_the_wider_search(monkeypatch):
    # palm away, fingers up, low and near the midline: the forearm's pronation limit stops
    # the short-way twist; a forearm turned 60 degrees further round does better
    target = np.array([[0.05, 1.1, 0.3]])
    hand = hand_orientations(SKELETON, "right", np.array([[0.0, 0.0, 1.0]]),
                             np.array([[0.0, 1.0, 0.0]]))
    found = solve_arms(SKELETON, "right", target, hand)
    assert np.linalg.norm(found.wrist - target) < 1e-6
    assert axes_degrees("right", found.hand, hand).max() < 40
    first_round_only(monkeypatch)
    before = solve_arms(SKELETON, "right", target, hand)
    assert axes_degrees("right", before.hand, hand).max() > 40


@pytest.mark.parametrize("side", ["right", "left"])
def test_the_wider_search_never_leaves_a_hand_farther(monkeypatch, side):
    rng = np.random.default_rng(11)
    out = -1.0 if side == "right" else 1.0
    targets = np.column_stack([out * rng.uniform(-0.15, 0.3, 200), rng.uniform(1.0, 1.55, 200),
                               rng.uniform(0.15, 0.4, 200)])
    quats = rng.normal(size=(200, 4))
    hands = matrix_from_q_wxyz(np.array([q_wxyz_from_axis_angle(q[1:], np.linalg.norm(q))
                                         for q in quats]))
    wider = solve_arms(SKELETON, side, targets, hands)
    first_round_only(monkeypatch)
    first = solve_arms(SKELETON, side, targets, hands)

    def score(batch):
        finger, palm = np.radians(axes_degrees(side, batch.hand, hands)).T
        return (np.maximum(finger, palm) + arms.LESSER_AXIS_WEIGHT * np.minimum(finger, palm)
                + arms.UNREAD_COST[0] * (finger > arms.READ_LIMIT)
                + arms.UNREAD_COST[1] * (palm > arms.READ_LIMIT))

    both = (np.linalg.norm(wider.wrist - targets, axis=1) < 1e-6) & (
        np.linalg.norm(first.wrist - targets, axis=1) < 1e-6)
    assert both.mean() > 0.5
    # a candidate further off the natural swivel may cost up to SWIVEL_COST x 90 degrees
    slack = arms.SWIVEL_COST * np.pi / 2 + 1e-9
    assert np.all(score(wider)[both] <= score(first)[both] + slack)
    assert np.any(score(wider)[both] < score(first)[both] - 0.1)  # it does find better


# the score's axes error as the numpy reference writes it; tests/test_native_arms.py holds the
# C kernel to that reference
def test_the_axes_error_counts_the_larger_axis_and_half_the_smaller():
    finger, palm = hand_axes(SKELETON, "right")
    identity = np.eye(3)[None]
    about_finger = q_wxyz_from_axis_angle(finger, np.radians(30.0))[None]
    across = q_wxyz_from_axis_angle(np.cross(finger, palm), np.radians(30.0))[None]
    assert np.degrees(reference_arms._axes_error(identity, about_finger, (finger, palm))) == \
        pytest.approx([30.0])
    assert np.degrees(reference_arms._axes_error(identity, across, (finger, palm))) == \
        pytest.approx([30.0 * (1 + arms.LESSER_AXIS_WEIGHT)])


def test_an_axis_past_reading_costs_its_unread_cost():
    finger, palm = hand_axes(SKELETON, "right")
    identity = np.eye(3)[None]
    across = np.cross(finger, palm)
    near = np.radians(43.5)  # the fingers and palm within READ_LIMIT, then just past it
    within = reference_arms._axes_error(identity, q_wxyz_from_axis_angle(palm, near)[None],
                              (finger, palm))
    past = reference_arms._axes_error(identity, q_wxyz_from_axis_angle(palm, near + np.radians(1))[None],
                            (finger, palm))
    assert past - within == pytest.approx(np.radians(1) + arms.UNREAD_COST[0], abs=1e-6)
    palm_past = reference_arms._axes_error(identity,
                                 q_wxyz_from_axis_angle(finger, near + np.radians(1))[None],
                                 (finger, palm))
    assert palm_past - within == pytest.approx(np.radians(1) + arms.UNREAD_COST[1], abs=1e-6)
    # both axes within reading beat both just past it by both costs
    both = reference_arms._axes_error(identity, q_wxyz_from_axis_angle(across, near)[None],
                            (finger, palm))
    neither = reference_arms._axes_error(identity,
                               q_wxyz_from_axis_angle(across, near + np.radians(1))[None],
                               (finger, palm))
    assert neither > both + sum(arms.UNREAD_COST) - 0.1


def test_a_further_twisted_candidate_keeps_the_forearm_turning_smoothly():
    target = np.array([0.05, 1.1, 0.3])
    angles = np.radians(np.linspace(0, 40, 11))  # the palm turning from away toward down
    palms = np.stack([np.zeros_like(angles), -np.sin(angles), np.cos(angles)], axis=1)
    fingers = np.stack([np.zeros_like(angles), np.cos(angles), np.sin(angles)], axis=1)
    hands = hand_orientations(SKELETON, "right", palms, fingers)
    start = solve_arms(SKELETON, "right", target[None], hands[:1])
    assert start.swivel[0] // len(arms.SWIVELS) >= 2  # one of the further twists
    along = solve_arms(SKELETON, "right", np.tile(target, (11, 1)), hands,
                       swivel=np.full(11, start.swivel[0]),
                       pronation=np.full(11, start.pronation[0]))
    for joint in ("r_shoulder", "r_elbow", "r_wrist"):
        steps = np.degrees(angles_between(along.rotations[joint][:-1],
                                          along.rotations[joint][1:]))
        assert steps.max() < 15, joint
    assert np.allclose(along.rotations["r_elbow"][0], start.rotations["r_elbow"][0])
