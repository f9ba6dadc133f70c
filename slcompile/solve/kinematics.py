"""Forward kinematics over a :class:`~slcompile.body.skeleton.Skeleton`, and the quaternion
helpers the solver needs, each named by its component order (``q_wxyz``: (w, x, y, z), the order
:func:`slcompile.body.apply_limits` takes; glTF stores (x, y, z, w)).

Conventions (``lexicon/skeleton/README.md``): every joint rests with the identity orientation,
so a joint's local axes at rest are the world axes; a joint rotation is local to its parent
(glTF ``node.rotation``) and its translation is ``Skeleton.offset``.  World orientation of a
joint is ``R_world(parent) @ R_local(joint)``; its position is
``p(parent) + R_world(parent) @ offset(joint)``.  Pure numpy, no state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from slcompile.body.limits import matrix_from_quaternion, quaternion_multiply
from slcompile.body.skeleton import Skeleton

IDENTITY_WXYZ = np.array([1.0, 0.0, 0.0, 0.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors (..., 3), broadcast: the same products and differences as
    ``np.cross`` (so the same bits), without its axis handling, which costs more than the
    arithmetic on the solver's many small batches."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


# --- quaternion helpers (w, x, y, z), vectorised over leading axes ---------------------------

def matrix_from_q_wxyz(q: ArrayLike) -> np.ndarray:
    """Rotation matrix (..., 3, 3) of unit quaternion(s) (..., 4) in (w, x, y, z) order."""
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 4)
    flat = flat / np.linalg.norm(flat, axis=-1, keepdims=True)
    return matrix_from_quaternion(flat).reshape(q.shape[:-1] + (3, 3))


def q_wxyz_from_matrix(m: ArrayLike) -> np.ndarray:
    """Unit quaternion(s) (..., 4), (w, x, y, z) with w >= 0, of rotation matrix (..., 3, 3)
    (Shepperd's method: the largest of w, x, y, z is found first, so it is stable everywhere)."""
    m = np.asarray(m, dtype=float)
    flat = m.reshape(-1, 3, 3)
    trace = flat[:, 0, 0] + flat[:, 1, 1] + flat[:, 2, 2]
    diag = np.stack([trace, flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2]], axis=-1)
    pick = np.argmax(diag, axis=-1)
    out = np.empty((len(flat), 4))
    for k in range(4):
        rows = pick == k
        if not rows.any():
            continue
        r = flat[rows]
        if k == 0:
            s = np.sqrt(1.0 + trace[rows]) * 2
            q = [s / 4, (r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                 (r[:, 1, 0] - r[:, 0, 1]) / s]
        else:
            i = k - 1
            j, l = (i + 1) % 3, (i + 2) % 3
            s = np.sqrt(1.0 + r[:, i, i] - r[:, j, j] - r[:, l, l]) * 2
            q = [None] * 4
            q[0] = (r[:, l, j] - r[:, j, l]) / s
            q[1 + i] = s / 4
            q[1 + j] = (r[:, j, i] + r[:, i, j]) / s
            q[1 + l] = (r[:, l, i] + r[:, i, l]) / s
        out[rows] = np.stack(q, axis=-1)
    out /= np.linalg.norm(out, axis=-1, keepdims=True)
    out[out[:, 0] < 0] *= -1
    return out.reshape(m.shape[:-2] + (4,))


def q_wxyz_multiply(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Hamilton product p * q of quaternions (w, x, y, z); q applies first."""
    p, q = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(q, dtype=float))
    return quaternion_multiply(p.reshape(-1, 4), q.reshape(-1, 4)).reshape(p.shape)


def q_wxyz_from_axis_angle(axis: ArrayLike, angle: float) -> np.ndarray:
    """Rotation by ``angle`` radians about ``axis`` (normalised here; a zero axis gives the
    identity)."""
    axis = np.asarray(axis, dtype=float)
    norm = np.linalg.norm(axis)
    if norm < 1e-12:
        return IDENTITY_WXYZ.copy()
    half = angle / 2
    return np.concatenate([[np.cos(half)], np.sin(half) * axis / norm])


def q_wxyz_angle(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Angle (radians) of the rotation between unit quaternions p and q (either hemisphere)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    rel = q_wxyz_multiply(q, p * np.array([1.0, -1.0, -1.0, -1.0]))
    return 2 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), np.abs(rel[..., 0]))


def q_wxyz_mirror(q: ArrayLike) -> np.ndarray:
    """The mirror image in the plane x = 0 of a joint rotation: (w, x, -y, -z)
    (lexicon/skeleton/README.md, Mirroring)."""
    return np.asarray(q, dtype=float) * np.array([1.0, 1.0, -1.0, -1.0])


def rotation_between(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """The smallest rotation matrix taking direction a to direction b."""
    a = np.asarray(a, dtype=float) / np.linalg.norm(a)
    b = np.asarray(b, dtype=float) / np.linalg.norm(b)
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.dot(a, b))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        # half turn about any axis perpendicular to a
        other = np.eye(3)[np.argmin(np.abs(a))]
        axis = np.cross(a, other)
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    angle = np.arctan2(s, c)
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


# --- forward kinematics ----------------------------------------------------------------------

@dataclass(frozen=True)
class Pose:
    """World positions (metres) and orientations (3x3 matrices, local-to-world) of joints."""

    positions: Mapping[str, np.ndarray]
    orientations: Mapping[str, np.ndarray]

    def position(self, name: str) -> np.ndarray:
        return self.positions[name]

    def orientation(self, name: str) -> np.ndarray:
        return self.orientations[name]


def ancestors(skeleton: Skeleton, names: Iterable[str]) -> list[str]:
    """The named joints and all their ancestors, parents before children."""
    wanted: set[str] = set()
    for name in names:
        joint: str | None = name
        while joint is not None and joint not in wanted:
            wanted.add(joint)
            joint = skeleton[joint].parent
    return [j.name for j in skeleton.joints if j.name in wanted]


def forward_kinematics(skeleton: Skeleton, rotations: Mapping[str, ArrayLike] | None = None, *,
                       joints: Iterable[str] | None = None,
                       root_translation: ArrayLike | None = None) -> Pose:
    """World positions and orientations from joint-local rotations (w, x, y, z).

    Joints missing from ``rotations`` keep the identity (rest).  With ``joints``, only those
    and their ancestors are computed.  ``root_translation`` replaces the root's rest centre.
    """
    rotations = rotations or {}
    names = ancestors(skeleton, joints) if joints is not None else list(skeleton.names)
    positions: dict[str, np.ndarray] = {}
    orientations: dict[str, np.ndarray] = {}
    for name in names:
        joint = skeleton[name]
        local = rotations.get(name)
        local_m = np.eye(3) if local is None else matrix_from_q_wxyz(local)
        if joint.parent is None:
            base = joint.center if root_translation is None else root_translation
            positions[name] = np.array(base, dtype=float)
            orientations[name] = local_m
        else:
            parent_m = orientations[joint.parent]
            positions[name] = positions[joint.parent] + parent_m @ np.array(skeleton.offset(name))
            orientations[name] = parent_m @ local_m
    return Pose(positions=positions, orientations=orientations)
