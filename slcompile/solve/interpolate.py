"""Interpolating between two poses inside the joint limits.

A limited joint's range is a box in its Euler angles (``lexicon/skeleton/limits.json``), so a
straight line between two poses in those angles never leaves it, where a slerp between the same
two rotations can (an elbow turned from rest to Rx(flexion) Ry(pronation) passes through
rotations with some of the locked z).  :class:`PoseInterpolator` therefore interpolates each
limited joint's Euler angles and slerps only the free ones; :meth:`~PoseInterpolator.densify`
puts keys between poses as the bound on a slerp's straying asks (the products of angle
changes), or fewer where the slerps between fewer keys are checked to stay inside.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from slcompile import native
from slcompile.body.limits import (LIMIT_THRESHOLDS, euler_in_box, kernel_order,
                                   matrix_from_quaternion, quaternion_from_euler)
from slcompile.body.skeleton import AXES, Skeleton
from slcompile.solve.quaternions import any_of_four, slerp
from slcompile.solve.timing import minimum_jerk


MEMO_POSES = 4096
GIMBAL_FLOOR = 0.45
"""The cosine of the middle angle below which intervals are weighted as if at it (lower adds
keys near gimbal lock: 0.2 gave the same plausibility with twice the keys)."""
EASE_PEAK = 1.875
INSIDE_RADIANS = np.radians(0.25)
"""How far outside its box a joint's slerp may be where :meth:`PoseInterpolator.densify`
checks it (the conformance judge's tolerance is 0.5 degrees)."""
FEWER_STEPS = (0.0, 0.25, 0.5)
"""Shares of the bound's step count tried, in turn, before the bound is used (measured on
the dev dictionary: 40% fewer keys, the same plausibility)."""
LOCK_NEARNESS = np.sin(np.radians(10.0))
"""The cosine of the middle angle at an end of an interval below which its slerps are
checked, not bounded (as are those of an interval whose middle angle crosses the lock)."""
LOCK_DOUBLINGS = 4
"""Times the steps of an interval near gimbal lock are doubled while its slerps leave the box."""
LOCK_SAMPLES = 16
"""A step passing near gimbal lock is checked at its sixteenths (a slerp passing near the lock
strays in a spike a tenth of the step wide: 0.8 degrees at 0.2, none at 0.25)."""
NEAREST_SPREAD = np.arange(-3, 4) / 96
"""Fractions around where a step's slerp comes nearest the lock at which it is checked too: the
spike is there, and can be narrower than a sixteenth (0.9 degrees out at a point the
sixteenths missed)."""
LOCK_PASS = np.sin(np.radians(5.0))
"""The cosine of the middle angle below which a step's slerp, anywhere along it, is checked
along its length, not at its middle only (as is a step whose Euler way crosses the lock)."""
SLERP_PRODUCT = 0.02
"""Largest product of two Euler-angle changes (radians squared) between neighbouring keys:
the slerp between them strays from the limits' box by about an eighth of it (measured: 0.127
to 0.132 for the elbow, more for joints near the edge of their box), so about a quarter
of a degree."""


@dataclass(frozen=True, eq=False)
class PoseInterpolator:
    """Interpolation over a fixed list of joints: poses are arrays (J, 4) of (w, x, y, z)."""

    skeleton: Skeleton
    joints: tuple[str, ...]
    _groups: dict = field(default_factory=dict, repr=False)
    _boxes: dict = field(default_factory=dict, repr=False)
    _seen: dict = field(default_factory=dict, repr=False)
    """Euler angles of poses met before (a sign's anchor poses come back as the start of the
    next transition), by the pose's bytes; bounded by ``MEMO_POSES``."""

    def __post_init__(self) -> None:
        groups: dict[str | None, list[int]] = {}
        for index, joint in enumerate(self.joints):
            limits = self.skeleton.limits_of(joint)
            groups.setdefault(limits.order if limits is not None else None, []).append(index)
        self._groups.update({k: np.array(v) for k, v in groups.items()})
        for order, index in self._groups.items():
            if order is None:
                continue
            ranges = [self.skeleton.limits_of(self.joints[i]).ranges_in_order for i in index]
            self._boxes[order] = (np.radians([[r.lo for r in rs] for rs in ranges]),
                                  np.radians([[r.hi for r in rs] for rs in ranges]))

    def _angles(self, order: str, quats: np.ndarray) -> np.ndarray:
        """Euler angles (K, J_g, 3) of quaternions (K, J_g, 4) of one order group, each in its
        joint's box where the rotation has a triple there."""
        lo, hi = self._boxes[order]
        k = len(quats)
        flat = euler_in_box(quats.reshape(-1, 4), order, np.tile(lo, (k, 1)),
                            np.tile(hi, (k, 1)))
        return flat.reshape(k, -1, 3)

    def _key_angles(self, order: str, keys: np.ndarray, moved: np.ndarray) -> np.ndarray:
        """:meth:`_angles` of the order group's joints in keys (K, J, 4), worked out only
        where a joint's key differs from its key before (``moved``, (K - 1, J); the rest
        repeat: a joint holding still keeps its angles).  In C (``slcompile/native/
        densify.c``; the numpy form it replaced is tests/reference_interpolate.py's
        ``key_angles``)."""
        lo, hi = self._boxes[order]
        return native.key_angles(keys, self._groups[order], moved, lo, hi, kernel_order(order))

    def _pose_angles(self, pose: np.ndarray) -> dict[str, np.ndarray]:
        """Per order group, the pose's Euler angles (J_g, 3) in the joints' boxes."""
        key = pose.tobytes()
        found = self._seen.get(key)
        if found is None:
            if len(self._seen) >= MEMO_POSES:
                self._seen.clear()
            found = {order: self._angles(order, pose[index][None])[0]
                     for order, index in self._groups.items() if order is not None}
            self._seen[key] = found
        return found

    def remember(self, poses: np.ndarray) -> None:
        """Work out the Euler angles of many poses (N, J, 4) at once, for the transitions
        (:meth:`keys_needed`, :meth:`between`) that start or end at them."""
        poses = np.asarray(poses, float)
        fresh = {pose.tobytes(): pose for pose in poses if pose.tobytes() not in self._seen}
        if not fresh or len(fresh) > MEMO_POSES:
            return
        if len(self._seen) + len(fresh) > MEMO_POSES:
            self._seen.clear()
        stacked = np.stack(list(fresh.values()))
        angles = {order: self._angles(order, stacked[:, index])
                  for order, index in self._groups.items() if order is not None}
        for row, key in enumerate(fresh):
            self._seen[key] = {order: found[row] for order, found in angles.items()}

    def keys_needed(self, start: np.ndarray, end: np.ndarray) -> int:
        """How many intervals the way from ``start`` to ``end`` needs so that a viewer's slerp
        between neighbouring keys stays within the limits: a slerp leaves a joint's Euler box
        by about an eighth of the product of two of its angle changes (radians), which each
        interval keeps below ``SLERP_PRODUCT``."""
        worst = 0.0
        first, last = self._pose_angles(start), self._pose_angles(end)
        for order in first:
            worst = max(worst, float(_coupling(first[order], last[order]).max(initial=0.0)))
        # minimum-jerk keys are densest at the ends: the middle intervals are up to 1.875
        # times the average
        return max(1, int(np.ceil(EASE_PEAK * np.sqrt(worst / SLERP_PRODUCT))))

    def between(self, start: np.ndarray, end: np.ndarray, fractions: np.ndarray) -> np.ndarray:
        """Poses (F, J, 4) at ``fractions`` (F,) of the way from ``start`` to ``end``."""
        fractions = np.asarray(fractions, float)
        out = np.empty((len(fractions), len(self.joints), 4))
        start_angles, end_angles = self._pose_angles(start), self._pose_angles(end)
        for order, index in self._groups.items():
            a, b = start[index], end[index]
            if order is None:
                out[:, index] = slerp(np.broadcast_to(a, (len(fractions),) + a.shape),
                                      np.broadcast_to(b, (len(fractions),) + b.shape),
                                      fractions[:, None])
                continue
            first, last = start_angles[order], end_angles[order]
            turn = last - first
            wanted = first[None] + fractions[:, None, None] * turn[None]
            rebuilt = quaternion_from_euler(wanted.reshape(-1, 3), order).reshape(
                len(fractions), len(index), 4)
            # keep each key in the hemisphere of the start, as the emitter expects continuity
            flip = np.sum(rebuilt * a[None], axis=-1) < 0
            out[:, index] = np.where(flip[..., None], -rebuilt, rebuilt)
        return out

    def densify(self, keys: np.ndarray, times: np.ndarray, eased: np.ndarray | None = None,
                least: int = 1, cut: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Keys (K, J, 4) at ``times`` (K,) with more keys inserted, by Euler-angle
        interpolation, between neighbours that a viewer's slerp would take out of the limits
        (see :meth:`keys_needed`); also where each given key is in the result.  An interval
        marked in ``eased`` (K - 1,) is a transition: it gets at least ``least`` intervals,
        its keys at minimum-jerk fractions of the way (at even fractions of its time).  An
        interval marked in ``cut`` gets no keys (it joins the keys of two signs).  The limited
        joints' inserted keys are made in C (``slcompile/native/densify.c``; the numpy form
        it replaced is tests/reference_interpolate.py's ``densify``)."""
        if len(keys) < 2 or not len(self.joints):
            return keys, times, np.arange(len(keys))
        eased = np.zeros(len(keys) - 1, bool) if eased is None else np.asarray(eased, bool)
        needed, moved, angles = self._steps_needed(keys, eased, least, cut)
        if needed.max() <= 1:
            return keys, times, np.arange(len(keys))
        pair, uniform, fraction, positions, slots = _insertions(needed, eased)
        # each inserted key starts as its interval's first (one gather: the keys after each
        # given one are its interval's); the joints that move over the interval are then
        # interpolated (most finger joints hold still and keep their key)
        source = np.repeat(np.arange(len(keys)), np.append(needed, 1))
        out_keys = np.asarray(keys, float)[source]
        out_times = np.asarray(times, float)[source]
        out_times[slots] = times[pair] + uniform * (times[pair + 1] - times[pair])
        for order, index in self._groups.items():
            if order is not None:
                native.inserted_keys(out_keys, angles[order], index, moved, pair, slots,
                                     fraction, kernel_order(order))
                continue
            # free joints slerped, each (key, joint) found by its row in the flat view
            which, column = np.nonzero(moved[pair][:, index])
            if len(which):
                joint = index[column]
                rows = slots[which] * len(self.joints) + joint
                flat_keys = out_keys.reshape(-1, 4)
                flat_keys[rows] = slerp(flat_keys[rows], keys[pair[which] + 1, joint],
                                        fraction[which])
        return out_keys, out_times, positions

    def _steps_needed(self, keys: np.ndarray, eased: np.ndarray, least: int,
                      cut: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, dict]:
        """:meth:`densify`'s steps per interval (K - 1,), with which joints move over each
        (K - 1, J) and the keys' Euler angles per order group (K, J_g, 3)."""
        needed = np.where(eased, least, 1)
        moved = any_of_four(keys[1:] != keys[:-1])  # (K - 1, J)
        angles, coupled = {}, {}
        for order, index in self._groups.items():
            if order is None:
                continue
            angles[order] = self._key_angles(order, keys, moved)
            coupled[order] = _coupling(angles[order][:-1], angles[order][1:])
            root = np.sqrt(coupled[order].max(axis=-1) / SLERP_PRODUCT)
            # minimum-jerk keys are densest at the ends: the middle intervals are up to 1.875
            # times the average
            wanted = np.ceil(np.where(eased, EASE_PEAK * root, root)).astype(int)
            needed = np.maximum(needed, wanted)
        base = np.where(eased, least, 1)
        if cut is not None:
            needed[np.asarray(cut, bool)] = 1
            base[np.asarray(cut, bool)] = 1
        # the bound is loose (a slerp near the box's middle stays inside it): fewer steps
        # where the slerps between them are checked to stay inside
        for share in FEWER_STEPS:
            more = np.flatnonzero(needed > base)
            if not len(more):
                break
            fewer = np.maximum(base[more], np.ceil(needed[more] * share).astype(int))
            trial = more[fewer < needed[more]]
            fewer = fewer[fewer < needed[more]]
            if len(trial):
                inside = self._slerps_inside(angles, coupled, trial, fewer, eased[trial])
                needed[trial[inside]] = fewer[inside]
        self._steps_near_lock(angles, coupled, needed, eased, cut)
        return needed, moved, angles

    def _steps_near_lock(self, angles: dict, coupled: dict, needed: np.ndarray,
                         eased: np.ndarray, cut: np.ndarray | None) -> None:
        """Near gimbal lock the bound fails (a slerp a degree long can swing the first and
        last angles by ten): there (at an end, or crossing it) every interval's slerps are
        checked and its steps doubled, up to ``LOCK_DOUBLINGS`` times, until they stay inside
        (``needed`` is changed)."""
        near, checked = np.zeros(len(needed), bool), {}
        for order, found in angles.items():
            middle = found[:, :, 1]  # (K, J)
            nearness = np.abs(np.cos(middle))
            crosses = (np.abs(middle[:-1]) - np.pi / 2) * (np.abs(middle[1:]) - np.pi / 2) < 0
            lock = crosses | (np.minimum(nearness[:-1], nearness[1:]) < LOCK_NEARNESS)
            checked[order] = np.where(lock, np.inf, coupled[order])
            near |= lock.any(axis=1)
        if cut is not None:
            near &= ~np.asarray(cut, bool)
        pairs = np.flatnonzero(near)
        for _ in range(LOCK_DOUBLINGS):
            if not len(pairs):
                return
            inside = self._slerps_inside(angles, checked, pairs, needed[pairs], eased[pairs],
                                         near_lock=True)
            pairs = pairs[~inside]
            needed[pairs] *= 2

    def _slerps_inside(self, angles: dict, coupled: dict, pairs: np.ndarray,
                       counts: np.ndarray, eased: np.ndarray, near_lock: bool = False
                       ) -> np.ndarray:
        """For the intervals ``pairs`` (after key ``pairs[i]``), split into ``counts[i]``
        steps (at minimum-jerk fractions where ``eased``), whether a viewer's slerp between
        the steps stays within the box of every joint that the bound does not already clear
        (``coupled``: its products per interval and joint), up to ``INSIDE_RADIANS`` halfway
        through each step (where a slerp strays furthest).  ``near_lock``: the intervals are
        near gimbal lock, where a slerp strays in a narrow spike as it passes the lock: a step
        whose Euler way crosses the lock (the slerp between its ends then takes another way,
        which can leave the box far), or whose slerp comes within ``LOCK_PASS`` of it
        (anywhere: one can dip nearer than either end; found exactly, as the sine of the
        middle angle along the arc is a + r cos(2 t - phi) of a quadratic form,
        :func:`_sine_form`), is checked along its length too: at its ``LOCK_SAMPLES``-ths
        and within ``NEAREST_SPREAD`` of where it comes nearest the lock (the spike is
        there), by how far the limits would turn each point.

        Worked out interval by interval in C (``slcompile/native/slerps.c``), each interval
        left at its first step found straying; the numpy form it replaced is
        tests/reference_interpolate.py's ``slerps_inside``."""
        inside = np.ones(len(pairs), bool)
        for order in self._groups:
            if order is None:
                continue
            lo, hi = self._boxes[order]
            native.slerps_inside(_slerp_check(order), angles[order], coupled[order], pairs,
                                 counts, eased, lo, hi, near_lock, inside)
        return inside


@functools.cache
def _slerp_check(order: str) -> native.SlerpCheck:
    """What the C check of the steps takes for the joints of Euler ``order``."""
    *axes, sign, gimbal = kernel_order(order)
    return native.SlerpCheck(
        axes=tuple(axes), sign=sign, gimbal=gimbal, near_gimbal=LIMIT_THRESHOLDS[1],
        lock_clamp=LIMIT_THRESHOLDS[2], slerp_product=SLERP_PRODUCT, tolerance=INSIDE_RADIANS,
        lock_pass_sine=np.sqrt(1 - LOCK_PASS ** 2),
        form=tuple(tuple(row) for row in _sine_form(order)), lock_samples=LOCK_SAMPLES,
        spread=tuple(NEAREST_SPREAD), spread_count=len(NEAREST_SPREAD))


@functools.cache
def _sine_form(order: str) -> np.ndarray:
    """The symmetric 4x4 form F with q^T F q = the rotation-matrix entry that
    :func:`~slcompile.body.limits.euler_from_quaternion` takes the middle angle's sine from,
    up to sign (row ``order[2]``, column ``order[0]``): an off-diagonal entry, quadratic in
    (w, x, y, z), so F[m, n] = (E(e_m + e_n) - E(e_m) - E(e_n)) / 2 of the basis quaternions
    (worked out once per order, when first asked for)."""
    first, last = AXES.index(order[0]), AXES.index(order[2])
    basis = np.eye(4)
    pairs = (basis[:, None] + basis[None]).reshape(-1, 4)
    entry = matrix_from_quaternion(np.concatenate([pairs, basis]))[:, last, first]
    single = entry[16:]
    return (entry[:16].reshape(4, 4) - single[:, None] - single[None]) / 2


def _insertions(needed: np.ndarray, eased: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every key a densify inserts for ``needed`` steps per interval (K - 1,): the interval it
    falls in, its even and its eased fraction of the way (minimum-jerk where ``eased``), and
    the given keys' places among the keys (K,) and its own."""
    gaps = needed - 1
    pair = np.repeat(np.arange(len(needed)), gaps)
    step = (np.arange(len(pair)) - np.repeat(np.cumsum(gaps) - gaps, gaps) + 1).astype(float)
    uniform = step / needed[pair]
    fraction = np.where(eased[pair], minimum_jerk(uniform), uniform)
    positions = np.concatenate([[0], np.cumsum(needed)])
    slots = positions[pair] + step.astype(int)
    return pair, uniform, fraction, positions, slots


def _coupling(first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """How far a slerp from Euler angles ``first`` to ``last`` (..., 3; in the box, no
    wrap-around) strays from the straight Euler path, as the largest product of two angle
    changes, weighted up near gimbal lock (the middle angle near 90 degrees), where the angles
    stop describing the rotation smoothly: the nearness is the least |cos| of the middle
    angle at the ends and halfway (0 where the way crosses the lock), at least
    ``GIMBAL_FLOOR``.  In C, row by row (``slcompile/native/densify.c``; the numpy form it
    replaced is tests/reference_interpolate.py's ``coupling``)."""
    first, last = np.asarray(first, float), np.asarray(last, float)
    if first.shape != last.shape:
        raise ValueError(f"_coupling: angles of shapes {first.shape} and {last.shape}")
    return native.coupling_rows(first.reshape(-1, 3), last.reshape(-1, 3),
                                GIMBAL_FLOOR).reshape(first.shape[:-1])

