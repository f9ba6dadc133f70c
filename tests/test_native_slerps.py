"""The densifier's C check of its steps (slcompile/native/slerps.c) against the numpy form it
replaced (tests/reference_interpolate.py): the same intervals found inside, for every check the
dev dictionary's first signs ask for and for turns of the shoulder and elbow near and across
gimbal lock; and the nearest a step's slerp comes to the lock, to rounding."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_interpolate
from conftest import calls_while_compiling
from slcompile import native
from slcompile.body import load_skeleton
from slcompile.body.limits import euler_from_quaternion
from slcompile.solve import interpolate
from slcompile.solve.interpolate import PoseInterpolator, _coupling, _slerp_check
from slcompile.solve.quaternions import slerp

SKELETON = load_skeleton()
ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")


@pytest.fixture(scope="module")
def dictionary_checks():
    """Every check of its steps that compiling the dev dictionary's first 400 entries makes:
    the interpolator and the arguments, with what the C found."""
    return calls_while_compiling(PoseInterpolator, "_slerps_inside", 400)


def test_the_c_check_finds_what_the_reference_found_over_the_dictionary(dictionary_checks):
    near_lock = [c for c in dictionary_checks if c[2].get("near_lock")]
    assert len(dictionary_checks) > 20 and near_lock  # both kinds of check are made
    intervals = outside = 0
    for interpolator, args, kwargs, found in dictionary_checks:
        want = reference_interpolate.slerps_inside(interpolator, *args, **kwargs)
        assert np.array_equal(found, want)
        intervals, outside = intervals + len(found), outside + int((~found).sum())
    assert 0 < outside < intervals  # intervals of both kinds


def _turns(seed: int, count: int, near_lock: bool):
    """Keys of the joints of an interpolator (shoulders and an elbow) and the bound's products
    of each interval: jumps across their boxes; or, ``near_lock``, walks with the middle
    angle within a degree or so of 90 (on the side the box reaches past it, so that a way
    crosses the lock) and every product infinite (near the lock the densifier checks every
    interval)."""
    rng = np.random.default_rng(seed)
    interpolator = PoseInterpolator(SKELETON, ("r_shoulder", "r_elbow", "l_shoulder"))
    angles, coupled = {}, {}
    for order, (lo, hi) in interpolator._boxes.items():
        if near_lock:
            walk = rng.normal(scale=0.05 * (1 + seed % 3) ** 2, size=(count, len(lo), 3))
            found = np.clip(rng.uniform(lo, hi) + np.concatenate(
                [np.zeros((1, len(lo), 3)), np.cumsum(walk, axis=0)]), lo, hi)
            middle = np.pi / 2 + rng.normal(scale=0.02, size=found.shape[:2])
            found[:, :, 1] = np.clip(np.where(lo[:, 1] < -np.pi / 2, -middle, middle),
                                     lo[:, 1], hi[:, 1])
            coupled[order] = np.full((count, len(lo)), np.inf)
        else:
            found = rng.uniform(lo, hi, size=(count + 1, len(lo), 3))
            coupled[order] = _coupling(found[:-1], found[1:])
        angles[order] = found
    return interpolator, angles, coupled


@pytest.mark.parametrize("near_lock", [False, True])
def test_the_c_check_finds_what_the_reference_found_for_large_turns(near_lock):
    inside = outside = 0
    for seed in range(6):
        interpolator, angles, coupled = _turns(seed, 60, near_lock)
        rng = np.random.default_rng(seed + 10)
        pairs = rng.permutation(60)[:40]
        counts = rng.integers(1, 5 if near_lock else 9, len(pairs))
        eased = rng.random(len(pairs)) < 0.5
        args = (angles, coupled, pairs, counts, eased)
        want = reference_interpolate.slerps_inside(interpolator, *args, near_lock=near_lock)
        got = interpolator._slerps_inside(*args, near_lock=near_lock)
        assert np.array_equal(got, want)
        inside, outside = inside + int(want.sum()), outside + int((~want).sum())
    assert inside and outside  # both answers were found


def test_an_interval_found_straying_before_is_not_looked_at_again():
    order = SKELETON.limits_of("r_shoulder").order
    interpolator, angles, coupled = _turns(0, 20, False)
    angles, coupled, (lo, hi) = angles[order], coupled[order], interpolator._boxes[order]
    pairs, counts = np.arange(20), np.ones(20, int)
    eased = np.zeros(20, bool)
    inside = np.ones(20, bool)
    native.slerps_inside(_slerp_check(order), angles, coupled, pairs, counts, eased, lo, hi,
                         False, inside)
    assert (~inside).any() and inside.any()
    marked = np.zeros(20, bool)  # none left to check: none is changed
    native.slerps_inside(_slerp_check(order), angles, coupled, pairs, counts, eased, lo, hi,
                         False, marked)
    assert not marked.any()
    with pytest.raises(ValueError):
        native.slerps_inside(_slerp_check(order), angles, coupled, pairs + 1, counts, eased,
                             lo, hi, False, np.ones(20, bool))


def _step_pairs(seed: int, count: int = 20):
    rng = np.random.default_rng(seed)
    q0 = rng.normal(size=(count, 4))
    q1 = q0 + rng.uniform(0.05, 1.0) * rng.normal(size=(count, 4))
    return tuple(q / np.linalg.norm(q, axis=1, keepdims=True) for q in (q0, q1))


@pytest.mark.parametrize("order", ORDERS)
def test_the_c_nearest_to_the_lock_is_the_reference_to_rounding(order):
    q0, q1 = _step_pairs(ORDERS.index(order), 2000)
    sine, nearest = native.lock_sine_rows(_slerp_check(order), q0, q1)
    want_sine, want_nearest = reference_interpolate.lock_sine_along(order, q0, q1)
    np.testing.assert_allclose(sine, want_sine, rtol=0, atol=1e-12)
    np.testing.assert_allclose(nearest, want_nearest, rtol=0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(ORDERS))
def test_the_nearest_a_slerp_comes_to_the_lock_is_found_exactly(seed, order):
    q0, q1 = _step_pairs(seed)
    sine, where = native.lock_sine_rows(_slerp_check(order), q0, q1)
    fractions = np.linspace(0.0, 1.0, 801)
    along = np.abs(np.sin(np.stack([euler_from_quaternion(slerp(q0, q1, f), order)[:, 1]
                                    for f in fractions])))
    assert np.all(sine >= along.max(axis=0) - 1e-9)
    assert np.allclose(sine, along.max(axis=0), atol=1e-5)
    at = np.abs(np.sin(np.array([euler_from_quaternion(slerp(q0[i], q1[i], where[i])[None],
                                                       order)[0, 1] for i in range(20)])))
    assert np.allclose(at, sine, atol=1e-9)


def test_the_check_takes_the_interpolators_constants():
    check = _slerp_check("zyx")
    assert check.tolerance == interpolate.INSIDE_RADIANS
    assert check.slerp_product == interpolate.SLERP_PRODUCT
    assert check.lock_samples == interpolate.LOCK_SAMPLES
    assert list(check.spread)[: check.spread_count] == list(interpolate.NEAREST_SPREAD)
    assert np.array_equal(np.array(check.form), interpolate._sine_form("zyx"))
