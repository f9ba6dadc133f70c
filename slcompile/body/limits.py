"""Joint limits, applied in one place: :func:`apply_limits` clamps joint-local rotations to the
skeleton's ranges and reports what it changed.

Rotations are unit quaternions ``(w, x, y, z)`` (glTF stores ``(x, y, z, w)``: reorder at that
boundary), local to the joint's parent, with the identity as the rest pose.  A limited joint's
rotation is split into three angles about its parent-fixed axes in the joint's ``order`` (see
``lexicon/skeleton/limits.json``), each angle is clamped to its range and the rotation rebuilt.
The clamp, the Euler triples and the box checks run in C (:mod:`slcompile.native`), row by
row; nothing here keeps state.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from slcompile import native
from slcompile.body.skeleton import AXES, JointLimits, Skeleton

UNIT_TOLERANCE = 1e-3
"""How far from 1 a quaternion's norm may be before it is refused rather than used."""

_GIMBAL = 1e-9  # cos(middle angle) below which the first and last angle cannot be told apart
_NEAR_GIMBAL = 1e-6  # ... below which the split at the lock is tried too (see _clamp_rows)
_LOCK_CLAMP = np.sin(np.radians(10.0))  # cos b below which a clamp may slide the split instead
_EVEN_ORDERS = ("xyz", "yzx", "zxy")
LIMIT_TOLERANCE_DEGREES = 1e-6
""":func:`apply_limits`'s default tolerance."""
LIMIT_THRESHOLDS = (_GIMBAL, _NEAR_GIMBAL, _LOCK_CLAMP)
"""The thresholds on the middle angle's cosine that the C clamp takes (see :func:`_clamp_rows`)."""


@dataclass(frozen=True, slots=True)
class JointClamp:
    """What the limits changed on one joint: how many of its rotations, and by how much (the
    angle between the requested and the clamped rotation, in degrees)."""

    joint: str
    count: int
    max_degrees: float
    total_degrees: float


@dataclass(frozen=True, slots=True)
class ClampReport:
    """The outcome of one :func:`apply_limits` call.

    ``examined`` counts the joint rotations looked at (one per joint per sample); ``joints``
    lists the joints with at least one changed rotation, in input order.
    """

    examined: int
    joints: tuple[JointClamp, ...]

    @property
    def count(self) -> int:
        """How many joint rotations the limits changed."""
        return sum(j.count for j in self.joints)

    @property
    def max_degrees(self) -> float:
        return max((j.max_degrees for j in self.joints), default=0.0)

    def for_joint(self, name: str) -> JointClamp | None:
        return next((j for j in self.joints if j.joint == name), None)


def apply_limits(rotations: Mapping[str, ArrayLike], skeleton: Skeleton, *,
                 tolerance_degrees: float = LIMIT_TOLERANCE_DEGREES
                 ) -> tuple[dict[str, np.ndarray], ClampReport]:
    """Clamp each joint's rotation to the skeleton's limits.

    Args:
        rotations: joint name -> unit quaternion(s) (w, x, y, z), shape (4,) or (..., 4) for
            several samples of the same joint.
        skeleton: gives each joint's limits; free joints pass unchanged.
        tolerance_degrees: angles this far outside a range count as inside, so that clamping
            twice changes nothing the second time; near gimbal lock, so does a rotation this far
            (in radians of turn) from one at the lock that is inside.

    Returns:
        The clamped rotations (same names, shapes and hemispheres; a rotation within its limits
        is returned exactly as given, as float64) and a :class:`ClampReport`.

    Raises:
        KeyError: a name is not a joint of the skeleton.
        ValueError: a value is not an array of unit quaternions.
    """
    tolerance = np.radians(tolerance_degrees)
    clamped: dict[str, np.ndarray] = {}
    examined = 0
    # the joints of one Euler order are clamped together, each row with its own ranges
    groups: dict[str, list[tuple[str, np.ndarray, JointLimits]]] = {}
    for name, value in rotations.items():
        quats = check_quaternions(value, name)
        limits = skeleton.limits_of(name)
        examined += quats.size // 4
        if limits is None:
            clamped[name] = quats
            continue
        groups.setdefault(limits.order, []).append((name, quats, limits))
    moves: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for order, members in groups.items():
        flats = [quats.reshape(-1, 4) for _, quats, _ in members]
        counts = [len(flat) for flat in flats]
        bounds = np.array([skeleton.derived(("radian bounds", name),
                                            lambda: _radian_bounds(limits))
                           for name, _, limits in members])  # (members, lo/hi, 3)
        lo = np.repeat(bounds[:, 0], counts, axis=0)
        hi = np.repeat(bounds[:, 1], counts, axis=0)
        result, changed, moved = _clamp_rows(np.concatenate(flats), order, lo, hi, tolerance)
        start = 0
        for (name, quats, _), count in zip(members, counts):
            rows = slice(start, start + count)
            clamped[name] = result[rows].reshape(quats.shape)
            moves[name] = (changed[rows], moved[rows])
            start += count
    changes: list[JointClamp] = []
    for name in rotations:
        if name not in moves:
            continue
        changed, moved = moves[name]
        if changed.any():
            degrees = np.degrees(moved[changed])
            changes.append(JointClamp(name, int(changed.sum()), float(degrees.max()),
                                      float(degrees.sum())))
    clamped = {name: clamped[name] for name in rotations}
    return clamped, ClampReport(examined=examined, joints=tuple(changes))


def kernel_box(skeleton: Skeleton, name: str) -> native.JointBox:
    """The joint's limits as the C kernels take them (:class:`slcompile.native.JointBox`)."""
    limits = skeleton.limits_of(name)
    if limits is None:
        return native.JointBox(has_limits=0)
    ranges = limits.ranges_in_order
    *axes, sign, _ = kernel_order(limits.order)
    return native.JointBox(has_limits=1, axes=tuple(axes), sign=sign,
                           lo=tuple(np.radians([r.lo for r in ranges])),
                           hi=tuple(np.radians([r.hi for r in ranges])))


def euler_in_box(quats: np.ndarray, order: str, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Euler angles (N, 3) in ``order`` of quaternions (N, 4), as the one of a rotation's two
    triples that lies in the box [lo, hi] (N, 3; radians) or nearer to it: a joint whose middle
    range reaches past 90 degrees (a shoulder raised above its height) has its pose there.
    In C (``slcompile/native/limits.c``)."""
    return native.euler_in_box_rows(quats, kernel_order(order), lo, hi)


def outside_box(quats: np.ndarray, order: str, lo: np.ndarray, hi: np.ndarray,
                tolerance: float) -> np.ndarray:
    """Which quaternions (N, 4) lie more than ``tolerance`` (radians) outside the box [lo, hi]
    (N, 3) of Euler ``order``: where both of a rotation's triples are (its second worked out
    only where its first is that far out: most rotations checked are inside with their
    first).  In C (``slcompile/native/limits.c``)."""
    return native.outside_box_rows(quats, kernel_order(order), lo, hi, tolerance)


def halfway_outside(first: np.ndarray, last: np.ndarray, order: str, lo: np.ndarray,
                    hi: np.ndarray, tolerance: float) -> np.ndarray:
    """Whether a viewer's slerp between unit quaternions ``first`` and ``last`` (N, 4 each)
    lies more than ``tolerance`` outside the box [lo, hi] (N, 3) of Euler ``order`` halfway
    (where such a slerp strays furthest): :func:`outside_box` of their normalised sum, the
    shorter way, in one C pass."""
    return native.halfway_outside_rows(first, last, kernel_order(order), lo, hi, tolerance)


@functools.cache
def kernel_order(order: str) -> tuple[int, int, int, float, float]:
    """An Euler order as the C kernels take it: its axes, its sign, the gimbal threshold."""
    i, j, k = (AXES.index(a) for a in order)
    if len({i, j, k}) != 3:
        raise ValueError(f"order {order!r}: three different axes (Tait-Bryan) are needed")
    return i, j, k, 1.0 if order in _EVEN_ORDERS else -1.0, _GIMBAL


def clamp_distance(quats: np.ndarray, order: str, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """How far (radians) :func:`apply_limits` would turn each of the unit quaternions (N, 4)
    to bring it into the box [lo, hi] (N, 3) of Euler ``order`` (0 for those inside): unlike a
    triple's excess over its box, this stays a true distance near gimbal lock."""
    return _clamp_rows(quats, order, lo, hi, 0.0)[2]


def _radian_bounds(limits: JointLimits) -> np.ndarray:
    """A joint's (lo, hi) angles in radians, in its Euler order (2, 3; read-only)."""
    bounds = np.radians([[r.lo for r in limits.ranges_in_order],
                         [r.hi for r in limits.ranges_in_order]])
    bounds.setflags(write=False)
    return bounds


def check_quaternions(value: ArrayLike, name: str = "rotation") -> np.ndarray:
    """``value`` as a float64 array of shape (..., 4) of unit quaternions, or ValueError."""
    quats = np.array(value, dtype=np.float64)
    if quats.ndim == 0 or quats.shape[-1] != 4:
        raise ValueError(f"{name}: expected quaternions (w, x, y, z) of shape (..., 4), "
                         f"got shape {quats.shape}")
    norms = np.sqrt(np.einsum("...i,...i->...", quats, quats))  # NaN or inf where any part is
    if not np.isfinite(norms).all() or (np.abs(norms - 1) > UNIT_TOLERANCE).any():
        raise ValueError(f"{name}: expected unit quaternions, got norms "
                         f"{np.round(norms.ravel()[:4], 6).tolist()}")
    return quats


def _clamp_rows(quats: np.ndarray, order: str, lo: np.ndarray, hi: np.ndarray,
                tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clamped quaternions (N, 4) of joints of Euler ``order`` with the ranges [lo, hi] (N, 3;
    radians) of each row, which of them changed, and the angle (radians) each moved.

    A rotation is within the limits when one of its Euler triples is (each angle up to
    ``tolerance``); only then is it returned as given, and every other rotation is replaced and
    counted.  At gimbal lock (b = +-90) a rotation has a whole family of triples, R(a + t, b,
    c - s t), and is within the limits when one split of a and c is.  Near the lock (cos b <
    _NEAR_GIMBAL) it has only its two triples again, but their a and c are poorly determined
    (a tiny turn, or rounding, changes both by about 1e-16 / cos b) and may lie far outside
    although the rotation is within cos b of one at the lock that is inside.  So such a rotation
    is within the limits when one of its own triples is, or when the best split at the lock is
    and that rotation is at most ``tolerance`` away; otherwise it is replaced by the clamped best
    split at the lock, which moves it by about cos b rather than by however far a and c are out.
    Within ten degrees of the lock (cos b < ``_LOCK_CLAMP``) a rotation outside is replaced by
    whichever moves it less: its own triple clamped, or its own b with the best split of a and
    c at the lock, clamped (half a degree from the lock, the first can be a turn of 30 degrees
    where the second is one of half a degree; keeping b keeps the triple well-defined for the
    interpolation that starts from it).

    Worked out row by row in C (``slcompile/native/limits.c``): one pass over the batch.
    """
    return native.clamp_rows(quats, kernel_order(order), lo, hi, tolerance, _NEAR_GIMBAL,
                             _LOCK_CLAMP)


# --- conversions (vectorised over the leading axis) -------------------------------------------

def matrix_from_quaternion(quats: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4) in (w, x, y, z) order."""
    w, x, y, z = quats[:, 0], quats[:, 1], quats[:, 2], quats[:, 3]
    m = np.empty((len(quats), 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), \
        2 * (x * z + w * y)
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), \
        2 * (y * z - w * x)
    m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), \
        1 - 2 * (x * x + y * y)
    return m


def euler_from_quaternion(quats: np.ndarray, order: str) -> np.ndarray:
    """Angles (N, 3) in radians, listed in ``order``, with R = R3(c) @ R2(b) @ R1(a) about the
    parent-fixed axes ``order[0]``, ``order[1]``, ``order[2]``; the middle angle is in
    [-pi/2, pi/2].  At gimbal lock the last angle is set to 0.

    Near the lock a and c each come from entries of size cos b, so each is off by about
    1e-16 / cos b; c is therefore taken from what is left of R once a and b are undone, which
    makes the triple give R back to rounding error however near the lock it is.  In C
    (``slcompile/native/limits.c``)."""
    return native.euler_rows(quats, kernel_order(order))


def quaternion_from_euler(angles: np.ndarray, order: str) -> np.ndarray:
    """Unit quaternions (N, 4) (w, x, y, z) of angles (N, 3) as :func:`euler_from_quaternion`
    returns them: q = q3(c) q2(b) q1(a) about the axes i, j, k of ``order``, multiplied out
    (with e_i x e_j = s e_k, s = 1 for the even orders, -1 for the odd ones).  In C
    (``slcompile/native/limits.c``)."""
    return native.quaternion_rows(angles, kernel_order(order))


def quaternion_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products p * q of (N, 4) quaternions (w, x, y, z): q applies first."""
    pw, px, py, pz = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    out[:, 0] = pw * qw - px * qx - py * qy - pz * qz
    out[:, 1] = pw * qx + px * qw + py * qz - pz * qy
    out[:, 2] = pw * qy - px * qz + py * qw + pz * qx
    out[:, 3] = pw * qz + px * qy - py * qx + pz * qw
    return out
