"""The densifier's keys' angles, inserted keys and bound's coupling made in C
(slcompile/native/densify.c) against the numpy forms they replaced
(tests/reference_interpolate.py's ``key_angles``, ``densify`` and ``coupling``), to the bit:
for every densifying that compiling the dev dictionary's first signs asks for, for random keys
of limited and free joints (hemispheres mixed, transitions and cuts among the intervals), and
for angles at, near and across gimbal lock."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_interpolate
from conftest import calls_while_compiling
from slcompile import native
from slcompile.body import load_skeleton
from slcompile.body.limits import kernel_order, quaternion_from_euler
from slcompile.solve.interpolate import GIMBAL_FLOOR, PoseInterpolator, _coupling

SKELETON = load_skeleton()
JOINTS = ("r_shoulder", "r_elbow", "r_wrist", "r_index1", "r_index2", "l_shoulder", "l_elbow",
          "skullbase", "l_hip", "temporomandibular")
"""Joints of all four Euler orders the arms and hands use, and free ones (a hip, the jaw)."""


def _same(found: tuple, want: tuple) -> None:
    for got, expected in zip(found, want, strict=True):
        assert got.shape == expected.shape and np.array_equal(got, expected)


def test_the_inserted_keys_are_the_reference_s_over_the_dictionary():
    calls = calls_while_compiling(PoseInterpolator, "densify", 400)
    inserted = 0
    for interpolator, args, kwargs, found in calls:
        _same(found, reference_interpolate.densify(interpolator, *args, **kwargs))
        inserted += len(found[0]) - len(args[0])
    assert len(calls) > 5 and inserted > 1000  # the signs' densifying inserts keys


def _keys(seed: int, count: int) -> tuple[PoseInterpolator, np.ndarray]:
    """Random keys (count, J, 4) of the ``JOINTS``: each limited joint anywhere in its box,
    each free one anywhere, either hemisphere; a joint holds still over some intervals."""
    rng = np.random.default_rng(seed)
    interpolator = PoseInterpolator(SKELETON, JOINTS)
    keys = np.empty((count, len(JOINTS), 4))
    for order, index in interpolator._groups.items():
        if order is None:
            quats = rng.normal(size=(count, len(index), 4))
            quats /= np.linalg.norm(quats, axis=-1, keepdims=True)
        else:
            lo, hi = interpolator._boxes[order]
            angles = rng.uniform(lo, hi, size=(count, len(index), 3))
            quats = quaternion_from_euler(angles.reshape(-1, 3), order).reshape(count, -1, 4)
        keys[:, index] = quats
    keys *= np.where(rng.random((count, len(JOINTS), 1)) < 0.3, -1.0, 1.0)
    still = rng.random((count - 1, len(JOINTS))) < 0.3
    for k in range(1, count):
        keys[k, still[k - 1]] = keys[k - 1, still[k - 1]]
    return interpolator, keys


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(2, 12), least=st.integers(1, 6))
def test_the_inserted_keys_are_the_reference_s_for_random_keys(seed, count, least):
    interpolator, keys = _keys(seed, count)
    rng = np.random.default_rng(seed + 1)
    times = np.cumsum(rng.integers(1, 30, count)).astype(float)
    eased = rng.random(count - 1) < 0.5
    cut = rng.random(count - 1) < 0.2
    found = interpolator.densify(keys, times, eased, least=least, cut=cut)
    _same(found, reference_interpolate.densify(interpolator, keys, times, eased, least=least,
                                               cut=cut))


def test_random_keys_have_keys_inserted_and_turned_over():
    """The random keys above reach what the kernel does: keys inserted, limited joints
    interpolated, some of them into the other hemisphere than their Euler way gives."""
    interpolator, keys = _keys(7, 12)
    times = np.arange(12) * 20.0
    dense, _, where = interpolator.densify(keys, times, np.ones(11, bool), least=4)
    inserted = np.setdiff1d(np.arange(len(dense)), where)
    assert len(inserted) >= 11 * 3
    index = interpolator._groups["zyx"]
    rebuilt = dense[inserted][:, index]
    pair = np.searchsorted(where, inserted) - 1
    start = keys[pair][:, index]
    moved = np.any(keys[pair + 1][:, index] != start, axis=-1)
    changed = np.any(rebuilt != start, axis=-1)
    assert changed[moved].all() and not changed[~moved].any()
    # the kernel keeps each key in its start's hemisphere, whichever way the angles give
    assert (np.sum(rebuilt * start, axis=-1)[moved] >= 0).all()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 12))
def test_the_key_angles_are_the_reference_s(seed, count):
    interpolator, keys = _keys(seed, count)
    moved = np.any(keys[1:] != keys[:-1], axis=-1)
    for order, index in interpolator._groups.items():
        if order is None:
            continue
        found = interpolator._key_angles(order, keys, moved)
        want = reference_interpolate.key_angles(interpolator, order, keys[:, index],
                                                moved[:, index])
        assert found.shape == (count, len(index), 3) and np.array_equal(found, want)
        # a joint holding still keeps its angles, whatever its key (only moved ones are read)
        held = np.flatnonzero(~moved[:, index[0]]) + 1
        assert np.array_equal(found[held, 0], found[held - 1, 0])


def test_the_key_angles_kernel_refuses_arrays_of_the_wrong_shape():
    box = np.zeros((2, 3))
    with pytest.raises(ValueError, match="key_angles"):
        native.key_angles(np.zeros((3, 4, 4)), np.array([0, 4]), np.ones((2, 4), bool), box,
                          box, kernel_order("zyx"))
    with pytest.raises(ValueError, match="key_angles"):
        native.key_angles(np.zeros((3, 4, 4)), np.array([0, 1]), np.ones((3, 4), bool), box,
                          box, kernel_order("zyx"))


@pytest.mark.parametrize("bad", ["moved", "slots", "index", "out"])
def test_the_kernel_refuses_arrays_of_the_wrong_shape(bad):
    out = np.zeros((5, 3, 4))
    args = dict(angles=np.zeros((3, 2, 3)), index=np.array([0, 2]),
                moved=np.ones((2, 3), bool), pair=np.array([0, 1]), slots=np.array([1, 3]),
                fraction=np.array([0.5, 0.5]))
    if bad == "moved":
        args["moved"] = np.ones((3, 3), bool)
    elif bad == "slots":
        args["slots"] = np.array([1, 5])
    elif bad == "index":
        args["index"] = np.array([0, 3])
    else:
        out = np.zeros((5, 3, 4), np.float32)
    with pytest.raises(ValueError, match="inserted_keys"):
        native.inserted_keys(out, order=kernel_order("zyx"), **args)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(0, 40))
def test_the_coupling_is_the_reference_s(seed, rows):
    rng = np.random.default_rng(seed)
    first, last = rng.uniform(-np.pi, np.pi, size=(2, rows, 5, 3))
    # middle angles at the lock, a hair either side of it, crossing it and at zero
    lock = rng.choice([np.pi / 2, -np.pi / 2, np.nextafter(np.pi / 2, 0), 0.0, np.nan],
                      size=(2, rows, 5))
    pick = rng.random((2, rows, 5)) < 0.4
    first[..., 1] = np.where(pick[0], lock[0], first[..., 1])
    last[..., 1] = np.where(pick[1], lock[1], last[..., 1])
    found = _coupling(first, last)
    assert found.shape == (rows, 5)
    assert np.array_equal(found, reference_interpolate.coupling(first, last), equal_nan=True)


def test_the_coupling_is_weighted_up_near_the_lock_and_floored():
    turn = np.array([[0.0, 0.2, 0.0]])
    far, near = np.array([[0.0, 0.1, 0.0]]), np.array([[0.0, 1.5, 0.0]])
    assert _coupling(far, far + turn)[0] == 0.0  # one angle changing: no product
    both = np.array([[0.1, 0.1, 0.0]])
    assert _coupling(far, far + both)[0] < _coupling(near, near + both)[0]
    across = np.array([[0.0, 1.5, 0.0]]), np.array([[0.1, 1.7, 0.0]])
    assert _coupling(*across)[0] == pytest.approx(0.1 * 0.2 / GIMBAL_FLOOR ** 2)
    with pytest.raises(ValueError, match="_coupling"):
        _coupling(np.zeros((2, 3)), np.zeros((3, 3)))
