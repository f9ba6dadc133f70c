"""The joint-limit clamp as it was written in numpy before it moved to C
(``slcompile/native/limits.c``): the reference that tests/test_native_limits.py holds the C
kernel to.  ``clamp_rows`` is the former ``slcompile.body.limits._clamp_rows``, unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.body.limits import (
    _EVEN_ORDERS,
    _LOCK_CLAMP,
    _NEAR_GIMBAL,
    _other_euler,
    _outside,
    _wrap,
    box_excess,
    euler_from_quaternion,
    quaternion_from_euler,
    quaternion_multiply,
)


def clamp_rows(quats: np.ndarray, order: str, lo: np.ndarray, hi: np.ndarray,
                tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numpy form of :func:`slcompile.body.limits._clamp_rows` (see its docstring)."""
    unit = quats / np.linalg.norm(quats, axis=-1, keepdims=True)
    first = euler_from_quaternion(unit, order)
    second = _other_euler(first)
    excess_first, excess_second = box_excess(first, lo, hi), box_excess(second, lo, hi)
    excess = np.minimum(excess_first, excess_second)
    cos_b = np.cos(first[:, 1])
    near_lock = cos_b < _NEAR_GIMBAL
    if near_lock.any():
        rows = np.flatnonzero(near_lock)
        split = _best_gimbal_split(first[rows], lo[rows], hi[rows], order)
        split_excess = np.minimum(box_excess(split, lo[rows], hi[rows]),
                                  box_excess(_other_euler(split), lo[rows], hi[rows]))
        at_lock = _angle_between(unit[rows], quaternion_from_euler(split, order))
        inside_at_lock = (split_excess <= tolerance) & (at_lock <= tolerance)
        excess[rows[inside_at_lock]] = 0.0
        # what is outside is clamped from the split
        first[rows], second[rows] = split, _other_euler(split)
        excess_first[rows] = box_excess(first[rows], lo[rows], hi[rows])
        excess_second[rows] = box_excess(second[rows], lo[rows], hi[rows])
    outside = excess > tolerance
    result = quats.copy()
    moved = np.zeros(len(quats))
    if outside.any():
        # clamp the triple needing the smaller correction (ties: the one nearer the rest pose,
        # the same on both sides)
        both = np.stack([first[outside], second[outside]], axis=1)
        lo_out, hi_out = lo[outside], hi[outside]
        pick = _preferred(np.stack([excess_first[outside], excess_second[outside]], axis=1),
                          both)
        angles = both[np.arange(len(both)), pick]
        target = quaternion_from_euler(_clamp_circular(angles, lo_out, hi_out), order)
        requested = unit[outside]
        distance = _angle_between(requested, target)
        near = np.flatnonzero(cos_b[outside] < _LOCK_CLAMP)
        if len(near):
            rows = np.flatnonzero(outside)[near]
            split = _best_gimbal_split(first[rows], lo[rows], hi[rows], order)
            split[:, 1] = first[rows, 1]
            slid = quaternion_from_euler(_clamp_circular(split, lo[rows], hi[rows]), order)
            slid_distance = _angle_between(requested[near], slid)
            nearer = slid_distance < distance[near]
            target[near[nearer]] = slid[nearer]
            distance[near[nearer]] = slid_distance[nearer]
        target[np.sum(requested * target, axis=-1) < 0] *= -1  # keep the caller's hemisphere
        result[outside] = target
        moved[outside] = distance
    return result, outside, moved


def _angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle (radians) of the rotation taking unit quaternions p (N, 4) to q, accurate also
    for tiny angles (2 arccos(p . q) is not: it cannot resolve less than about 3e-8)."""
    relative = quaternion_multiply(q, p * np.array([1.0, -1.0, -1.0, -1.0]))
    return 2 * np.arctan2(np.linalg.norm(relative[:, 1:], axis=-1), np.abs(relative[:, 0]))


def _best_gimbal_split(angles: np.ndarray, lo: np.ndarray, hi: np.ndarray, order: str
                       ) -> np.ndarray:
    """At gimbal lock (middle angle +-90 degrees) only a + s*c is fixed: pick the split of the
    first and last angle that lies inside their ranges (lo, hi: (N, 3)), or needs the least
    clamping."""
    parity = 1.0 if order in _EVEN_ORDERS else -1.0
    s = -parity * np.sign(angles[:, 1])[:, None]
    fixed = angles[:, :1] + s * angles[:, 2:]
    middle = np.copysign(np.pi / 2, angles[:, 1:2])  # snapped, so that clamping is idempotent
    # the best split has an angle at a range end (or keeps the one given)
    firsts = np.concatenate([angles[:, :1], lo[:, :1], hi[:, :1], fixed - s * lo[:, 2:],
                             fixed - s * hi[:, 2:]], axis=1)
    candidates = np.stack([_wrap(firsts), np.broadcast_to(middle, firsts.shape),
                           _wrap(s * (fixed - firsts))], axis=-1)
    pick = _preferred(box_excess(candidates, lo[:, None], hi[:, None]), candidates)
    return candidates[np.arange(len(angles)), pick]


def _preferred(excess: np.ndarray, triples: np.ndarray) -> np.ndarray:
    """Index along axis 1 of the least excess; ties go to the triple nearest the rest pose,
    which the mirror image ties the same way."""
    size = np.abs(triples).sum(axis=-1)
    return np.argmin(np.round(excess, 9) + 1e-12 * size, axis=1)


def _clamp_circular(angles: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Each angle outside its range moved to the nearer end, going round the circle."""
    outside, to_lo, to_hi = _outside(angles, lo, hi)
    # equally far round the circle: take the end nearer the rest pose (mirror-symmetric)
    tie = np.abs(to_lo - to_hi) <= 1e-12  # np.isclose(rtol=0) for these finite angles
    nearest = np.where(tie, np.where(np.abs(lo) <= np.abs(hi), lo, hi),
                       np.where(to_lo < to_hi, lo, hi))
    return np.where(outside, np.broadcast_to(nearest, angles.shape), angles)


def euler_in_box(quats, order, lo, hi):
    """The former numpy ``slcompile.body.limits.euler_in_box``."""
    angles = euler_from_quaternion(quats, order)
    other = _other_euler(angles)
    better = box_excess(other, lo, hi) < box_excess(angles, lo, hi) - 1e-12
    return np.where(better[:, None], other, angles)


def outside_box(quats, order, lo, hi, tolerance):
    """The former numpy ``slcompile.body.limits.outside_box``."""
    angles = euler_from_quaternion(quats, order)
    outside = box_excess(angles, lo, hi) > tolerance
    rows = np.flatnonzero(outside)
    outside[rows] = box_excess(_other_euler(angles[rows]), lo[rows], hi[rows]) > tolerance
    return outside


def halfway_outside(first, last, order, lo, hi, tolerance):
    """The halfway check as ``slcompile.solve.interpolate`` wrote it in numpy: the triples'
    quaternions, their normalised sum the shorter way, :func:`outside_box` of it."""
    q0, q1 = quaternion_from_euler(first, order), quaternion_from_euler(last, order)
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    total = q0 + np.where(dot < 0, -q1, q1)
    return outside_box(total / np.linalg.norm(total, axis=-1, keepdims=True), order, lo, hi,
                       tolerance)
