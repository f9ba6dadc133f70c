"""The body the solver poses: a skeleton with what is derived from it on demand.

:class:`BodyModel` answers the solver's questions about one skeleton: where a body site is,
the finger rotations of a handshape (through the joint limits), and where a point of the posed
hand lies relative to the wrist.  Answers are memoised per model (a model is made per compile
call, never shared between calls, so nothing global changes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from slcompile.body.skeleton import Skeleton
from slcompile.lexicon.sites import load_sites
from slcompile.solve.hands import hand_points, posed_hands

TORSO_DEPTH_M = 0.07
TORSO_SEMI_AXES_M = (0.125, 0.09)
"""The torso the hands keep out of: for heights between the vl5 and vt1 joints, an ellipse in
the horizontal plane centred ``TORSO_DEPTH_M`` in front of vt6, with these half-width and
half-depth (the H-Anim default body's chest, a little generous)."""
TORSO_MARGIN_M = 0.01
"""How far outside the torso the hand's surface is kept (:meth:`BodyModel.torso_exit`)."""
CURL_STEP = 5.0
"""Finger-movement curls are posed in steps of this many degrees (finer is not visible)."""


def ellipse_exit(dx: np.ndarray, dz: np.ndarray, nx: np.ndarray, nz: np.ndarray, a, b
                 ) -> np.ndarray:
    """How far points at (dx, dz) from the centre of an ellipse of semi-axes (a, b) go along
    the unit direction (nx, nz) to its boundary: the larger root of the ellipse's equation
    (alpha t^2 + beta t + gamma = 0), negative where a point is outside and the way leads
    away from it (broadcast over the arrays)."""
    alpha = (nx / a) ** 2 + (nz / b) ** 2
    beta = 2 * (dx * nx / a ** 2 + dz * nz / b ** 2)
    gamma = (dx / a) ** 2 + (dz / b) ** 2 - 1.0
    return (-beta + np.sqrt(np.maximum(beta ** 2 - 4 * alpha * gamma, 0.0))) / (2 * alpha)


@dataclass(frozen=True, slots=True)
class HandPose:
    """Finger and thumb rotations of one hand (w, x, y, z), through the limits, with how many
    the limits changed, and hand points relative to the wrist in the wrist's own frame."""

    rotations: dict[str, np.ndarray]
    clamped: int
    points: dict[str, np.ndarray]


@dataclass(frozen=True, eq=False)
class BodyModel:
    skeleton: Skeleton
    _hands: dict = field(default_factory=dict, repr=False)
    _sites: dict = field(default_factory=dict, repr=False)

    def memo(self, key, make):
        """``make()``, computed once for ``key``: kept with the skeleton
        (:meth:`~slcompile.body.skeleton.Skeleton.derived`), as what it holds depends on the
        skeleton and the packaged lexicon alone."""
        return self.skeleton.derived(key, make)

    def site(self, name: str) -> np.ndarray:
        """A body site's position at rest on this skeleton (joint centre + site offset)."""
        if name not in self._sites:
            site = load_sites()[name]
            self._sites[name] = np.asarray(self.skeleton[site.joint].center, float) + \
                np.asarray(site.offset, float)
        return self._sites[name]

    def outward(self, name: str) -> np.ndarray:
        """The direction out of the body at a site: the site's own ``outward`` where
        ``lexicon/sites.tsv`` gives one, else along its offset from its joint (forward where
        the site sits on the joint itself)."""
        site = load_sites()[name]
        if site.outward is not None:
            return np.asarray(site.outward, float)
        offset = np.asarray(site.offset, float)
        norm = np.linalg.norm(offset)
        return offset / norm if norm > 1e-6 else np.array([0.0, 0.0, 1.0])

    def hand(self, handshape: str, side: str, curl: float = 0.0) -> HandPose:
        """The posed hand of a handshape, its fingers bent ``curl`` degrees further (a finger
        movement), rounded to ``CURL_STEP`` degrees for the memo."""
        curl = CURL_STEP * round(curl / CURL_STEP)
        key = (handshape, side, curl)
        if key not in self._hands:
            self.prepare_hands([key])
        return self._hands[key]

    def prepare_hands(self, wanted: Iterable[tuple[str, str, float]]) -> None:
        """Pose, all at once, the hands (handshape, side, curl) of ``wanted`` that
        :meth:`hand` has not posed yet (:mod:`.hands`: the same poses, far fewer calls)."""
        missing: dict[str, dict[tuple[str, str, float], None]] = {}
        for handshape, side, curl in wanted:
            key = (handshape, side, CURL_STEP * round(curl / CURL_STEP))
            if key not in self._hands:
                missing.setdefault(side, {})[key] = None
        for side, keys in missing.items():
            prefix = "r_" if side == "right" else "l_"
            posed = posed_hands(self.skeleton, side, [(h, float(c)) for h, _, c in keys])
            below = self.memo(("below_wrist", prefix), lambda: self._below_wrist(prefix))
            points = hand_points(self.skeleton, side, below, [r for r, _ in posed])
            for key, (rotations, clamped), at in zip(keys, posed, points):
                self._hands[key] = HandPose(rotations=rotations, clamped=clamped, points=at)

    def torso_exit(self, points: np.ndarray, margin: float | np.ndarray = TORSO_MARGIN_M
                   ) -> np.ndarray:
        """For points (..., 3), how far forward (+Z, metres) each must move to be outside the
        torso by ``margin`` (0 for points already outside).  See :meth:`torso_normal`."""
        def centre(name):
            return np.asarray(self.skeleton[name].center, float)
        low, high, chest = centre("vl5")[1], centre("vt1")[1], centre("vt6")
        ax, az = TORSO_SEMI_AXES_M
        cx, cz = chest[0], chest[2] + TORSO_DEPTH_M
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        across = np.clip(1 - ((x - cx) / (ax + margin)) ** 2, 0.0, None)
        front = cz + (az + margin) * np.sqrt(across)
        inside = (y > low) & (y < high) & (across > 0) & (z < front)
        return np.where(inside, front - z, 0.0)

    def torso_way_out(self, points: np.ndarray, margin: float | np.ndarray = TORSO_MARGIN_M
                      ) -> np.ndarray:
        """For each set of points (N, P, 3) of one hand, the shortest move (N, 3) out along
        the torso's normal at its deepest point (turned forward where that points back: a
        hand never leaves through the back) that takes all of them ``margin`` outside the
        torso's ellipse; 0 for a hand with no point inside it.  Unlike :meth:`torso_exit`,
        which measures forward (and counts the space behind the back), a hand beside the
        chest goes out sideways by its real depth."""
        def centre(name):
            return np.asarray(self.skeleton[name].center, float)
        low, high, chest = centre("vl5")[1], centre("vt1")[1], centre("vt6")
        a = TORSO_SEMI_AXES_M[0] + np.asarray(margin, float)
        b = TORSO_SEMI_AXES_M[1] + np.asarray(margin, float)
        dx, dz = points[..., 0] - chest[0], points[..., 2] - chest[2] - TORSO_DEPTH_M
        level = (points[..., 1] > low) & (points[..., 1] < high)
        radius = np.where(level, (dx / a) ** 2 + (dz / b) ** 2, np.inf)
        inside = radius < 1.0
        rows = np.arange(len(points))
        normal = self.torso_normal(points[rows, np.argmin(radius, axis=1)])
        normal[:, 2] = np.maximum(normal[:, 2], 0.0)
        normal[np.linalg.norm(normal, axis=-1) < 1e-9] = (0.0, 0.0, 1.0)
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        root = ellipse_exit(dx, dz, normal[:, None, 0], normal[:, None, 2], a, b)
        distance = np.where(inside, np.maximum(root, 0.0), 0.0).max(axis=1)
        return normal * distance[:, None]

    def torso_normal(self, points: np.ndarray) -> np.ndarray:
        """Unit horizontal directions (..., 3) out of the torso's ellipse at ``points``."""
        chest = np.asarray(self.skeleton["vt6"].center, float)
        ax, az = TORSO_SEMI_AXES_M
        normal = np.zeros(points.shape)
        normal[..., 0] = (points[..., 0] - chest[0]) / ax ** 2
        normal[..., 2] = (points[..., 2] - chest[2] - TORSO_DEPTH_M) / az ** 2
        length = np.linalg.norm(normal, axis=-1, keepdims=True)
        return np.where(length > 1e-9, normal / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])

    def finger_array(self, handshape: str, side: str, curl: float, joints: tuple[str, ...]
                     ) -> np.ndarray:
        """The hand's rotations (len(joints), 4) over ``joints`` (identity for a joint the
        handshape leaves at rest)."""
        key = ("finger_array", handshape, side, CURL_STEP * round(curl / CURL_STEP), joints)
        return self.memo(key, lambda: np.array(
            [self.hand(handshape, side, curl).rotations.get(j, (1.0, 0.0, 0.0, 0.0))
             for j in joints], float))

    def _below_wrist(self, prefix: str) -> tuple[tuple[str, str, np.ndarray], ...]:
        """The joints below a wrist, parents first, with their parents and rest offsets."""
        skeleton = self.skeleton
        found, below = [], {prefix + "wrist"}
        for name in skeleton.names:
            parent = skeleton[name].parent
            if name.startswith(prefix) and parent in below:
                below.add(name)
                found.append((name, parent, np.asarray(skeleton.offset(name), float)))
        return tuple(found)
