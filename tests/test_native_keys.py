"""What a solved sign's keys tell, worked out in C (slcompile/native/keys.c), against the numpy
forms they replaced (tests/reference_keys.py): which keys are kept, the same for keys that hold
still, drift by about the tolerance (a hair either side of it, and exactly it) or jump, and for
one or two keys; and the nearest dot of each step over the joints, to the bit (numpy's einsum
sums four here in two lanes, (p0 + p2) + (p1 + p3), which the C does too)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_keys
from slcompile import native
from slcompile.solve.motion import STILL


def _keys(seed: int, count: int, joints: int) -> np.ndarray:
    """Keys (count, joints, 4), each joint's of one kind: holding still; off its first at one
    key by about ``STILL`` (a hair below, at or above it) in one component; walking by
    steps of about ``STILL`` and jumps, in any component."""
    rng = np.random.default_rng(seed)
    # half the components 0, where a step of STILL is exactly STILL (the comparison's edge)
    first = rng.normal(size=(1, joints, 4)) * (rng.random((1, joints, 4)) < 0.5)
    keys = np.repeat(first, count, axis=0)
    near = [np.nextafter(STILL, 0), STILL, np.nextafter(STILL, 1), 2 * STILL]
    for j, kind in enumerate(rng.integers(0, 3, joints)):
        if kind == 1 and count > 1:
            keys[rng.integers(1, count), j, rng.integers(0, 4)] += rng.choice(near) * \
                rng.choice([-1.0, 1.0])
        elif kind == 2:
            for k in range(1, count):
                step = rng.choice([0.0, *near, 0.3], size=4, p=[0.5, 0.1, 0.1, 0.1, 0.1, 0.1])
                keys[k, j] = keys[k - 1, j] + step * rng.choice([-1.0, 1.0], size=4)
    return keys


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 30), joints=st.integers(0, 12))
def test_the_kept_keys_are_the_reference_s(seed, count, joints):
    rotations = np.ascontiguousarray(np.transpose(_keys(seed, count, max(joints, 1)),
                                                  (1, 0, 2))[:joints])
    found = native.kept_keys(rotations, STILL)
    assert found.shape == (joints, count)
    assert np.array_equal(found, reference_keys.kept_keys(rotations, STILL))


def test_the_kernel_keeps_the_keys_that_move_or_end():
    keys = np.zeros((5, 3, 4))
    keys[:, :, 0] = 1.0
    keys[2:, 1, 1] = 0.5  # joint 1 turns at key 2 and holds
    keys[3, 2, 3] = STILL / 2  # joint 2 drifts less than the tolerance
    kept = native.kept_keys(np.transpose(keys, (1, 0, 2)), STILL)
    assert kept[0].tolist() == [True, False, False, False, True]
    assert kept[1].tolist() == [True, True, True, False, True]  # either side of the turn
    assert kept[2].tolist() == [True, False, False, False, True]


@pytest.mark.parametrize("shape", [(4, 3, 3), (4, 3)])
def test_the_kernel_refuses_arrays_of_the_wrong_shape(shape):
    with pytest.raises(ValueError, match="kept_keys"):
        native.kept_keys(np.zeros(shape), STILL)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 200), joints=st.integers(1, 60))
def test_the_nearest_dots_are_the_reference_s(seed, count, joints):
    rng = np.random.default_rng(seed)
    keys = rng.normal(size=(count, joints, 4)) * 10.0 ** rng.uniform(-3, 3, (count, joints, 4))
    keys[rng.random(count) < 0.3] *= -1.0
    found = native.nearest_dots(keys)
    assert found.shape == (count - 1,)
    assert np.array_equal(found, reference_keys.nearest_dots(keys))
