"""The joint limits' arithmetic as it was written in numpy before it moved to C
(``slcompile/native/limits.c``): the reference that tests/test_native_limits.py holds the C
kernels to.  ``clamp_rows``, ``euler_from_quaternion``, ``quaternion_from_euler``,
``euler_in_box``, ``outside_box`` and the helpers are the former ``slcompile.body.limits``
functions, unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.body.limits import (
    _EVEN_ORDERS,
    _GIMBAL,
    _LOCK_CLAMP,
    _NEAR_GIMBAL,
    matrix_from_quaternion,
    quaternion_multiply,
)
from slcompile.body.skeleton import AXES

_TWO_PI = 2 * np.pi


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


def halfway_outside(q0, q1, order, lo, hi, tolerance):
    """The halfway check as ``slcompile.solve.interpolate`` wrote it in numpy: the
    quaternions' normalised sum the shorter way, :func:`outside_box` of it."""
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    total = q0 + np.where(dot < 0, -q1, q1)
    return outside_box(total / np.linalg.norm(total, axis=-1, keepdims=True), order, lo, hi,
                       tolerance)


def _wrap(angles: np.ndarray) -> np.ndarray:
    """Angles in (-pi, pi]."""
    return np.pi - np.mod(np.pi - angles, 2 * np.pi)


def _other_euler(angles: np.ndarray) -> np.ndarray:
    """The second Euler triple of the same rotation: (a + pi, pi - b, c + pi)."""
    a, b, c = angles[:, 0], angles[:, 1], angles[:, 2]
    return np.stack([_wrap(a + np.pi), _wrap(np.pi - b), _wrap(c + np.pi)], axis=-1)


def _outside(angles: np.ndarray, lo: np.ndarray, hi: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per angle: is it outside [lo, hi], and its distance round the circle to lo and to hi."""
    inside = (angles >= lo) & (angles <= hi)
    return ~inside, _round_circle(lo - angles), _round_circle(angles - hi)


def _round_circle(x: np.ndarray) -> np.ndarray:
    """``np.mod(x, 2 pi)``: for the differences of two angles in [-pi, pi] (nearly all of
    them, here) by one addition, which a float modulo costs ten times more than; element by
    element, so that a row's result never depends on the other rows."""
    out = np.where(x < 0, x + _TWO_PI, x)
    far = np.abs(x) >= _TWO_PI
    if far.any():
        out[far] = np.mod(x[far], _TWO_PI)
    return out


def box_excess(angles: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Sum over the three angles of how far each lies outside its range (radians)."""
    outside, to_lo, to_hi = _outside(angles, lo, hi)
    return np.where(outside, np.minimum(to_lo, to_hi), 0.0).sum(axis=-1)


def _axis_matrix(axis: int, angles: np.ndarray) -> np.ndarray:
    c, s = np.cos(angles), np.sin(angles)
    m = np.zeros((len(angles), 3, 3))
    j, k = (axis + 1) % 3, (axis + 2) % 3
    m[:, axis, axis] = 1
    m[:, j, j], m[:, j, k], m[:, k, j], m[:, k, k] = c, -s, s, c
    return m


def _row_of_axis_matrix(axis: int, angles: np.ndarray, row: int) -> np.ndarray:
    """Row ``row`` (N, 3) of :func:`_axis_matrix` ``(axis, angles)``."""
    out = np.zeros((len(angles), 3))
    j, k = (axis + 1) % 3, (axis + 2) % 3
    if row == axis:
        out[:, axis] = 1.0
    elif row == j:
        out[:, j], out[:, k] = np.cos(angles), -np.sin(angles)
    else:
        out[:, j], out[:, k] = np.sin(angles), np.cos(angles)
    return out


def _times_axis_matrix(rows: np.ndarray, axis: int, angles: np.ndarray) -> np.ndarray:
    """Row vectors (N, 3) times :func:`_axis_matrix` ``(axis, angles)``, multiplied out."""
    c, s = np.cos(angles), np.sin(angles)
    j, k = (axis + 1) % 3, (axis + 2) % 3
    out = np.empty_like(rows)
    out[:, axis] = rows[:, axis]
    out[:, j] = rows[:, j] * c + rows[:, k] * s
    out[:, k] = rows[:, k] * c - rows[:, j] * s
    return out


def euler_from_quaternion(quats: np.ndarray, order: str) -> np.ndarray:
    """The numpy form of :func:`slcompile.body.limits.euler_from_quaternion` (see its
    docstring)."""
    i, j, k = (AXES.index(a) for a in order)
    sign = 1.0 if order in _EVEN_ORDERS else -1.0
    m = matrix_from_quaternion(quats)
    cos_b = np.hypot(m[:, k, j], m[:, k, k])
    b = np.arctan2(-sign * m[:, k, i], cos_b)
    a = np.arctan2(sign * m[:, k, j], m[:, k, k])
    # R3(c) = R @ R1(a).T @ R2(b).T, a pure rotation about the last axis up to rounding; of
    # it only column i is needed: R @ u with u = R1(a).T @ (row i of R2(b))
    row = _row_of_axis_matrix(j, b, i)
    u = _times_axis_matrix(row, i, a)
    c = np.arctan2(sign * np.einsum("nk,nk->n", m[:, j], u), np.einsum("nk,nk->n", m[:, i], u))
    locked = cos_b < _GIMBAL
    if locked.any():
        # with c = 0, R = R2(b) @ R1(a), so R2(b).T @ R is a pure rotation about the first axis
        rest = np.einsum("nji,njk->nik", _axis_matrix(j, b[locked]), m[locked])
        a[locked] = np.arctan2(sign * rest[:, k, j], rest[:, j, j])
        c[locked] = 0.0
    return np.stack([a, b, c], axis=-1)


def quaternion_from_euler(angles: np.ndarray, order: str) -> np.ndarray:
    """The numpy form of :func:`slcompile.body.limits.quaternion_from_euler` (see its
    docstring)."""
    i, j, k = (AXES.index(a) for a in order)
    if len({i, j, k}) != 3:
        raise ValueError(f"order {order!r}: three different axes (Tait-Bryan) are needed")
    s = 1.0 if order in _EVEN_ORDERS else -1.0
    half = np.asarray(angles, float) / 2
    cos, sin = np.cos(half), np.sin(half)
    ca, cb, cc = cos[:, 0], cos[:, 1], cos[:, 2]
    sa, sb, sc = sin[:, 0], sin[:, 1], sin[:, 2]
    result = np.empty((len(half), 4))
    result[:, 0] = cc * cb * ca + s * sc * sb * sa
    result[:, 1 + i] = cc * cb * sa - s * sc * sb * ca
    result[:, 1 + j] = cc * sb * ca + s * sc * cb * sa
    result[:, 1 + k] = sc * cb * ca - s * cc * sb * sa
    return result
