"""Rows of arm solutions and the sample arrays that reaching and touching share.

:class:`ArmRows` holds solved rows of one arm as arrays the solving steps overwrite row by
row; :func:`sample_orientations` turns samples into the hand orientations they ask for (palm
and finger directions blended from their start, :func:`blended_orientations`, extra turns
applied, :func:`turned_orientations`); :func:`stroke_anchors`
finds the hold each stroke sample starts from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slcompile.solve.arm import hand_axes
from slcompile.solve.arms import ARM_JOINTS, ArmBatch, hand_orientations
from slcompile.solve.body import BodyModel
from slcompile.solve.kinematics import matrix_from_q_wxyz, q_wxyz_from_matrix
from slcompile.solve.quaternions import axis_angle_matrices, slerp
from slcompile.solve.samples import Sample


def sample_orientations(body: BodyModel, side: str, rows: list[Sample]) -> np.ndarray:
    """The hand orientations (N, 3, 3) the samples ask for: blended from their start
    (:func:`blended_orientations`), then turned (:func:`turned_orientations`)."""
    return turned_orientations(body, side, blended_orientations(body, side, rows),
                               np.array([r.turn_axis for r in rows], float).reshape(-1, 3),
                               np.array([r.turn_toward for r in rows], bool),
                               np.radians([r.turn for r in rows]))


def blended_orientations(body: BodyModel, side: str, rows: list[Sample]) -> np.ndarray:
    """The hand orientations (N, 3, 3) of the samples before their extra turns: the palm and
    finger directions blended from their start."""
    palm0 = np.array([r.palm_start for r in rows], float)
    finger0 = np.array([r.finger_start for r in rows], float)
    palm1 = np.array([r.palm for r in rows], float)
    finger1 = np.array([r.finger for r in rows], float)
    start = q_wxyz_from_matrix(hand_orientations(body.skeleton, side, *_usable(palm0, finger0)))
    end = q_wxyz_from_matrix(hand_orientations(body.skeleton, side, *_usable(palm1, finger1)))
    blend = np.array([r.blend for r in rows], float)
    return matrix_from_q_wxyz(slerp(start, end, blend))


def turned_orientations(body: BodyModel, side: str, hands: np.ndarray, axes: np.ndarray,
                        toward: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``hands`` (N, 3, 3) turned ``angles`` (N, radians; rows at 0 left as they are) about
    ``axes`` (N, 3), or, where ``toward``, bent toward them (a flex)."""
    turning = angles != 0.0
    if turning.any():
        hands = hands.copy()
        axes, toward = axes[turning], toward[turning]
        finger_now = np.einsum("nij,j->ni", hands[turning], hand_axes(body.skeleton, side)[0])
        palm_now = np.einsum("nij,j->ni", hands[turning], hand_axes(body.skeleton, side)[1])
        # a flex bends the fingers toward the arrow: about finger x (the arrow across the
        # finger); an arrow along the finger bends them toward the palm
        across = axes - np.einsum("ni,ni->n", axes, finger_now)[:, None] * finger_now
        weak = np.linalg.norm(across, axis=-1) < 0.3
        across[weak] = palm_now[weak]
        bend = np.cross(finger_now, across)
        axes = np.where(toward[:, None], bend, axes)
        hands[turning] = axis_angle_matrices(axes, angles[turning]) @ hands[turning]
    return hands


def _usable(palm: np.ndarray, finger: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Palm normals made usable where one runs along its finger direction (a side view with
    the fingers sideways): the palm then faces down, or toward the signer."""
    finger = finger / np.linalg.norm(finger, axis=-1, keepdims=True)
    parallel = np.abs(np.einsum("ni,ni->n", palm, finger)) > 0.97
    if parallel.any():
        down = np.array([0.0, -1.0, 0.0])
        toward = np.array([0.0, 0.0, -1.0])
        upright = np.abs(finger[parallel] @ down) > 0.9
        palm = palm.copy()
        palm[parallel] = np.where(upright[:, None], toward, down)
    return palm, finger


@dataclass(frozen=True, eq=False)
class ArmRows:
    """Solved rows of one arm as arrays that the steps below overwrite row by row: rotations
    (N, 4, 4) in ARM_JOINTS order, clamp counts, wrists, hands, and the candidate and forearm
    pronation each row chose."""

    arm: np.ndarray
    clamped: np.ndarray
    wrist: np.ndarray
    hand: np.ndarray
    swivel: np.ndarray
    pronation: np.ndarray

    @classmethod
    def of(cls, batch: ArmBatch, side: str) -> ArmRows:
        prefix = "r_" if side == "right" else "l_"
        arm = np.stack([batch.rotations[prefix + j] for j in ARM_JOINTS], 1) \
            if len(batch.wrist) else np.zeros((0, 4, 4))
        return cls(arm, np.array(batch.clamped, int).reshape(-1), batch.wrist.copy(),
                   batch.hand.copy(), batch.swivel.copy(), batch.pronation.copy())

    def parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.arm, self.clamped, self.wrist, self.hand

    def put(self, rows: np.ndarray, other: ArmRows, *, add_clamped: bool = False) -> None:
        """Rows ``rows`` replaced by ``other``'s (its clamp counts added when asked)."""
        self.arm[rows], self.wrist[rows], self.hand[rows] = other.arm, other.wrist, other.hand
        self.swivel[rows], self.pronation[rows] = other.swivel, other.pronation
        self.clamped[rows] = self.clamped[rows] + other.clamped if add_clamped \
            else other.clamped


ARM_ROW_FIELDS = ("arm", "clamped", "wrist", "hand", "swivel", "pronation")


def stroke_anchors(groups: list[list[Sample]]) -> np.ndarray:
    """For each row (groups concatenated), the row of the last non-stroke sample before it in
    its group (-1 when there is none)."""
    found = []
    start = 0
    for group in groups:
        last = -1
        for i, row in enumerate(group):
            found.append(last if row.stroke else -1)
            if not row.stroke:
                last = start + i
        start += len(group)
    return np.array(found, int)
