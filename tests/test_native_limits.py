"""The C clamp (slcompile/native/limits.c) against its numpy reference
(tests/reference_limits.py): the same rows changed, the same rotations to rounding, and where
rounding tips a tie between two clamps the other way, a clamp inside the box all the same."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_limits
from slcompile.body.limits import (_clamp_rows, euler_from_quaternion, euler_in_box,
                                   halfway_outside, matrix_from_quaternion, outside_box,
                                   quaternion_from_euler)

ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")
TOLERANCE = np.radians(1e-6)


def _rows(seed: int, order: str, count: int = 20000):
    """Random rotations, a quarter of them near gimbal lock and some at it, in random boxes
    (some of them the whole +-90, some with a middle range past 90)."""
    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(count, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, (count, 3))
    angles[:, 1] = rng.uniform(-np.pi / 2, np.pi / 2, count)
    near = count // 4
    angles[:near, 1] = np.copysign(np.pi / 2 - 10.0 ** rng.uniform(-12, -1, near),
                                   angles[:near, 1])
    angles[near:near + count // 12, 1] = np.copysign(np.pi / 2, angles[near:near + count // 12, 1])
    quats = np.concatenate([quats, quaternion_from_euler(angles, order)])
    lo = np.radians(rng.uniform(-170, 0, (len(quats), 3)))
    hi = np.radians(rng.uniform(0, 170, (len(quats), 3)))
    lo[::7], hi[::7] = np.radians(-90.0), np.radians(90.0)
    lo[::5, 1], hi[::5, 1] = np.radians(-120.0), np.radians(120.0)
    return quats, lo, hi


def _outside(quats, order, lo, hi):
    return outside_box(quats, order, lo, hi, 1e-7)


@pytest.mark.parametrize("order", ORDERS)
def test_the_c_clamp_is_the_reference_to_rounding(order):
    quats, lo, hi = _rows(ORDERS.index(order), order)
    want, want_changed, want_moved = reference_limits.clamp_rows(quats, order, lo, hi, TOLERANCE)
    got, changed, moved = _clamp_rows(quats, order, lo, hi, TOLERANCE)
    assert np.array_equal(changed, want_changed)
    assert 0.3 < changed.mean() < 0.9  # both kinds of rows are tested
    apart = np.abs(got - want).max(axis=1) > 1e-9
    assert apart.mean() < 1e-3, apart.sum()
    assert np.allclose(moved[~apart], want_moved[~apart], atol=1e-9)
    # where they part (a tie between two clamps, tipped by rounding) the C clamp is inside its
    # box wherever the reference's is (at the lock a clamp can be a hair outside in both)
    assert not (_outside(got[apart], order, lo[apart], hi[apart])
                & ~_outside(want[apart], order, lo[apart], hi[apart])).any()
    assert np.array_equal(got[~changed], quats[~changed])  # a row inside is kept as given


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
           lambda q: sum(v * v for v in q) > 1e-3),
       st.sampled_from(ORDERS),
       st.lists(st.integers(-180, 0), min_size=3, max_size=3),
       st.lists(st.integers(0, 180), min_size=3, max_size=3))
def test_the_c_clamp_of_one_rotation(quat, order, lo, hi):
    quats = np.array([quat]) / np.linalg.norm(quat)
    lo, hi = np.radians([lo], dtype=float), np.radians([hi], dtype=float)
    got, changed, moved = _clamp_rows(quats, order, lo, hi, TOLERANCE)
    want, want_changed, want_moved = reference_limits.clamp_rows(quats, order, lo, hi, TOLERANCE)
    assert changed[0] == want_changed[0]
    assert abs(np.linalg.norm(got[0]) - 1) < 1e-12
    assert got[0] @ quats[0] >= 0  # the caller's hemisphere
    if np.abs(got - want).max() <= 1e-9:
        assert abs(moved[0] - want_moved[0]) < 1e-9
    else:
        assert _outside(got, order, lo, hi) <= _outside(want, order, lo, hi)


@pytest.mark.parametrize("order", ORDERS)
def test_the_c_triples_and_the_box_checks_are_the_reference_to_rounding(order):
    quats, lo, hi = _rows(10 + ORDERS.index(order), order)
    triples = euler_from_quaternion(quats, order)
    want_triples = reference_limits.euler_from_quaternion(quats, order)
    off = np.abs(triples - want_triples).max(axis=1) > 1e-9  # a and c at the lock: a tie
    assert off.mean() < 0.01 and np.allclose(triples[:, 1], want_triples[:, 1], atol=1e-9)
    np.testing.assert_allclose(matrix_from_quaternion(quaternion_from_euler(triples, order)),
                               matrix_from_quaternion(quats), atol=1e-6)
    angles = euler_in_box(quats, order, lo, hi)
    want = reference_limits.euler_in_box(quats, order, lo, hi)
    # at the lock the first and last angle are a tie of splits: the rotation is the same
    same = np.abs(angles - want).max(axis=1) < 1e-9
    assert same.mean() > 0.999
    np.testing.assert_allclose(matrix_from_quaternion(quaternion_from_euler(angles[~same], order)),
                               matrix_from_quaternion(quaternion_from_euler(want[~same], order)),
                               atol=1e-6)
    for tolerance in (1e-7, np.radians(0.25)):
        found = outside_box(quats, order, lo, hi, tolerance)
        assert 0.2 < found.mean() < 0.9
        assert (found != reference_limits.outside_box(quats, order, lo, hi, tolerance)
                ).mean() < 1e-3
    first, last = (quaternion_from_euler(a, order) for a in (angles[:-1], angles[1:]))
    strays = halfway_outside(first, last, order, lo[1:], hi[1:], np.radians(0.25))
    want_strays = reference_limits.halfway_outside(first, last, order, lo[1:], hi[1:],
                                                   np.radians(0.25))
    assert 0.05 < strays.mean() and (strays != want_strays).mean() < 1e-3


@pytest.mark.parametrize("order", ORDERS)
def test_the_c_quaternions_of_triples_are_the_reference_to_rounding(order):
    rng = np.random.default_rng(30 + ORDERS.index(order))
    angles = rng.uniform(-2 * np.pi, 2 * np.pi, (5000, 3))
    angles[::9, 1] = np.copysign(np.pi / 2, angles[::9, 1])  # at the lock
    quats = quaternion_from_euler(angles, order)
    np.testing.assert_allclose(quats, reference_limits.quaternion_from_euler(angles, order),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, rtol=0, atol=1e-15)
    assert quaternion_from_euler(np.zeros((0, 3)), order).shape == (0, 4)
    with pytest.raises(ValueError, match="Tait-Bryan"):
        quaternion_from_euler(angles, "xyx")
