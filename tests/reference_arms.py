"""The arm solver's candidates as they were written in numpy before they moved to C
(``slcompile/native/arms.c``): the reference that tests/test_native_arms.py holds the C kernel
to.  ``arms`` and ``scored`` are the former ``slcompile.solve.arms._arms`` and ``_scored``,
unchanged but for taking their geometry as a :class:`Geometry`; ``chain_pose`` is the former
``slcompile.solve.arms.chain_pose``; ``geometry`` is the former ``_geometry`` with its
``_clavicle_help`` (using the C chain, as they did), giving its rows and base."""

from __future__ import annotations

from typing import Mapping, NamedTuple

import numpy as np

from slcompile.body.limits import apply_limits, matrix_from_quaternion, quaternion_multiply
from slcompile.body.skeleton import Skeleton
from slcompile.solve.arm import (
    COMFORT,
    POLE,
    SHOULDER_CLAMP_COST,
    SWIVEL_COST,
    _flexion,
    _rot_x,
    _rot_y,
    _side_prefix,
    _wrap,
    hand_axes,
)
from slcompile.solve.arms import (
    LESSER_AXIS_WEIGHT,
    READ_LIMIT,
    SWIVELS,
    TWISTS,
    UNREAD_COST,
    _arm_at_rest,
)
from slcompile.solve.arms import chain_pose as c_chain_pose  # the C chain (this one's below)
from slcompile.solve.kinematics import ancestors, cross, q_wxyz_from_matrix


class Geometry(NamedTuple):
    a0: np.ndarray
    f0: np.ndarray
    distance: np.ndarray
    t_hat: np.ndarray
    q: np.ndarray
    side_q: np.ndarray
    sense: float
    to_hand: np.ndarray
    flexion: tuple[float, float]
    pronation: tuple[float, float]
    near: np.ndarray | None


def geometry_of(g) -> Geometry:
    """The reference's geometry of a batch's ``slcompile.solve.arms._Geometry``."""
    k = g.constants
    distance, t_hat, q, side_q, to_hand = g.rows
    return Geometry(np.array(k.a0), np.array(k.f0), distance, t_hat, q, side_q, k.sense,
                    to_hand, tuple(k.flexion), tuple(k.pronation), g.near)


def _angle(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    dot = np.abs(np.einsum("ni,ni->n", before, after))
    return 2 * np.arccos(np.clip(dot, -1.0, 1.0))


def arms(g: Geometry, rows: np.ndarray, candidate: np.ndarray) -> dict[str, np.ndarray]:
    """The arm of each (row, candidate) pair: pronation ``psi`` and flexion ``theta``, and
    the shoulder and wrist rotations ``q_sh``, ``q_wr`` before the limits.  Flexion and
    pronation by two rounds of fixed-point iteration from no pronation (where every twist
    branch of a row and swivel is the same arm, worked out once)."""
    swivels, twists = np.asarray(SWIVELS), np.asarray(TWISTS)
    if not len(rows):  # a batch whose rows are all free (or all fixed): nothing to work out
        return {"psi": np.zeros(0), "theta": np.zeros(0), "q_sh": np.zeros((0, 4)),
                "q_wr": np.zeros((0, 4)), "turn": np.zeros(0), "r_wrist": np.zeros((0, 3, 3))}
    turn, branch = swivels[candidate % len(SWIVELS)], twists[candidate // len(SWIVELS)]
    angle = g.sense * turn
    elbow_side = np.cos(angle)[:, None] * g.q[rows] + np.sin(angle)[:, None] * g.side_q[rows]
    t_hat = g.t_hat[rows]
    target_frame = np.stack([t_hat, cross(elbow_side, t_hat), elbow_side], axis=-1)
    to_hand, distance = g.to_hand[rows], g.distance[rows]
    near = None if g.near is None else g.near[rows]
    flex_lo, flex_hi = g.flexion

    def turned(theta, r_shoulder, hand_z):
        # the z column of Rx(-theta) R_shoulder^T to_hand is all the pronation needs
        m = np.einsum("nji,nj->ni", r_shoulder, hand_z)
        raw = _wrap(np.arctan2(m[:, 0], np.cos(theta) * m[:, 2] - np.sin(theta) * m[:, 1])
                    + branch)
        if near is not None:
            raw = np.where(np.isnan(near), raw, near + _wrap(raw - np.nan_to_num(near)))
        return np.clip(raw, *g.pronation)

    _, once, spread = np.unique(rows * len(SWIVELS) + candidate % len(SWIVELS),
                                return_index=True, return_inverse=True)
    theta, p = _flexion(g.a0, g.f0, distance[once], np.zeros(len(once)), flex_lo, flex_hi)
    r_shoulder = _shoulder(target_frame[once], p)
    spread = spread.reshape(-1)
    psi = turned(theta[spread], r_shoulder[spread], to_hand[:, :, 2])
    theta, p = _flexion(g.a0, g.f0, distance, psi, flex_lo, flex_hi)
    r_shoulder = _shoulder(target_frame, p)
    used, psi = psi, turned(theta, r_shoulder, to_hand[:, :, 2])
    # the arm once more for the pronation found (where it did not change, it is that arm)
    changed = np.flatnonzero(psi != used)
    if len(changed):
        theta[changed], p = _flexion(g.a0, g.f0, distance[changed], psi[changed], flex_lo,
                                     flex_hi)
        r_shoulder[changed] = _shoulder(target_frame[changed], p)
    r_wrist = _rot_y(-psi) @ _rot_x(-theta) @ np.transpose(r_shoulder, (0, 2, 1)) @ to_hand
    return {"psi": psi, "theta": theta, "q_sh": q_wxyz_from_matrix(r_shoulder),
            "q_wr": q_wxyz_from_matrix(r_wrist), "turn": turn, "r_wrist": r_wrist}


def scored(g: Geometry, rows: np.ndarray, candidates: np.ndarray, skeleton: Skeleton,
            side: str, paired: bool = False) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Every candidate of ``candidates`` for every row of ``rows`` (candidate-major; or, when
    ``paired``, candidate i for row i only): the score (len(candidates), len(rows); flat
    when paired) and the arms, with their limited shoulder and wrist (``limited_sh``,
    ``limited_wr``)."""
    every = candidates if paired else np.repeat(candidates, len(rows))
    if not len(every):
        empty = {key: np.zeros((0, 4)) for key in ("q_sh", "q_wr", "limited_sh", "limited_wr")}
        return np.zeros((len(candidates), 0)), {"psi": np.zeros(0), "theta": np.zeros(0),
                                                **empty}
    arm = arms(g, rows if paired else np.tile(rows, len(candidates)), every)
    prefix = _side_prefix(side)
    planned, _ = apply_limits({prefix + "shoulder": arm["q_sh"], prefix + "wrist": arm["q_wr"]},
                              skeleton)
    arm["limited_sh"], arm["limited_wr"] = planned[prefix + "shoulder"], planned[prefix + "wrist"]
    score = (_axes_error(arm.pop("r_wrist"), arm["limited_wr"], hand_axes(skeleton, side))
             + SHOULDER_CLAMP_COST * _angle(arm["q_sh"], arm["limited_sh"])
             + SWIVEL_COST * np.abs(arm.pop("turn")))
    return (score if paired else score.reshape(len(candidates), len(rows))), arm


def _axes_error(wanted: np.ndarray, reached: np.ndarray, axes: tuple[np.ndarray, np.ndarray]
                ) -> np.ndarray:
    """Per row, how far the wrist rotation ``reached`` (N, 4) turns the hand's finger
    direction and palm normal (``axes``, rest) off where the rotation ``wanted`` (N, 3, 3)
    puts them (radians): the larger angle plus ``LESSER_AXIS_WEIGHT`` times the smaller, as
    a viewer reads a clamped wrist (a turn about the finger moves the palm only), plus
    ``UNREAD_COST`` for each of them past ``READ_LIMIT``."""
    w, r = wanted, matrix_from_quaternion(reached)
    finger, palm = (np.arccos(np.clip(np.einsum("ni,ni->n", w @ axis, r @ axis), -1.0, 1.0))
                    for axis in axes)
    return (np.maximum(finger, palm) + LESSER_AXIS_WEIGHT * np.minimum(finger, palm)
            + UNREAD_COST[0] * (finger > READ_LIMIT) + UNREAD_COST[1] * (palm > READ_LIMIT))


def _shoulder(target_frame: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Shoulder rotations taking the shoulder->wrist vector ``p`` (upper-arm frame) and the
    elbow's bending plane onto each row's target frame."""
    p_hat = p / np.linalg.norm(p, axis=-1, keepdims=True)
    ref = np.array([-1.0, 0.0, 0.0])  # the elbow's flexion axis
    n_s = ref - np.einsum("ni,i->n", p_hat, ref)[:, None] * p_hat
    n_s /= np.linalg.norm(n_s, axis=-1, keepdims=True)
    source = np.stack([p_hat, n_s, cross(p_hat, n_s)], axis=-1)
    return target_frame @ np.transpose(source, (0, 2, 1))


def chain_pose(skeleton: Skeleton, tip: str, rotations: Mapping[str, np.ndarray], rows: int
               ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World positions (N, 3) and orientations (N, 3, 3) of ``tip`` and its ancestors, for
    per-row joint-local rotations (N, 4) (missing joints at rest).  Joints above the first
    rotated one are at rest in every row: worked out once, given as read-only broadcasts."""
    positions: dict[str, np.ndarray] = {}
    orientations: dict[str, np.ndarray] = {}
    at_rest: dict[str, np.ndarray] = {}  # joint -> its rest position (3,)
    identity = np.broadcast_to(np.eye(3), (rows, 3, 3))
    for name in ancestors(skeleton, [tip]):
        joint = skeleton[name]
        local = rotations.get(name)
        local_m = None if local is None else matrix_from_quaternion(np.asarray(local, float))
        if joint.parent is None or joint.parent in at_rest:
            base = np.asarray(joint.center if joint.parent is None else skeleton.offset(name),
                              float)
            position = base if joint.parent is None else at_rest[joint.parent] + base
            if local_m is None:
                at_rest[name] = position
                positions[name] = np.broadcast_to(position, (rows, 3))
                orientations[name] = identity
                continue
            positions[name] = np.tile(position, (rows, 1))
            orientations[name] = local_m
            continue
        parent_m = orientations[joint.parent]
        positions[name] = positions[joint.parent] + parent_m @ np.asarray(
            skeleton.offset(name), float)
        orientations[name] = parent_m if local_m is None else parent_m @ local_m
    return positions, orientations


def _clavicle_help(skeleton: Skeleton, prefix: str, targets: np.ndarray, base: dict,
                   rows: int, reach: float) -> dict[str, np.ndarray]:
    """Acromioclavicular rotations turning the clavicle toward far targets (planning only:
    the final limits are applied with the rest of the arm)."""
    ac, shoulder = prefix + "acromioclavicular", prefix + "shoulder"
    positions, orientations = c_chain_pose(skeleton, shoulder, base, rows)
    excess = np.linalg.norm(targets - positions[shoulder], axis=-1) - COMFORT * reach
    current = base.get(ac, np.tile([1.0, 0.0, 0.0, 0.0], (rows, 1)))
    far = excess > 0
    if not far.any():
        return {ac: current}
    v = positions[shoulder] - positions[ac]
    u = targets - positions[ac]
    axis = cross(v, u)
    norm_axis = np.linalg.norm(axis, axis=-1)
    cos_between = np.einsum("ni,ni->n", v, u) / (np.linalg.norm(v, axis=-1)
                                                 * np.linalg.norm(u, axis=-1))
    between = np.arccos(np.clip(cos_between, -1.0, 1.0))
    angle = np.where(far & (norm_axis > 1e-9),
                     np.minimum(between, np.maximum(excess, 0) / np.linalg.norm(v, axis=-1)),
                     0.0)
    parent = orientations[skeleton[ac].parent]
    local_axis = np.einsum("nji,nj->ni", parent, axis) / np.maximum(norm_axis, 1e-12)[:, None]
    turn = np.concatenate([np.cos(angle / 2)[:, None],
                           np.sin(angle / 2)[:, None] * local_axis], axis=-1)
    wanted = quaternion_multiply(turn, current)
    return {ac: apply_limits({ac: wanted}, skeleton)[0][ac]}


def geometry(skeleton: Skeleton, side: str, targets: np.ndarray, hands: np.ndarray,
             base: Mapping[str, np.ndarray] | None
             ) -> tuple[tuple[np.ndarray, ...], dict[str, np.ndarray]]:
    """The rows an arm solve's candidates are built from (distance, t_hat, q, side_q and the
    hand in the clavicle's frame), and the rotations above the arm (``base`` with the
    clavicle turned toward far targets)."""
    prefix = _side_prefix(side)
    rows = len(targets)
    base = {k: np.asarray(v, float) for k, v in (base or {}).items()}
    ac, shoulder = prefix + "acromioclavicular", prefix + "shoulder"
    reach, _ = skeleton.derived(("arms", side), lambda: _arm_at_rest(skeleton, side))
    out = -1.0 if side == "right" else 1.0

    base.update(_clavicle_help(skeleton, prefix, targets, base, rows, reach))
    positions, orientations = c_chain_pose(skeleton, shoulder, base, rows)
    parent = orientations[ac]
    parent_t = np.transpose(parent, (0, 2, 1))
    local = np.einsum("nij,nj->ni", parent_t, targets - positions[shoulder])
    distance = np.linalg.norm(local, axis=-1)
    pole = np.einsum("nij,j->ni", parent_t, np.array([out * POLE[0], POLE[1], POLE[2]]))
    t_hat = np.where(distance[:, None] > 1e-9, local / np.maximum(distance, 1e-12)[:, None],
                     pole / np.linalg.norm(pole, axis=-1, keepdims=True))
    q = pole - np.einsum("ni,ni->n", pole, t_hat)[:, None] * t_hat
    degenerate = np.linalg.norm(q, axis=-1) < 1e-6
    if degenerate.any():  # target straight along the pole: bend the elbow backward
        back = np.einsum("nij,j->ni", parent_t[degenerate], np.array([0.0, 0.0, -1.0]))
        th = t_hat[degenerate]
        q[degenerate] = back - np.einsum("ni,ni->n", back, th)[:, None] * th
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    side_q = cross(t_hat, q)
    return (distance, t_hat, q, side_q, parent_t @ hands), base
