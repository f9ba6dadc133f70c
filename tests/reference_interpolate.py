"""The densifier's check of its steps and its inserted keys as they were written in numpy
before they moved to C (``slcompile/native/slerps.c``, ``densify.c``): the references that
tests/test_native_slerps.py and test_native_densify.py hold the C kernels to.
``slerps_inside``, ``strays_along``, ``lock_sine_along`` and ``key_angles`` are the former
``slcompile.solve.interpolate.PoseInterpolator._slerps_inside``, ``_strays_along``,
``_lock_sine_along`` and ``_key_angles`` (of the group's own columns), unchanged but for taking
the interpolator as their first argument; ``densify`` is the former ``densify`` with its steps
found as the interpolator finds them (the part that stayed Python); ``coupling`` is the former
``slcompile.solve.interpolate._coupling``."""

from __future__ import annotations

import numpy as np

from slcompile.body.limits import (clamp_distance, euler_in_box, halfway_outside, outside_box,
                                   quaternion_from_euler)
from slcompile.solve.interpolate import (GIMBAL_FLOOR, INSIDE_RADIANS, LOCK_PASS, LOCK_SAMPLES,
                                         NEAREST_SPREAD, SLERP_PRODUCT, _insertions, _sine_form)
from slcompile.solve.quaternions import slerp
from slcompile.solve.timing import minimum_jerk


def slerps_inside(self, angles: dict, coupled: dict, pairs: np.ndarray, counts: np.ndarray,
                  eased: np.ndarray, near_lock: bool = False) -> np.ndarray:
    """For the intervals ``pairs`` (after key ``pairs[i]``), split into ``counts[i]``
    steps (at minimum-jerk fractions where ``eased``), whether a viewer's slerp between
    the steps stays within the box of every joint that the bound does not already clear
    (``coupled``: its products per interval and joint), up to ``INSIDE_RADIANS`` halfway
    through each step (where a slerp strays furthest).  ``near_lock``: the intervals are
    near gimbal lock, where a slerp strays in a narrow spike as it passes the lock: a step
    whose Euler way crosses it, or whose slerp comes within ``LOCK_PASS`` of it, is checked
    along its length too (:func:`strays_along`)."""
    inside = np.ones(len(pairs), bool)
    for order in self._groups:
        if order is None:
            continue
        # the (interval, joint) pairs the bound does not clear, each split in its steps
        interval, joint = np.nonzero(coupled[order][pairs] > SLERP_PRODUCT)
        if not len(interval):
            continue
        points = counts[interval] + 1
        entry = np.repeat(np.arange(len(interval)), points)
        step = np.arange(len(entry)) - np.repeat(np.cumsum(points) - points, points)
        uniform = step / counts[interval][entry]
        fraction = np.where(eased[interval][entry], minimum_jerk(uniform), uniform)
        pair, moving = pairs[interval][entry], joint[entry]
        first = angles[order][pair, moving]
        steps = first + fraction[:, None] * (angles[order][pair + 1, moving] - first)
        starts = np.flatnonzero(step < counts[interval][entry])
        lo, hi = self._boxes[order]
        quats = quaternion_from_euler(steps, order)  # once each: most end one step, start
        strays = halfway_outside(quats[starts], quats[starts + 1], order,  # the next
                                 lo[moving[starts]], hi[moving[starts]], INSIDE_RADIANS)
        if near_lock:
            # the steps whose Euler way crosses the lock (the slerp between its ends then
            # takes another way, which can leave the box far), and those whose slerp comes
            # within LOCK_PASS of the lock (anywhere: one can dip nearer than either end),
            # are sampled along their length and around where the slerp comes nearest
            # (the spike is there), by how far the limits would turn each point
            b0, b1 = steps[starts, 1], steps[starts + 1, 1]
            sine, nearest = lock_sine_along(order, quats[starts], quats[starts + 1])
            close = np.flatnonzero(((np.abs(b0) - np.pi / 2) * (np.abs(b1) - np.pi / 2) < 0)
                                   | (sine > np.sqrt(1 - LOCK_PASS ** 2)))
            strays[close] |= strays_along(self, order, quats[starts[close]],
                                          quats[starts[close] + 1], moving[starts[close]],
                                          nearest[close])
        inside[interval[entry[starts]][strays]] = False
    return inside


def strays_along(self, order: str, q0: np.ndarray, q1: np.ndarray, joint: np.ndarray,
                 nearest: np.ndarray) -> np.ndarray:
    """Whether the slerp from q0 to q1 (N, 4; joints ``joint`` of Euler ``order``) leaves
    the joint's box by more than ``INSIDE_RADIANS`` at any of its ``LOCK_SAMPLES``-ths or
    within ``NEAREST_SPREAD`` of ``nearest`` (N,: the fraction where it comes nearest the
    lock), by how far the limits would turn it (:func:`clamp_distance`; a point whose
    triple is within the tolerance of its box is that near it, as the angles' excess
    bounds the turn, so only the others are measured)."""
    lo, hi = self._boxes[order]
    share = np.concatenate([
        np.broadcast_to(np.arange(1, LOCK_SAMPLES)[:, None] / LOCK_SAMPLES,
                        (LOCK_SAMPLES - 1, len(q0))),
        np.clip(nearest[None] + NEAREST_SPREAD[:, None], 0.0, 1.0)])
    shape = (len(share), len(q0), 4)
    points = slerp(np.broadcast_to(q0, shape), np.broadcast_to(q1, shape),
                   share[..., None]).reshape(-1, 4)
    box = np.tile(joint, len(share))
    far = outside_box(points, order, lo[box], hi[box], INSIDE_RADIANS)
    out = np.flatnonzero(far)
    far[out] = clamp_distance(points[out], order, lo[box[out]], hi[box[out]]) > INSIDE_RADIANS
    return far.reshape(len(share), -1).any(axis=0)


def lock_sine_along(order: str, q0: np.ndarray, q1: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The largest |sin| of the middle angle of Euler ``order`` along the slerp from q0 to q1
    (N, 4 each), and the fraction of the way where it is, exactly: the sine is an entry of
    the rotation matrix, a quadratic form in the quaternion, so along the arc q0 cos t +
    u sin t it is a + r cos(2 t - phi), whose extremes are found in closed form (1 where the
    slerp passes the lock)."""
    form = _sine_form(order)
    q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)
    cos = np.clip(np.sum(q0 * q1, axis=-1), -1.0, 1.0)
    angle = np.arccos(cos)
    along = q1 - cos[:, None] * q0
    norm = np.linalg.norm(along, axis=-1, keepdims=True)
    u = np.where(norm > 1e-12, along / np.maximum(norm, 1e-12), 0.0)
    formed_q0, formed_u = q0 @ form, u @ form
    a, b, c = (np.sum(q0 * formed_q0, axis=-1), np.sum(u * formed_q0, axis=-1),
               np.sum(u * formed_u, axis=-1))
    mean, r, phi = (a + c) / 2, np.hypot((a - c) / 2, b), np.arctan2(b, (a - c) / 2)
    # 2t runs over [0, 2 angle]: its ends and the extremes phi + k pi inside
    ends = np.stack([np.zeros_like(angle), 2 * angle], axis=-1)
    turns = np.clip(phi[:, None] + np.pi * np.arange(-2, 3), 0.0, 2 * angle[:, None])
    twice = np.concatenate([ends, turns], axis=-1)
    sine = np.abs(mean[:, None] + r[:, None] * np.cos(twice - phi[:, None]))
    best = np.argmax(sine, axis=-1)
    rows = np.arange(len(q0))
    return sine[rows, best], np.where(angle > 0, twice[rows, best] / np.maximum(
        2 * angle, 1e-300), 0.0)


def densify(self, keys: np.ndarray, times: np.ndarray, eased: np.ndarray | None = None,
            least: int = 1, cut: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The former ``PoseInterpolator.densify``: its steps as the interpolator finds them
    (``_steps_needed``, ``_insertions``: unchanged), its inserted keys made in numpy."""
    if len(keys) < 2 or not len(self.joints):
        return keys, times, np.arange(len(keys))
    eased = np.zeros(len(keys) - 1, bool) if eased is None else np.asarray(eased, bool)
    needed, moved, angles = self._steps_needed(keys, eased, least, cut)
    if needed.max() <= 1:
        return keys, times, np.arange(len(keys))
    pair, uniform, fraction, positions, slots = _insertions(needed, eased)
    out_keys = np.empty((positions[-1] + 1, len(self.joints), 4))
    out_times = np.empty(positions[-1] + 1)
    out_keys[positions], out_times[positions] = keys, times
    out_times[slots] = times[pair] + uniform * (times[pair + 1] - times[pair])
    # each inserted key starts as its interval's first; the joints that move over the
    # interval are interpolated (most finger joints hold still and keep their key), each
    # (key, joint) found by its row in the flat (keys * joints, 4) view
    out_keys[slots] = keys[pair]
    flat_keys = out_keys.reshape(-1, 4)
    moves = moved[pair]
    for order, index in self._groups.items():
        which, column = np.nonzero(moves[:, index])
        if not len(which):
            continue
        joint = index[column]
        rows = slots[which] * len(self.joints) + joint
        start = flat_keys[rows]
        if order is None:
            flat_keys[rows] = slerp(start, keys[pair[which] + 1, joint], fraction[which])
            continue
        group_angles = angles[order].reshape(-1, 3)
        first_rows = pair[which] * len(index) + column
        first = group_angles[first_rows]
        wanted = first + fraction[which, None] * (group_angles[first_rows + len(index)]
                                                  - first)
        rebuilt = quaternion_from_euler(wanted, order)
        flip = np.sum(rebuilt * start, axis=-1) < 0
        flat_keys[rows] = np.negative(rebuilt, out=rebuilt, where=flip[:, None])
    return out_keys, out_times, positions


def coupling(first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """The former ``_coupling``: the bound's products of Euler angles ``first`` to ``last``."""
    turn = np.abs(last - first)
    products = np.maximum.reduce([turn[..., 0] * turn[..., 1], turn[..., 1] * turn[..., 2],
                                  turn[..., 0] * turn[..., 2]])
    middle = np.stack([first[..., 1], last[..., 1], (first[..., 1] + last[..., 1]) / 2])
    crosses = (np.abs(first[..., 1]) - np.pi / 2) * (np.abs(last[..., 1]) - np.pi / 2) < 0
    nearness = np.where(crosses, 0.0, np.abs(np.cos(middle)).min(axis=0))
    return products / np.maximum(nearness, GIMBAL_FLOOR) ** 2


def key_angles(self, order: str, quats: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """The former ``PoseInterpolator._key_angles``: the Euler angles of keys (K, J_g, 4) of
    one order group, worked out only where a joint's key differs from the one before."""
    changed = np.ones(quats.shape[:2], bool)
    changed[1:] = moved
    lo, hi = self._boxes[order]
    key, joint = np.nonzero(changed)
    found = euler_in_box(quats[key, joint], order, lo[joint], hi[joint])
    # each entry takes the angles of the last changed key of its joint
    last = np.where(changed, np.arange(len(quats))[:, None], 0)
    np.maximum.accumulate(last, axis=0, out=last)
    slot = np.full(quats.shape[:2], -1)
    slot[key, joint] = np.arange(len(key))
    return found[slot[last, np.arange(quats.shape[1])[None]]]
