"""The arm and hand pose solver's core (issue #5): pure functions, no timing, no emitting.

:func:`solve_arm` places one wrist at a target point and turns the hand so that its palm normal
and finger direction are the requested ones; :func:`hand_pose` poses the fingers of a handshape.
Both pass every rotation they return through :func:`slcompile.body.apply_limits` (the one place
limits are applied) and return its :class:`~slcompile.body.ClampReport` with them.

Space and frames (``lexicon/skeleton/README.md``): metres, +Y up, the avatar faces +Z, +X is the
avatar's left; every joint rests with the identity orientation; rotations are (w, x, y, z),
local to the parent.

The hand's own axes are read off the skeleton in the rest pose (arms hanging, palms toward the
thighs):

- finger direction: wrist -> middle1 (about -Y at rest);
- palm normal: perpendicular to it, ``(index1 - pinky1) x finger`` for the right hand (about +X at
  rest: toward the body midline) and its negative for the left hand (about -X).

The method, step by step:

1. **Clavicle and spine for far targets.**  Let ``reach`` be upper arm plus forearm length.  When
   the target is more than ``COMFORT`` (0.9) of ``reach`` from the shoulder, the
   acromioclavicular joint first turns the clavicle toward the target, by the angle that would
   move the shoulder by the excess (at most the angle between clavicle and target), taken to its
   limits by ``apply_limits``.  If the excess remains, the spine joints ``SPINE_HELP`` (vl1, vt10,
   vt6, vt1) share equally one rotation about the axis ``(shoulder - vl1) x (target - vl1)`` by
   the angle that would move the shoulder by what is left (at most ``MAX_SPINE_DEGREES`` in all,
   and at most the angle to the target).  The sternoclavicular joints are locked in the skeleton,
   so the clavicle moves at the acromioclavicular joint only.  Nearer targets leave clavicle and
   spine at rest (or at ``base``).
2. **Two-bone IK, analytic.**  The elbow is Rx(flexion) . Ry(pronation) (its zyx order, z
   locked).  For a given pronation the flexion that makes the shoulder-wrist distance equal the
   target distance is closed-form (A cos t + B sin t = C); a distance out of reach takes the
   nearest flexion within the elbow range, so the wrist lands on the ray toward the target as
   near as it can.  The shoulder rotation then maps the shoulder->wrist vector onto the direction
   of the target and the elbow's bending plane onto the swivel plane.
3. **Swivel.**  The elbow lies on the side of the shoulder->target line toward ``POLE`` =
   (0.4 out, -1 down, -0.1 back), out being the avatar's -X for the right arm and +X for the
   left: down and slightly out and back, as a relaxed signer holds it.  ``swivel`` (degrees)
   turns that plane about the shoulder->target axis, right-handed for the right arm and mirrored
   for the left, so equal swivels give mirror poses (negative: the elbow goes out and up).
   The elbow's bending plane is taken as the plane normal to its flexion axis (local -x), which
   is the true shoulder-elbow-wrist plane to within a few degrees and stays defined when the
   arm is straight.
4. **Wrist and forearm twist.**  The wrist has flexion (z) and deviation (x) only (its y is
   locked), so the hand's twist comes from the elbow's pronation and the shoulder's rotation.
   Pronation is searched over its whole range (4 degree steps, then 0.4 within 8 degrees of the
   best), and the swivel within ``SWIVEL_FREEDOM_DEGREES`` of the natural one (15 degree, then
   3.75 degree steps).  For each pair the arm is re-solved (step 2) and the wrist rotation that
   gives the requested hand orientation computed; the pair kept minimises wrist clamping + 20 x
   shoulder clamping (which would move the wrist off the target) + 0.05 x swivel offset +
   0.001 x |pronation| (all in radians).  A secant search on pronation then makes the wrist's
   locked y exactly zero.
5. **Limits.**  All returned rotations go through ``apply_limits`` once; its report is returned.
   (Steps 1 and 4 call it too, to plan within the limits; those calls are not counted.)

A target outside the limits is not searched for the nearest reachable point: the pose is the one
above with its clamped rotations, and ``Solution.distance`` says how far off it is.

Requested directions need not be exactly perpendicular: the finger direction is kept and the palm
normal is made perpendicular to it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from slcompile.body.limits import ClampReport, apply_limits, quaternion_from_euler
from slcompile.body.skeleton import Skeleton
from slcompile.solve.kinematics import (
    forward_kinematics,
    q_wxyz_angle,
    q_wxyz_from_axis_angle,
    q_wxyz_from_matrix,
    q_wxyz_multiply,
)

SIDES = ("right", "left")
COMFORT = 0.9
"""Fraction of the arm's reach beyond which the clavicle, then the spine, help."""
SPINE_HELP = ("vl1", "vt10", "vt6", "vt1")
MAX_SPINE_DEGREES = 40.0
POLE = (0.4, -1.0, -0.1)
"""Elbow pole direction as (out, up, forward) weights: down, slightly out and back."""
PRONATION_STEP_DEGREES = 4.0
SWIVEL_FREEDOM_DEGREES = 60.0
"""How far the solver may turn the elbow off its natural swivel to reach a hand orientation."""
SWIVEL_STEP_DEGREES = 15.0
SHOULDER_CLAMP_COST = 20.0
"""Score per radian of shoulder clamping: it moves the wrist off the target, so it counts far
more than a hand orientation off by the same angle."""
SWIVEL_COST = 0.05
"""Score per radian of swivel off the natural one (against radians of clamping avoided)."""
_PREFER_SMALL_TWIST = 1e-3  # score per radian of pronation: breaks near-ties toward neutral


@dataclass(frozen=True)
class Solution:
    """Joint-local rotations (w, x, y, z), already through ``apply_limits``, and its report."""

    rotations: dict[str, np.ndarray]
    report: ClampReport
    wrist: np.ndarray | None = None
    """Where the wrist is (world, metres) in the returned pose (solve_arm only)."""
    palm_normal: np.ndarray | None = None
    finger_direction: np.ndarray | None = None
    distance: float = 0.0
    """Metres from the wrist to the requested target."""
    extra: Mapping[str, float] = field(default_factory=dict)

    @property
    def clamped(self) -> int:
        return self.report.count


def _side_prefix(side: str) -> str:
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, not {side!r}")
    return "r_" if side == "right" else "l_"


def _unit(v: ArrayLike, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{what}: expected a finite 3-vector, got {v!r}")
    n = np.linalg.norm(v)
    if n < 1e-9:
        raise ValueError(f"{what}: zero vector")
    return v / n


def hand_axes(skeleton: Skeleton, side: str) -> tuple[np.ndarray, np.ndarray]:
    """The hand's finger direction and palm normal in the rest pose (world = wrist-local;
    read-only arrays, worked out once per skeleton and side)."""
    return skeleton.derived(("hand_axes", side), lambda: _hand_axes(skeleton, side))


def _hand_axes(skeleton: Skeleton, side: str) -> tuple[np.ndarray, np.ndarray]:
    p = _side_prefix(side)
    center = lambda name: np.array(skeleton[p + name].center, dtype=float)  # noqa: E731
    finger = _unit(center("middle1") - center("wrist"), "finger axis")
    across = center("index1") - center("pinky1")
    palm = np.cross(across, finger) * (1.0 if side == "right" else -1.0)
    palm -= np.dot(palm, finger) * finger
    palm = _unit(palm, "palm axis")
    finger.setflags(write=False)
    palm.setflags(write=False)
    return finger, palm


def _frame(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Columns: first, second made perpendicular to it, their cross product."""
    a = first / np.linalg.norm(first)
    b = second - np.dot(second, a) * a
    b /= np.linalg.norm(b)
    return np.stack([a, b, np.cross(a, b)], axis=-1)


def hand_target(skeleton: Skeleton, side: str, palm_normal: ArrayLike,
                finger_direction: ArrayLike) -> np.ndarray:
    """World orientation (3x3) of the hand with the requested finger direction and palm normal
    (the palm normal made perpendicular to the finger direction)."""
    finger = _unit(finger_direction, "finger_direction")
    palm = _unit(palm_normal, "palm_normal")
    palm = palm - np.dot(palm, finger) * finger
    if np.linalg.norm(palm) < 1e-6:
        raise ValueError("palm_normal is parallel to finger_direction")
    rest_finger, rest_palm = hand_axes(skeleton, side)
    return _frame(finger, palm) @ _frame(rest_finger, rest_palm).T


def _range(skeleton: Skeleton, joint: str, axis: str, default: tuple[float, float]
           ) -> tuple[float, float]:
    limits = skeleton.limits_of(joint)
    if limits is None:
        return np.radians(default[0]), np.radians(default[1])
    r = limits.range(axis)
    return np.radians(r.lo), np.radians(r.hi)


def _rot_x(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    m = np.zeros(t.shape + (3, 3))
    m[..., 0, 0] = 1
    m[..., 1, 1], m[..., 1, 2], m[..., 2, 1], m[..., 2, 2] = c, -s, s, c
    return m


def _rot_y(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    m = np.zeros(t.shape + (3, 3))
    m[..., 1, 1] = 1
    m[..., 0, 0], m[..., 0, 2], m[..., 2, 0], m[..., 2, 2] = c, s, -s, c
    return m


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def _flexion(a0: np.ndarray, f0: np.ndarray, d: float, psi: np.ndarray,
             lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Elbow flexion (N,) within [lo, hi] making |a0 + Rx(t) Ry(psi) f0| nearest d, and that
    shoulder->wrist vector (N, 3) in the upper arm's rest frame."""
    c, s = np.cos(psi), np.sin(psi)
    v = np.stack([c * f0[0] + s * f0[2], np.full_like(psi, f0[1]), -s * f0[0] + c * f0[2]],
                 axis=-1)
    A = a0[1] * v[:, 1] + a0[2] * v[:, 2]
    B = a0[2] * v[:, 1] - a0[1] * v[:, 2]
    C = (d * d - a0 @ a0 - np.einsum("ni,ni->n", v, v)) / 2 - a0[0] * v[:, 0]
    radius = np.hypot(A, B)
    phi = np.arctan2(B, A)
    delta = np.arccos(np.clip(C / np.maximum(radius, 1e-12), -1.0, 1.0))
    options = np.stack([_wrap(phi + delta), _wrap(phi - delta)], axis=-1)
    outside = np.maximum(lo - options, 0) + np.maximum(options - hi, 0)
    pick = np.argmin(outside + 1e-9 * np.abs(options), axis=-1)
    theta = np.clip(options[np.arange(len(psi)), pick], lo, hi)
    p = a0 + np.einsum("nij,nj->ni", _rot_x(theta), v)
    return theta, p


def _help_far_target(skeleton: Skeleton, prefix: str, target: np.ndarray,
                     rotations: dict[str, np.ndarray], reach: float) -> dict[str, np.ndarray]:
    """Clavicle, then spine, rotations (added to ``rotations``) for a far target (step 1)."""
    ac, shoulder = prefix + "acromioclavicular", prefix + "shoulder"
    pose = forward_kinematics(skeleton, rotations, joints=[shoulder])
    excess = np.linalg.norm(target - pose.positions[shoulder]) - COMFORT * reach
    if excess <= 0:
        return rotations
    # clavicle
    v = pose.positions[shoulder] - pose.positions[ac]
    u = target - pose.positions[ac]
    axis_world = np.cross(v, u)
    if np.linalg.norm(axis_world) > 1e-9:
        between = np.arccos(np.clip(np.dot(v, u) / np.linalg.norm(v) / np.linalg.norm(u), -1, 1))
        angle = min(between, excess / np.linalg.norm(v))
        parent = pose.orientations[skeleton[ac].parent]
        turn = q_wxyz_from_axis_angle(parent.T @ axis_world, angle)
        wanted = q_wxyz_multiply(turn, rotations.get(ac, [1.0, 0, 0, 0]))
        rotations[ac] = apply_limits({ac: wanted}, skeleton)[0][ac]
    # spine
    pose = forward_kinematics(skeleton, rotations, joints=[shoulder])
    excess = np.linalg.norm(target - pose.positions[shoulder]) - COMFORT * reach
    pivot = pose.positions[SPINE_HELP[0]]
    v, u = pose.positions[shoulder] - pivot, target - pivot
    axis_world = np.cross(v, u)
    if excess <= 0 or np.linalg.norm(axis_world) < 1e-9:
        return rotations
    between = np.arccos(np.clip(np.dot(v, u) / np.linalg.norm(v) / np.linalg.norm(u), -1, 1))
    angle = min(between, excess / np.linalg.norm(v), np.radians(MAX_SPINE_DEGREES))
    share = angle / len(SPINE_HELP)
    wanted = {}
    for joint in SPINE_HELP:
        parent = pose.orientations[skeleton[joint].parent]
        turn = q_wxyz_from_axis_angle(parent.T @ axis_world, share)
        wanted[joint] = q_wxyz_multiply(turn, rotations.get(joint, [1.0, 0, 0, 0]))
    rotations.update(apply_limits(wanted, skeleton)[0])
    return rotations


def solve_arm(skeleton: Skeleton, side: str, wrist_target: ArrayLike, palm_normal: ArrayLike,
              finger_direction: ArrayLike, *, swivel: float = 0.0,
              base: Mapping[str, ArrayLike] | None = None, help_far: bool = True,
              help_swivel: bool = True) -> Solution:
    """Rotations putting the ``side`` wrist at ``wrist_target`` (world, metres) with the hand's
    palm normal and finger direction as requested (world unit vectors), through the limits.

    Args:
        swivel: degrees about the shoulder->target axis away from the natural elbow (see the
            module docstring; mirrored for the left arm).
        base: rotations already decided for the rest of the body (the torso, say); the arm is
            solved on top of them.  Clavicle and spine help for far targets is added to them.
        help_far: let the clavicle and spine help (step 1).

    Returns:
        A :class:`Solution` whose ``rotations`` hold the acromioclavicular, shoulder, elbow and
        wrist of that side, plus the ``SPINE_HELP`` joints when the spine helped or ``base``
        gave them (only then);
        ``distance`` is how far the limited pose's wrist is from the target.
    """
    prefix = _side_prefix(side)
    target = np.asarray(wrist_target, dtype=float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise ValueError(f"wrist_target: expected a finite 3-vector, got {wrist_target!r}")
    hand = hand_target(skeleton, side, palm_normal, finger_direction)
    ac, shoulder, elbow, wrist = (prefix + n for n in
                                  ("acromioclavicular", "shoulder", "elbow", "wrist"))
    rest = {n: np.array(skeleton[n].center, dtype=float) for n in (shoulder, elbow, wrist)}
    a0, f0 = rest[elbow] - rest[shoulder], rest[wrist] - rest[elbow]
    reach = np.linalg.norm(a0) + np.linalg.norm(f0)

    rotations: dict[str, np.ndarray] = {k: np.asarray(v, dtype=float)
                                        for k, v in (base or {}).items()}
    if help_far:
        rotations = _help_far_target(skeleton, prefix, target, rotations, reach)
    pose = forward_kinematics(skeleton, rotations, joints=[shoulder])
    parent = pose.orientations[ac]
    t = parent.T @ (target - pose.positions[shoulder])
    d = float(np.linalg.norm(t))
    out = -1.0 if side == "right" else 1.0
    pole = parent.T @ np.array([out * POLE[0], POLE[1], POLE[2]])
    t_hat = t / d if d > 1e-9 else pole / np.linalg.norm(pole)
    q = pole - np.dot(pole, t_hat) * t_hat
    if np.linalg.norm(q) < 1e-6:  # target straight along the pole: bend the elbow backward
        q = parent.T @ np.array([0.0, 0.0, -1.0])
        q -= np.dot(q, t_hat) * t_hat
    q /= np.linalg.norm(q)
    sense = -out  # right-handed about the shoulder->target axis for the right arm, mirrored
    side_q = np.cross(t_hat, q)

    flex_lo, flex_hi = _range(skeleton, elbow, "x", (-146.0, 0.0))
    pro_lo, pro_hi = _range(skeleton, elbow, "y", (-90.0, 90.0))

    def evaluate(turn: np.ndarray, psi: np.ndarray):
        """Per row: score, flexion, shoulder and wrist quaternions, and the wrist's (x, z)
        matrix entry (zero when its locked y angle is zero), for swivel offsets ``turn``."""
        angle = sense * (np.radians(swivel) + turn)
        elbow_side = np.cos(angle)[:, None] * q + np.sin(angle)[:, None] * side_q
        target_frame = np.stack([np.broadcast_to(t_hat, elbow_side.shape),
                                 np.cross(elbow_side, t_hat), elbow_side], axis=-1)
        theta, p = _flexion(a0, f0, d, psi, flex_lo, flex_hi)
        p_hat = p / np.linalg.norm(p, axis=-1, keepdims=True)
        ref = np.array([-1.0, 0.0, 0.0])  # the elbow's flexion axis, sign as a0 x p when bent
        n_s = ref - np.einsum("ni,i->n", p_hat, ref)[:, None] * p_hat
        n_s /= np.linalg.norm(n_s, axis=-1, keepdims=True)
        source = np.stack([p_hat, n_s, np.cross(p_hat, n_s)], axis=-1)
        r_shoulder = target_frame @ np.transpose(source, (0, 2, 1))
        forearm = parent @ r_shoulder @ _rot_x(theta) @ _rot_y(psi)
        r_wrist = np.transpose(forearm, (0, 2, 1)) @ hand
        q_sh, q_wr = q_wxyz_from_matrix(r_shoulder), q_wxyz_from_matrix(r_wrist)
        limited, _ = apply_limits({shoulder: q_sh, wrist: q_wr}, skeleton)
        score = (q_wxyz_angle(q_wr, limited[wrist])
                 + SHOULDER_CLAMP_COST * q_wxyz_angle(q_sh, limited[shoulder])
                 + _PREFER_SMALL_TWIST * np.abs(psi) + SWIVEL_COST * np.abs(turn))
        return score, theta, q_sh, q_wr, r_wrist[:, 0, 2]

    # coarse grid over (swivel offset, pronation), then finer around the best
    step = np.radians(PRONATION_STEP_DEGREES)
    pronations = np.linspace(pro_lo, pro_hi, max(2, int(round((pro_hi - pro_lo) / step)) + 1))
    turns = np.radians(np.arange(-SWIVEL_FREEDOM_DEGREES, SWIVEL_FREEDOM_DEGREES + 1e-9,
                                 SWIVEL_STEP_DEGREES)) if help_swivel else np.zeros(1)
    tt, pp = (a.ravel() for a in np.meshgrid(turns, pronations, indexing="ij"))
    score = evaluate(tt, pp)[0]
    best = int(np.argmin(score))
    turn, psi = tt[best], pp[best]
    if help_swivel:
        fine_t = np.clip(turn + np.radians(np.linspace(-SWIVEL_STEP_DEGREES, SWIVEL_STEP_DEGREES,
                                                       9)),
                         -np.radians(SWIVEL_FREEDOM_DEGREES), np.radians(SWIVEL_FREEDOM_DEGREES))
    else:
        fine_t = np.zeros(1)
    fine_p = np.clip(psi + np.radians(np.linspace(-2 * PRONATION_STEP_DEGREES,
                                                  2 * PRONATION_STEP_DEGREES, 41)),
                     pro_lo, pro_hi)
    tt, pp = (a.ravel() for a in np.meshgrid(fine_t, fine_p, indexing="ij"))
    score, theta, q_sh, q_wr, lock = evaluate(tt, pp)
    best = int(np.argmin(score))
    turn, psi = tt[best], pp[best]
    # the wrist's y is locked: make it exactly zero by a secant search on pronation
    chosen = evaluate(np.array([turn]), np.array([psi]))
    same_turn = tt == turn
    for _ in range(8):
        if abs(chosen[4][0]) < 1e-10:
            break
        rows = np.flatnonzero(same_turn)
        order = np.argsort(np.abs(pp[rows] - psi))
        other = rows[order[1]] if len(order) > 1 else None
        if other is None:
            break
        g0, g1 = chosen[4][0], lock[other]
        if g0 == g1:
            break
        candidate = float(np.clip(psi - g0 * (psi - pp[other]) / (g0 - g1), pro_lo, pro_hi))
        trial = evaluate(np.array([turn]), np.array([candidate]))
        if trial[0][0] > chosen[0][0] + 1e-9 and abs(trial[4][0]) >= abs(chosen[4][0]):
            break
        pp = np.append(pp, psi)
        tt = np.append(tt, turn)
        lock = np.append(lock, chosen[4][0])
        same_turn = np.append(same_turn, True)
        psi, chosen = candidate, trial
    score, theta, q_sh, q_wr = (c[0] for c in chosen[:4])

    requested = {n: v for n, v in rotations.items() if n in SPINE_HELP or n == ac}
    requested.setdefault(ac, np.array([1.0, 0.0, 0.0, 0.0]))
    requested[shoulder] = q_sh
    # the elbow from its own Euler angles (zyx: z locked, y pronation, x flexion)
    requested[elbow] = quaternion_from_euler(np.array([[0.0, psi, theta]]), "zyx")[0]
    requested[wrist] = q_wr
    limited, report = apply_limits(requested, skeleton)
    result = {**rotations, **limited}
    result = {n: v for n, v in result.items() if n in limited}

    final = forward_kinematics(skeleton, {**rotations, **limited}, joints=[wrist])
    orient = final.orientations[wrist]
    rest_finger, rest_palm = hand_axes(skeleton, side)
    position = final.positions[wrist]
    return Solution(rotations=result, report=report, wrist=position,
                    palm_normal=orient @ rest_palm, finger_direction=orient @ rest_finger,
                    distance=float(np.linalg.norm(position - target)),
                    extra={"pronation_degrees": float(np.degrees(psi)),
                           "flexion_degrees": float(np.degrees(theta)),
                           "swivel_degrees": float(swivel + np.degrees(turn))})


FINGERS = ("index", "middle", "ring", "pinky")


def hand_pose(shape, side: str = "right", skeleton: Skeleton | None = None, *,
              curl: float = 0.0) -> Solution:
    """Finger and thumb rotations of a handshape (a :class:`Handshape` or its lexicon key, e.g.
    ``"S14c"``... any key of ``load_handshapes()``), the four fingers bent ``curl`` degrees
    further (shared among their three joints; a finger movement), through the limits."""
    from slcompile.body.skeleton import load_skeleton
    from slcompile.lexicon.handshapes import load_handshapes
    from slcompile.solve.hands import wanted_rotations

    _side_prefix(side)
    skeleton = skeleton or load_skeleton()
    if isinstance(shape, str):
        shapes = load_handshapes()
        if shape not in shapes:
            raise KeyError(f"no handshape {shape!r} in the handshape lexicon")
        shape = shapes[shape]
    wanted = wanted_rotations(shape, side, skeleton, curl)
    limited, report = apply_limits(wanted, skeleton)
    return Solution(rotations=limited, report=report)
