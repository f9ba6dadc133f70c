"""Quaternion arithmetic over arrays of poses, (w, x, y, z) like the rest of the solver."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def any_of_four(mask: np.ndarray) -> np.ndarray:
    """``np.any(mask, axis=-1)`` of booleans (..., 4) (a quaternion's components compared):
    the four read as one 32-bit word, many times faster than numpy's reduction along so
    short an axis."""
    return np.ascontiguousarray(mask, dtype=bool).view(np.uint32)[..., 0] != 0


def all_of_four(mask: np.ndarray) -> np.ndarray:
    """``np.all(mask, axis=-1)`` of booleans (..., 4), as :func:`any_of_four`."""
    return np.ascontiguousarray(mask, dtype=bool).view(np.uint32)[..., 0] == 0x01010101


def slerp(q0: ArrayLike, q1: ArrayLike, fraction: ArrayLike) -> np.ndarray:
    """Spherical interpolation from q0 to q1 (shape (..., 4)) by ``fraction`` (a number or one
    per leading row), along the shorter arc."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    f = np.asarray(fraction, float)
    while f.ndim < q0.ndim:
        f = f[..., None]
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.abs(dot)
    angle = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(angle)
    near = sin < 1e-6
    safe = np.where(near, 1.0, sin)
    a = np.where(near, 1 - f, np.sin((1 - f) * angle) / safe)
    b = np.where(near, f, np.sin(f * angle) / safe)
    out = a * q0 + b * q1
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def angles_between(p: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Rotation angles (radians) between unit quaternions p and q, elementwise over the
    leading axes (either hemisphere)."""
    # np.add.reduce is what np.sum calls, without its wrapper (thousands of calls a part)
    dot = np.abs(np.add.reduce(np.asarray(p, float) * np.asarray(q, float), axis=-1))
    return 2 * np.arccos(np.clip(dot, 0.0, 1.0))


def matrix_angles(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Rotation angles (radians) between rotation matrices a and b (..., 3, 3), elementwise
    over the leading axes (broadcast): arccos((trace(a b^T) - 1) / 2)."""
    cos = (np.einsum("...ij,...ij->...", np.asarray(a, float), np.asarray(b, float)) - 1) / 2
    return np.arccos(np.clip(cos, -1.0, 1.0))


def axis_angle_matrices(axes: ArrayLike, angles: ArrayLike) -> np.ndarray:
    """Rotation matrices (N, 3, 3) about ``axes`` (N, 3, normalised here) by ``angles``
    (N, radians), by Rodrigues' formula."""
    axes = np.asarray(axes, float)
    axes = axes / np.maximum(np.linalg.norm(axes, axis=-1, keepdims=True), 1e-12)
    angles = np.asarray(angles, float)
    x, y, z = axes[:, 0], axes[:, 1], axes[:, 2]
    zero = np.zeros_like(x)
    k = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                  np.stack([-y, x, zero], -1)], -2)
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)
