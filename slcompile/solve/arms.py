"""The batched arm solver: many wrist targets and hand orientations of one arm in one call.

:func:`solve_arms` is the vectorised form of :func:`slcompile.solve.arm.solve_arm` that the
compiler uses (solving a dictionary means hundreds of thousands of poses, so each numpy step
runs over all of them at once).  It keeps that solver's method, frames and constants (see its
module docstring) with two simplifications that make it closed-form per candidate:

* **Pronation from the hand.**  The wrist's twist axis is locked, so the forearm's pronation
  must carry the hand's twist: with ``M = Rx(-flexion) R_shoulder^T R_parent^T R_hand`` the
  wrist is ``Ry(-pronation) M`` and its locked angle is zero exactly when
  ``pronation = atan2(M[0, 2], M[2, 2])`` (the wrist being ``Rx Rz``, its zyx order with y = 0).
  Flexion and pronation are found by two rounds of fixed-point iteration (flexion depends on
  pronation only through the forearm's small offset from its long axis), and pronation is then
  clipped to the elbow's range.
* **Swivel candidates.**  Instead of a grid over pronation, a few elbow swivels around the
  natural one (every ``COARSE``-th of ``SWIVELS``, 22.5 degrees apart) are tried, each with
  the two pronations that turn the hand the same way (the short way and half a turn
  further, clipped to the range); the candidate kept minimises the hand's error after the
  wrist's limits (the larger of its finger and palm errors plus ``LESSER_AXIS_WEIGHT`` x the
  smaller, plus ``UNREAD_COST`` for each past ``READ_LIMIT``) + ``SHOULDER_CLAMP_COST`` x
  shoulder clamping + ``SWIVEL_COST`` x the swivel's offset (radians).  A row still
  ``FAR_FROM_ASKED`` (the pronation it needs is out of the elbow's range, say) then tries
  the other ``TWISTS`` (the forearm turned 60 degrees less or more, the wrist taking another
  share) at the coarse swivels next to its best, and the swivels between the coarse ones
  around the best; it keeps whichever scores lowest.

Far targets: the acromioclavicular joint turns the clavicle toward a target beyond ``COMFORT``
of the arm's reach (step 1 of the single solver); the spine is left to the torso's own
non-manual rotations (``base``), since the two arms share it.

Every returned rotation has been through the joint limits exactly once, each row clamped as
:func:`slcompile.body.apply_limits` clamps it; ``clamped`` counts, per row, the joint rotations
the limits changed.

Each candidate's arm, its clamps and its score are worked out in C, one pass over all the
candidates of a call (``slcompile/native/arms.c``, held to its former numpy form by
tests/test_native_arms.py); this module builds the rows' geometry and chooses among them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from slcompile import native
from slcompile.body.limits import (
    LIMIT_THRESHOLDS,
    LIMIT_TOLERANCE_DEGREES,
    kernel_box,
)
from slcompile.body.skeleton import Skeleton
from slcompile.solve.arm import (
    COMFORT,
    POLE,
    SHOULDER_CLAMP_COST,
    SWIVEL_COST,
    _range,
    _side_prefix,
    hand_axes,
)
from slcompile.solve.kinematics import ancestors, cross
from slcompile.solve.quaternions import any_of_four

SWIVELS = tuple(np.radians(np.arange(-90.0, 90.1, 7.5)))
"""Elbow swivel offsets (radians) tried around the natural swivel."""
TWISTS = tuple(np.radians([0.0, 180.0, 60.0, -60.0]))
"""Pronation branches (radians): offsets from the forearm turn that carries all of the hand's
twist (0: the short way, 180: the long way round).  Where that turn is beyond the elbow's range
and clipped, a forearm turned less (the wrist's box then taking another share of the error)
can leave the hand nearer to what is asked: the +-60 degree branches try that."""
COARSE = 3
"""A free row tries every ``COARSE``-th swivel first (22.5 degrees apart)."""
FAR_FROM_ASKED = np.radians(35.0)
"""A free row whose best first candidate scores above this (about the degrees its hand is off)
tries the other twist branches at the coarse swivels next to its best, then the swivels
between those around the best (measured on 1,500 dev signs: 30 gains one palm for more
searching, 45 loses three movements)."""
LESSER_AXIS_WEIGHT = 0.5
"""Weight of the smaller of the finger and palm errors in a candidate's score (the larger
counts fully): measured on the dev dictionary, 0 loses finger directions, 1 (the sum) loses
finger directions for palms, 0.5 gains both."""
READ_LIMIT = np.radians(44.0)
"""How far a hand's finger direction or palm normal may be off what is asked and still read
as asked (a viewer, and the conformance judge, take either within 45 degrees)."""
UNREAD_COST = (4.0, 2.0)
"""Radians a candidate's score adds for its finger direction, and for its palm normal, past
``READ_LIMIT``: each is read as written or not, so a candidate reading one more of them
beats one nearer on the whole (fingers 40 and palm 50 degrees off beat 60 and 20).  The
fingers count double: where the limits allow only one, the wrist's flexion carries the
fingers and the palm has the forearm's twist to come back (measured on the full dev
dictionary, with the hold leeway's ``READ_PENALTY``: finger directions read 93.6 -> 95.2%,
palms 96.0 -> 96.7%; on 1,500 dev signs, in a trial with more twist branches, costs (2, 1)
instead read 9 fewer finger directions and 4 more palms)."""
ARM_JOINTS = ("acromioclavicular", "shoulder", "elbow", "wrist")
SWIVELS_ARRAY, TWISTS_ARRAY = np.array(SWIVELS), np.array(TWISTS)


@dataclass(frozen=True, eq=False)
class ArmBatch:
    """Rows of solved arm poses: joint-local rotations (w, x, y, z), (N, 4) per joint, through
    the limits; per row the number of rotations the limits changed; where the wrist ends up
    (N, 3) and the hand's world orientation (N, 3, 3)."""

    rotations: Mapping[str, np.ndarray]
    clamped: np.ndarray
    wrist: np.ndarray
    hand: np.ndarray
    pronation: np.ndarray
    """Each row's forearm pronation (radians)."""
    swivel: np.ndarray
    """Each row's candidate: ``i % len(SWIVELS)`` indexes ``SWIVELS``, ``i // len(SWIVELS)``
    the pronation branch (``TWISTS``: the forearm turned the short or the long way, or 60
    degrees less or more)."""


def hand_orientations(skeleton: Skeleton, side: str, palm: np.ndarray, finger: np.ndarray
                      ) -> np.ndarray:
    """World orientations (N, 3, 3) of hands with these finger directions and palm normals
    (N, 3 each; the palm made perpendicular to the finger)."""
    finger = finger / np.linalg.norm(finger, axis=-1, keepdims=True)
    palm = palm - np.einsum("ni,ni->n", palm, finger)[:, None] * finger
    palm = palm / np.linalg.norm(palm, axis=-1, keepdims=True)
    wanted = np.stack([finger, palm, cross(finger, palm)], axis=-1)
    rest_finger, rest_palm = hand_axes(skeleton, side)
    rest = np.stack([rest_finger, rest_palm, cross(rest_finger, rest_palm)], axis=-1)
    return wanted @ rest.T


def chain_pose(skeleton: Skeleton, tip: str, rotations: Mapping[str, np.ndarray], rows: int
               ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World positions (N, 3) and orientations (N, 3, 3) of ``tip`` and its ancestors, for
    per-row joint-local rotations (N, 4) (missing joints at rest), in one C pass
    (``slcompile/native/chain.c``)."""
    names, parents, offsets = skeleton.derived(("chain", tip), lambda: _chain(skeleton, tip))
    rotated, local = _chain_locals(names, rotations, rows)
    positions, orientations = native.chain_pose_rows(parents, offsets, rotated, local)
    return ({name: positions[n] for n, name in enumerate(names)},
            {name: orientations[n] for n, name in enumerate(names)})


def _chain_locals(names: tuple[str, ...], rotations: Mapping[str, np.ndarray], rows: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Which joints of a chain ``rotations`` turns (J,) and their per-row local rotations
    (J, N, 4; the others' rows unset), as the C chain takes them."""
    rotated = np.array([name in rotations for name in names])
    local = np.empty((len(names), rows, 4))
    for n, name in enumerate(names):
        if rotated[n]:
            local[n] = rotations[name]
    return rotated, local


def _chain(skeleton: Skeleton, tip: str) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """The joints from the root to ``tip``, their parents' indices among them (-1 for the
    root) and their rest offsets (the root's: its position), as ``chain_pose_rows`` takes them
    (read-only)."""
    names = ancestors(skeleton, [tip])
    index = {name: n for n, name in enumerate(names)}
    joints = [skeleton[name] for name in names]
    parents = np.array([-1 if j.parent is None else index[j.parent] for j in joints], np.int64)
    offsets = np.array([j.center if j.parent is None else skeleton.offset(j.name)
                        for j in joints], float)
    parents.setflags(write=False)
    offsets.setflags(write=False)
    return tuple(names), parents, offsets


def _changed(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    return any_of_four(before != after)


def solve_arms(skeleton: Skeleton, side: str, targets: np.ndarray, hands: np.ndarray, *,
               base: Mapping[str, np.ndarray] | None = None,
               swivel: np.ndarray | None = None,
               pronation: np.ndarray | None = None) -> ArmBatch:
    """Solve ``len(targets)`` poses of the ``side`` arm: wrist at ``targets[i]`` (world, metres)
    with the hand's world orientation ``hands[i]`` (3x3, see :func:`hand_orientations`).

    ``base`` gives per-row rotations (N, 4) of the joints above the arm (spine, clavicle) that
    are already decided; the arm is solved on top of them.  ``swivel`` (N,) fixes a row's
    candidate (elbow swivel and pronation branch, as ``ArmBatch.swivel``; -1: choose), so
    that the samples of one movement keep the elbow and forearm of its start and turn
    smoothly; ``pronation`` (N,) radians, NaN for none, makes those rows take the forearm
    turn nearest to it (not the other way round the circle).
    """
    targets = np.asarray(targets, dtype=float).reshape(-1, 3)
    hands = np.asarray(hands, dtype=float).reshape(-1, 3, 3)
    if not len(targets):
        prefix = _side_prefix(side)
        return ArmBatch(rotations={prefix + n: np.zeros((0, 4)) for n in ARM_JOINTS},
                        clamped=np.zeros(0, int), wrist=np.zeros((0, 3)),
                        hand=np.zeros((0, 3, 3)), pronation=np.zeros(0), swivel=np.zeros(0, int))
    if base is None and len(targets) > 1:
        # the same target and hand asked for more than once (a hand that keeps its pose, a
        # repeated stroke) is solved once: each row's solution depends on that row alone
        asked = [targets, hands.reshape(-1, 9)]
        if swivel is not None:
            asked += [np.asarray(swivel, float)[:, None], np.asarray(pronation, float)[:, None]]
        rows = np.ascontiguousarray(np.concatenate(asked, axis=1))
        _, first, again = np.unique(rows.view(np.dtype((np.void, rows.dtype.itemsize
                                                            * rows.shape[1]))).ravel(),
                                    return_index=True, return_inverse=True)
        if len(first) < len(targets):
            solved = _solve_arms(skeleton, side, targets[first], hands[first], None,
                                 None if swivel is None else np.asarray(swivel)[first],
                                 None if pronation is None else np.asarray(pronation)[first])
            return _rows(solved, again.reshape(-1))
    return _solve_arms(skeleton, side, targets, hands, base, swivel, pronation)


def _rows(solved: ArmBatch, take: np.ndarray) -> ArmBatch:
    """The rows ``take`` of ``solved``."""
    return ArmBatch(rotations={k: v[take] for k, v in solved.rotations.items()},
                    clamped=np.asarray(solved.clamped)[take], wrist=solved.wrist[take],
                    hand=solved.hand[take], pronation=solved.pronation[take],
                    swivel=solved.swivel[take])


def _solve_arms(skeleton: Skeleton, side: str, targets: np.ndarray, hands: np.ndarray,
                base: Mapping[str, np.ndarray] | None, swivel: np.ndarray | None,
                pronation: np.ndarray | None) -> ArmBatch:
    prefix = _side_prefix(side)
    rows = len(targets)
    ac, shoulder, elbow, wrist = (prefix + n for n in ARM_JOINTS)
    geometry, base = _geometry(skeleton, side, targets, hands, base, pronation)

    # a fixed row has its own candidate; a free row tries every swivel with the two twist
    # branches that carry all of the hand's twist, and the other branches only where those
    # leave the hand far from what is asked
    fixed = np.zeros(rows, bool) if swivel is None else np.asarray(swivel) >= 0
    free_rows, fixed_rows = np.flatnonzero(~fixed), np.flatnonzero(fixed)
    fixed_arm = _arms(geometry, fixed_rows,
                      np.asarray(swivel)[fixed_rows].astype(int) if len(fixed_rows) else
                      np.zeros(0, int))
    chosen = _chosen(geometry, free_rows)
    psi, theta = np.empty(rows), np.empty(rows)
    psi[free_rows], theta[free_rows] = chosen["psi"], chosen["theta"]
    psi[fixed_rows], theta[fixed_rows] = fixed_arm["psi"], fixed_arm["theta"]
    half_psi, half_theta = psi / 2, theta / 2
    # Rx(theta) @ Ry(psi) as a quaternion: (cos, sin, 0, 0) * (cos, 0, sin, 0)
    q_elbow = np.stack([np.cos(half_theta) * np.cos(half_psi),
                        np.sin(half_theta) * np.cos(half_psi),
                        np.cos(half_theta) * np.sin(half_psi),
                        np.sin(half_theta) * np.sin(half_psi)], axis=-1)
    requested = {ac: base[ac], shoulder: np.empty((rows, 4)), elbow: q_elbow,
                 wrist: np.empty((rows, 4))}
    for joint, key in ((shoulder, "q_sh"), (wrist, "q_wr")):
        requested[joint][free_rows] = chosen[key]
        requested[joint][fixed_rows] = fixed_arm[key]
    # a free row's shoulder and wrist went through the limits when its candidate was scored;
    # the rest go through them here, each row clamped as apply_limits clamps it
    boxes = _arm_boxes(skeleton, side)
    limited = {name: native.limit_rows(geometry.constants, boxes[name], quats)
               for name, quats in ((ac, base[ac]), (elbow, q_elbow),
                                   (shoulder, fixed_arm["q_sh"]), (wrist, fixed_arm["q_wr"]))}
    for joint, key in ((shoulder, "limited_sh"), (wrist, "limited_wr")):
        done = np.empty((rows, 4))
        done[fixed_rows] = limited[joint]
        done[free_rows] = chosen[key]
        limited[joint] = done
    limited = {joint: limited[joint] for joint in requested}
    clamped = sum(_changed(requested[n], limited[n]).astype(int) for n in requested)
    candidate = np.empty(rows, int)
    candidate[free_rows] = chosen["candidate"]
    candidate[fixed_rows] = np.asarray(swivel)[fixed_rows] if len(fixed_rows) else []
    posed = {**base, **limited}
    positions, orientations = chain_pose(skeleton, wrist, posed, rows)
    return ArmBatch(rotations=limited, clamped=np.asarray(clamped),
                    wrist=positions[wrist], hand=orientations[wrist], pronation=psi,
                    swivel=candidate)


def _chosen(geometry: _Geometry, free_rows: np.ndarray) -> dict[str, np.ndarray]:
    """The free rows' candidates: every coarse swivel with the two twist branches that carry
    all of the hand's twist, then, for a row still far from what is asked, the other branches
    and the swivels around its best (as :func:`_solve_arms` describes).  Most calls re-solve
    fixed rows only: then no search is set up at all."""
    if not len(free_rows):
        return {"psi": np.empty(0), "theta": np.empty(0), "candidate": np.empty(0, int),
                **{key: np.empty((0, 4)) for key in ("q_sh", "q_wr", "limited_sh",
                                                      "limited_wr")}}
    coarse = np.arange(0, len(SWIVELS), COARSE)
    first = np.concatenate([coarse, len(SWIVELS) + coarse])
    score, arm = _scored(geometry, free_rows, first, lowest_only=True)
    best = np.argmin(score, axis=0)
    lowest = score[best, np.arange(len(free_rows))]
    chosen = {key: value.reshape((len(first), len(free_rows)) + value.shape[1:])[
        best, np.arange(len(free_rows))] for key, value in arm.items()}
    chosen["candidate"] = first[best]
    far = np.flatnonzero(lowest > FAR_FROM_ASKED)
    if len(far):
        # the other twists at the coarse swivels next to the best, then the swivels between
        # the coarse ones around the best (keeping its twist)
        twists = np.arange(2, len(TWISTS)) * len(SWIVELS)
        index = chosen["candidate"][far] % len(SWIVELS)
        around = np.clip(index[:, None] + COARSE * np.arange(-1, 2), 0, len(SWIVELS) - 1)
        more = (twists[None, :, None] + around[:, None, :]).reshape(len(far), -1)
        if more.shape[1]:
            _improve(chosen, lowest, far, more, geometry, free_rows)
        at = chosen["candidate"][far]
        index, twist = at % len(SWIVELS), at - at % len(SWIVELS)
        steps = np.array([step for step in range(1 - COARSE, COARSE) if step])
        between = np.clip(index[:, None] + steps, 0, len(SWIVELS) - 1)
        _improve(chosen, lowest, far, twist[:, None] + between, geometry, free_rows)
    return chosen


def _geometry(skeleton: Skeleton, side: str, targets: np.ndarray, hands: np.ndarray,
              base: Mapping[str, np.ndarray] | None, pronation: np.ndarray | None
              ) -> tuple[_Geometry, dict[str, np.ndarray]]:
    """What the candidates of the rows are built from, and the rotations above the arm
    (``base`` with the clavicle turned toward targets beyond ``COMFORT`` of the arm's reach),
    worked out row by row in C (``arms.c``'s ``arm_geometry_rows``; the numpy form it
    replaced is tests/reference_arms.py's ``geometry``)."""
    rows = len(targets)
    base = {k: np.asarray(v, float) for k, v in (base or {}).items()}
    reach, constants = skeleton.derived(("arms", side), lambda: _arm_at_rest(skeleton, side))
    names, parents, offsets, ac, shoulder, pole, ac_box = skeleton.derived(
        ("arm geometry", side), lambda: _geometry_constants(skeleton, side))
    rotated, local = _chain_locals(names, base, rows)
    clavicle, distance, t_hat, q, side_q, to_hand = native.arm_geometry(
        constants, parents, offsets, rotated, local, ac, shoulder, targets, hands,
        COMFORT * reach, pole, ac_box)
    base[names[ac]] = clavicle
    geometry = _Geometry(
        rows=(distance, t_hat, q, side_q, to_hand),
        near=None if pronation is None else np.asarray(pronation, float),
        constants=constants)
    return geometry, base


def _geometry_constants(skeleton: Skeleton, side: str) -> tuple:
    """What :func:`_geometry` takes from the skeleton alone: the chain from the root to the
    shoulder (names, parents, offsets), the clavicle's and the shoulder's places in it, the
    pole (the elbow's natural side, turned to this side) and the clavicle's limits."""
    prefix = _side_prefix(side)
    ac, shoulder = prefix + "acromioclavicular", prefix + "shoulder"
    names, parents, offsets = skeleton.derived(("chain", shoulder),
                                               lambda: _chain(skeleton, shoulder))
    out = -1.0 if side == "right" else 1.0
    pole = np.array([out * POLE[0], POLE[1], POLE[2]])
    pole.flags.writeable = False
    return (names, parents, offsets, names.index(ac), names.index(shoulder), pole,
            _arm_boxes(skeleton, side)[ac])


def _arm_boxes(skeleton: Skeleton, side: str) -> dict[str, native.JointBox]:
    """The limits of the arm's four joints (clavicle, shoulder, elbow, wrist) as the C kernels
    take them, worked out once per skeleton."""
    prefix = _side_prefix(side)
    return skeleton.derived(("arm boxes", side), lambda: {
        prefix + name: kernel_box(skeleton, prefix + name) for name in ARM_JOINTS})


def _arm_at_rest(skeleton: Skeleton, side: str) -> tuple[float, native.ArmConstants]:
    """The arm's reach at rest (shoulder to elbow to wrist) and its :func:`_constants`."""
    prefix = _side_prefix(side)
    shoulder, elbow, wrist = (prefix + n for n in ARM_JOINTS[1:])
    rest = {n: np.asarray(skeleton[n].center, float) for n in (shoulder, elbow, wrist)}
    a0, f0 = rest[elbow] - rest[shoulder], rest[wrist] - rest[elbow]
    reach = float(np.linalg.norm(a0) + np.linalg.norm(f0))
    return reach, _constants(skeleton, side, a0, f0, 1.0 if side == "right" else -1.0)


def _improve(chosen: dict[str, np.ndarray], lowest: np.ndarray, which: np.ndarray,
             candidates: np.ndarray, geometry: "_Geometry", free_rows: np.ndarray) -> None:
    """Try ``candidates[j]`` (one row of candidates per entry ``which[j]`` of the free rows)
    and keep, in ``chosen`` and ``lowest``, those that score lower."""
    count = candidates.shape[1]
    # a candidate kept must score below the row's lowest: one that cannot is not finished
    below = np.full(len(geometry.rows[0]), np.inf)
    below[free_rows[which]] = lowest[which]
    score, arm = _scored(geometry, np.tile(free_rows[which], count), candidates.T.ravel(),
                         paired=True, lowest_only=True, below=below)
    score = score.reshape(count, len(which))
    better = np.argmin(score, axis=0)
    picked = better * len(which) + np.arange(len(which))
    won = score[better, np.arange(len(which))] < lowest[which]
    for key, value in arm.items():
        chosen[key][which[won]] = value[picked[won]]
    chosen["candidate"][which[won]] = candidates.T.ravel()[picked[won]]
    lowest[which[won]] = score[better, np.arange(len(which))][won]


@dataclass(frozen=True, eq=False)
class _Geometry:
    """What the candidates of a batch's arms are built from: per row (``rows``) the
    shoulder->target distance and direction, the natural elbow side and the one across it,
    and the hand asked for, all in the clavicle's frame; the pronations to stay near (or
    None); and what every row shares (:func:`_constants`)."""

    rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    near: np.ndarray | None
    constants: native.ArmConstants


def _constants(skeleton: Skeleton, side: str, a0: np.ndarray, f0: np.ndarray, sense: float
               ) -> native.ArmConstants:
    """The C kernel's constants for this arm: the upper arm's and forearm's rest vectors, the
    way a swivel turns, the elbow's flexion and pronation ranges, the hand's rest axes, the
    scoring weights and the shoulder's and wrist's limits."""
    prefix = _side_prefix(side)
    finger, palm = hand_axes(skeleton, side)
    return native.ArmConstants(
        a0=tuple(a0), f0=tuple(f0), sense=sense,
        flexion=_range(skeleton, prefix + "elbow", "x", (-146.0, 0.0)),
        pronation=_range(skeleton, prefix + "elbow", "y", (-90.0, 90.0)),
        finger=tuple(finger), palm=tuple(palm), lesser_axis_weight=LESSER_AXIS_WEIGHT,
        read_limit=READ_LIMIT, unread_cost=UNREAD_COST,
        shoulder_clamp_cost=SHOULDER_CLAMP_COST, swivel_cost=SWIVEL_COST,
        tolerance=np.radians(LIMIT_TOLERANCE_DEGREES), gimbal=LIMIT_THRESHOLDS[0],
        near_gimbal=LIMIT_THRESHOLDS[1], lock_clamp=LIMIT_THRESHOLDS[2],
        shoulder=kernel_box(skeleton, prefix + "shoulder"),
        wrist=kernel_box(skeleton, prefix + "wrist"))


def _arms(g: _Geometry, rows: np.ndarray, candidate: np.ndarray) -> dict[str, np.ndarray]:
    """The arm of each (row, candidate) pair: pronation ``psi`` and flexion ``theta``, and
    the shoulder and wrist rotations ``q_sh``, ``q_wr`` before the limits.  Flexion and
    pronation by two rounds of fixed-point iteration from no pronation, the arm then worked
    out once more for the pronation found (in C: ``slcompile/native/arms.c``)."""
    return native.arm_candidates(g.constants, rows, candidate, g.rows, g.near, SWIVELS_ARRAY,
                                 TWISTS_ARRAY, score=False)


def _scored(g: _Geometry, rows: np.ndarray, candidates: np.ndarray, paired: bool = False,
            lowest_only: bool = False, below: np.ndarray | None = None
            ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Every candidate of ``candidates`` for every row of ``rows`` (candidate-major; or, when
    ``paired``, candidate i for row i only): the score (len(candidates), len(rows); flat
    when paired) and the arms, with their shoulder and wrist through the limits
    (``limited_sh``, ``limited_wr``).  A candidate's score is the hand's error after the
    wrist's limits (the larger of its finger and palm errors plus ``LESSER_AXIS_WEIGHT`` x the
    smaller, as a viewer reads a clamped wrist, plus ``UNREAD_COST`` for each past
    ``READ_LIMIT``) + ``SHOULDER_CLAMP_COST`` x the shoulder's clamp (radians) +
    ``SWIVEL_COST`` x the swivel's offset (in C: ``slcompile/native/arms.c``).  With
    ``lowest_only`` (for a caller that takes each row's lowest alone), a candidate whose
    swivel and shoulder clamp already cost more than one of its row's, or than ``below`` (a
    score per row of the geometry that the caller has), is not finished: its score is
    +infinity (its wrist's limited rotation NaN; its whole arm NaN where the swivel alone
    costs too much)."""
    every = candidates if paired else np.repeat(candidates, len(rows))
    arm = native.arm_candidates(g.constants, rows if paired else np.tile(rows, len(candidates)),
                                every, g.rows, g.near, SWIVELS_ARRAY, TWISTS_ARRAY, score=True,
                                lowest_only=lowest_only, below=below)
    score = arm.pop("score")
    return (score if paired else score.reshape(len(candidates), len(rows))), arm
