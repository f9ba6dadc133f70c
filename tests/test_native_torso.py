"""The torso clearance's C check of hands against the torso (slcompile/native/torso.c) against
the numpy form it replaced (tests/reference_clearance.py): the same pushes, ways out and nearness
to the bit, for every check that the dev dictionary's first 400 entries make and for hands
placed all around and through the torso."""

from __future__ import annotations

import numpy as np
import pytest

import reference_clearance
from conftest import calls_while_compiling
from slcompile.body import load_skeleton
from slcompile.body.limits import matrix_from_quaternion
from slcompile.solve.clearance import REFINE_NEAR_M, RESHAPE_NEAR_M, TorsoClearance

SKELETON = load_skeleton()


def _same(clearance, wrist, local, hand, within=None, pushes=True):
    """The C check and the reference agree to the bit."""
    push, normal, near = clearance._torso_check(wrist, local, hand, within, pushes)
    points = reference_clearance.placed(wrist, local, hand)
    if pushes:
        want_push, want_normal = reference_clearance.pushes(clearance, points)
        assert np.array_equal(push, want_push) and np.array_equal(normal, want_normal)
    if within is not None:
        assert np.array_equal(near, reference_clearance.within(clearance, points, within))
    return push, near


@pytest.fixture(scope="module")
def dictionary_checks():
    """Every check against the torso that compiling the dev dictionary's first 400 entries
    makes: the clearance and the arguments."""
    return calls_while_compiling(TorsoClearance, "_torso_check", 400)


def test_the_c_check_is_the_reference_over_the_dictionary(dictionary_checks):
    hands = pushed = near = 0
    for clearance, args, kwargs, _ in dictionary_checks:
        push, within = _same(clearance, *args, **kwargs)
        hands += len(args[0])
        pushed += int((push > 0).sum()) if len(push) else 0
        near += int(within.sum())
    assert len(dictionary_checks) > 20 and hands > 10_000
    assert pushed and near  # hands inside the torso and near it were checked


@pytest.mark.parametrize("seed", range(4))
def test_the_c_check_is_the_reference_all_around_the_torso(seed):
    clearance = TorsoClearance(SKELETON, ("r_shoulder", "r_elbow", "r_wrist", "r_clavicle"))
    low, high, cx, cz = clearance._torso
    rng = np.random.default_rng(seed)
    count, points = 600, 23
    wrist = np.column_stack([rng.uniform(cx - 0.3, cx + 0.3, count),
                             rng.uniform(low - 0.1, high + 0.1, count),
                             rng.uniform(cz - 0.25, cz + 0.25, count)])
    quats = rng.normal(size=(count, 4))
    hand = matrix_from_quaternion(quats / np.linalg.norm(quats, axis=1, keepdims=True))
    local = rng.normal(scale=0.06, size=(count, points, 3))
    local[: count // 10] = 0.0  # every point at the wrist: ties for the deepest
    for within in (None, REFINE_NEAR_M, RESHAPE_NEAR_M):
        push, near = _same(clearance, wrist, local, hand, within)
        assert 0.1 < (push > 0).mean() < 0.9
    _same(clearance, wrist, local, hand, RESHAPE_NEAR_M, pushes=False)
    with pytest.raises(ValueError):
        clearance._torso_check(wrist, local[:, :, :2], hand)
