"""The torso clearance's check of hands against the torso as it was written in numpy before it
moved to C (``slcompile/native/torso.c``): the reference that tests/test_native_torso.py holds
the C kernel to.  ``within`` and ``pushes`` are the former
``slcompile.solve.clearance.TorsoClearance._within`` and ``_pushes``, unchanged but for taking
the clearance as their first argument; ``placed`` is how their callers placed a hand's points
(``wrist[:, None] + local @ hand^T``)."""

from __future__ import annotations

import numpy as np

from slcompile.solve.body import TORSO_SEMI_AXES_M, ellipse_exit
from slcompile.solve.clearance import CLEAR_MARGIN_M


def placed(wrist: np.ndarray, local: np.ndarray, hand: np.ndarray) -> np.ndarray:
    """Hand points (N, P, 3) in the wrist's frame placed by the wrists (N, 3) and frames."""
    return wrist[:, None] + local @ np.transpose(hand, (0, 2, 1))


def within(self, points: np.ndarray, distance: float) -> np.ndarray:
    """Which hands (N,) of points (N, P, 3) have a point within about ``distance`` of the
    torso (inside its ellipse grown by that much, at its heights)."""
    low, high, cx, cz = self._torso
    ax, az = TORSO_SEMI_AXES_M
    level = (points[..., 1] > low) & (points[..., 1] < high)
    radius = ((points[..., 0] - cx) / (ax + distance)) ** 2 + (
        (points[..., 2] - cz) / (az + distance)) ** 2
    return np.any(level & (radius < 1.0), axis=1)


def pushes(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For hand points (N, P, 3): how far (N,) the hand must move, and which way (N, 3,
    horizontal), for every point inside the torso to be ``CLEAR_MARGIN_M`` outside it
    (0, and the way +z, where none is inside).  The way is out along the torso's normal at
    the point deepest inside; both are worked out only for the hands with a point inside
    (most followed samples have none)."""
    low, high, cx, cz = self._torso
    ax, az = TORSO_SEMI_AXES_M
    dx, dz = points[..., 0] - cx, points[..., 2] - cz
    level = (points[..., 1] > low) & (points[..., 1] < high)
    radius = np.where(level, (dx / ax) ** 2 + (dz / az) ** 2, np.inf)
    inside = radius < 1.0
    push, normal = np.zeros(len(points)), np.tile([0.0, 0.0, 1.0], (len(points), 1))
    rows = np.flatnonzero(inside.any(axis=1))
    if not len(rows):
        return push, normal
    dx, dz, inside = dx[rows], dz[rows], inside[rows]
    deepest = np.argmin(radius[rows], axis=1)
    count = np.arange(len(rows))
    way = np.stack([dx[count, deepest] / ax ** 2, np.zeros(len(rows)),
                    dz[count, deepest] / az ** 2], axis=-1)
    length = np.linalg.norm(way, axis=-1, keepdims=True)
    normal[rows] = np.where(length > 1e-9, way / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    # each point's way out along the normal
    root = ellipse_exit(dx, dz, normal[rows, None, 0], normal[rows, None, 2],
                        ax + CLEAR_MARGIN_M, az + CLEAR_MARGIN_M)
    push[rows] = np.where(inside, np.maximum(root, 0.0), 0.0).max(axis=1)
    return push, normal
