"""The hold leeway's error (:func:`slcompile.solve.reach._leeway_error`): the whole turn's
error, plus a penalty for a palm normal or finger direction past what is read as written."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.body import load_skeleton
from slcompile.solve.arm import hand_axes
from slcompile.solve.reach import READ_LIMIT, READ_PENALTY, _leeway_error

SKELETON = load_skeleton()


def _about(axis: np.ndarray, degrees: float) -> np.ndarray:
    """The rotation (3, 3) by ``degrees`` about the unit ``axis`` (Rodrigues)."""
    a = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


@pytest.mark.parametrize("side", ["right", "left"])
def test_penalty_only_for_the_axes_turned_past_reading(side):
    finger, palm = hand_axes(SKELETON, side)
    across = np.cross(finger, palm)
    wanted = _about(across, 20.0)[None]
    finger_penalty, palm_penalty = READ_PENALTY
    cases = [  # (turn, degrees, penalty for the axes past READ_LIMIT)
        (finger, 0.0, 0.0),
        (finger, 30.0, 0.0),   # the palm turns 30 degrees about the fingers: read as written
        (finger, 44.5, palm_penalty),    # the palm 44.5 degrees off, the fingers unmoved
        (palm, 44.5, finger_penalty),    # the fingers 44.5 degrees off, the palm unmoved
        (across, 44.5, finger_penalty + palm_penalty),   # both off
    ]
    for axis, degrees, penalty in cases:
        reached = (wanted[0] @ _about(axis, degrees))[None]  # turned in the hand's frame
        error = _leeway_error(reached, wanted, (finger, palm))
        assert error == pytest.approx([np.radians(degrees) + penalty], abs=1e-6)


def test_a_finger_direction_past_reading_costs_more_than_a_palm():
    finger_penalty, palm_penalty = READ_PENALTY
    assert finger_penalty > palm_penalty > 0


def test_batched_over_moves():
    finger, palm = hand_axes(SKELETON, "right")
    wanted = np.stack([np.eye(3), np.eye(3)])
    reached = np.stack([wanted, np.stack([_about(finger, 50.0), np.eye(3)])])  # (moves, n)
    error = _leeway_error(reached, wanted, (finger, palm))
    assert error.shape == (2, 2)
    assert error[1, 0] == pytest.approx(np.radians(50.0) + READ_PENALTY[1])  # the palm off
    assert error[0, 0] == error[1, 1] == pytest.approx(0.0, abs=1e-6)
    assert np.degrees(READ_LIMIT) < 45.0
