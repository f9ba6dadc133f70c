"""slcompile's compiled kernels: the inner loops that numpy would run as hundreds of calls over
a batch, written row by row in C (``*.c`` here) and loaded with ctypes.

The library is built with the package (the wheel's build hook, ``tools/hatch_native.py``), or in
a checkout by ``python slcompile/native/build.py``.  Each kernel has a numpy-facing wrapper here
that checks shapes and types and allocates the outputs; the C never keeps state.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from slcompile.native.build import library_name

_FOLDER = Path(__file__).resolve().parent
# arrays go to C as their addresses: each wrapper makes its arrays C-contiguous of the type
# the kernel takes (numpy's ndpointer would check that again, at a microsecond a pointer)
_F64 = _U8 = _I64 = ctypes.c_void_p
_BYTE = ctypes.c_char


def _at(array: np.ndarray) -> int:
    """The address of a C-contiguous array's data, for a kernel's pointer argument: by a ctypes
    view of its buffer (3x quicker than numpy's ``.ctypes``, and a kernel call passes dozens),
    or, where ctypes cannot view it (read-only, empty), by numpy's."""
    try:
        return ctypes.addressof(_BYTE.from_buffer(array))
    except (TypeError, ValueError):
        return array.ctypes.data


_D = ctypes.c_double


class JointBox(ctypes.Structure):
    """A joint's limits for the C kernels: its Euler order (axes, sign) and the ranges listed
    in that order (radians); ``has_limits`` 0 for a free joint."""

    _fields_ = [("has_limits", ctypes.c_int), ("axes", ctypes.c_int * 3), ("sign", _D),
                ("lo", _D * 3), ("hi", _D * 3)]


class ArmConstants(ctypes.Structure):
    """What the pairs of one :func:`arm_candidates` call share (``arms.c``'s ArmConstants)."""

    _fields_ = [("a0", _D * 3), ("f0", _D * 3), ("sense", _D), ("flexion", _D * 2),
                ("pronation", _D * 2), ("finger", _D * 3), ("palm", _D * 3),
                ("lesser_axis_weight", _D), ("read_limit", _D), ("unread_cost", _D * 2),
                ("shoulder_clamp_cost", _D), ("swivel_cost", _D), ("tolerance", _D),
                ("gimbal", _D), ("near_gimbal", _D), ("lock_clamp", _D),
                ("shoulder", JointBox), ("wrist", JointBox)]


class SlerpCheck(ctypes.Structure):
    """What the intervals of one :func:`slerps_inside` call share (``slerps.c``'s SlerpCheck):
    the order group's Euler order and thresholds, the bound's product, the tolerance, the
    lock's sine, the middle angle's sine form and the fractions a step near the lock is
    checked at (``spread``: up to 16)."""

    _fields_ = [("axes", ctypes.c_int * 3), ("sign", _D), ("gimbal", _D), ("near_gimbal", _D),
                ("lock_clamp", _D), ("slerp_product", _D), ("tolerance", _D),
                ("lock_pass_sine", _D), ("form", (_D * 4) * 4), ("lock_samples", ctypes.c_int64),
                ("spread", _D * 16), ("spread_count", ctypes.c_int64)]


class Torso(ctypes.Structure):
    """The torso as :func:`torso_check` takes it (``torso.c``'s Torso): its heights, the centre
    of its ellipse, its semi-axes and their squares, and those grown by the clearance's margin
    and their squares (each worked out as the numpy form does)."""

    _fields_ = [(name, _D) for name in ("low", "high", "cx", "cz", "ax", "az", "ax2", "az2",
                                        "exit_a", "exit_b", "exit_a2", "exit_b2")]


def _load() -> ctypes.CDLL:
    path = _FOLDER / library_name(_FOLDER)
    if not path.exists():
        raise ImportError(f"slcompile's compiled kernels are not built ({path.name} is missing "
                          f"in {_FOLDER}): reinstall slcompile (pip install .), or in a "
                          f"checkout run: python slcompile/native/build.py")
    library = ctypes.CDLL(str(path))
    library.clamp_rows.argtypes = [_F64, ctypes.c_int64, ctypes.c_int, ctypes.c_int,
                                   ctypes.c_int, ctypes.c_double, _F64, _F64, ctypes.c_double,
                                   ctypes.c_double, ctypes.c_double, ctypes.c_double, _F64, _U8,
                                   _F64]
    library.clamp_rows.restype = None
    order = [ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double]
    library.outside_box_rows.argtypes = [_F64, ctypes.c_int64, *order, _F64, _F64,
                                         ctypes.c_double, _U8]
    library.euler_in_box_rows.argtypes = [_F64, ctypes.c_int64, *order, _F64, _F64, _F64]
    library.halfway_outside_rows.argtypes = [_F64, _F64, ctypes.c_int64, *order, _F64, _F64,
                                             ctypes.c_double, _U8]
    library.euler_rows.argtypes = [_F64, ctypes.c_int64, *order, _F64]
    library.quaternion_rows.argtypes = [_F64, ctypes.c_int64, *order, _F64]
    for name in ("outside_box_rows", "euler_in_box_rows", "halfway_outside_rows", "euler_rows",
                 "quaternion_rows"):
        getattr(library, name).restype = None
    library.chain_pose_rows.argtypes = [ctypes.c_int64, _I64, _F64, _U8, _F64, ctypes.c_int64,
                                        _F64, _F64]
    library.chain_pose_rows.restype = None
    library.arm_candidates.argtypes = [ctypes.POINTER(ArmConstants), ctypes.c_int64, _I64,
                                       _I64, _F64, _F64, _F64, _F64, _F64, ctypes.c_void_p,
                                       _F64, ctypes.c_int64, _F64, ctypes.c_int, _F64, _F64,
                                       _F64, _F64, _F64, _F64, _F64, _F64, _F64, _U8,
                                       ctypes.c_void_p, ctypes.c_void_p]
    library.arm_candidates.restype = None
    library.arm_geometry_rows.argtypes = [ctypes.POINTER(ArmConstants), ctypes.c_int64, _I64,
                                          _F64, _U8, _F64, ctypes.c_int64, ctypes.c_int64,
                                          ctypes.c_int64, _F64, _F64, ctypes.c_double, _F64,
                                          ctypes.POINTER(JointBox), _F64, _F64, _F64, _F64,
                                          _F64, _F64, _F64]
    library.arm_geometry_rows.restype = None
    library.limit_rows.argtypes = [ctypes.POINTER(ArmConstants), ctypes.POINTER(JointBox), _F64,
                                   ctypes.c_int64, _F64]
    library.limit_rows.restype = None
    library.stored_rotations.argtypes = [_F64, ctypes.c_int64, _I64, ctypes.c_void_p]
    library.stored_rotations.restype = None
    library.slerps_inside.argtypes = [ctypes.POINTER(SlerpCheck), _F64, ctypes.c_int64, _F64,
                                      _I64, _I64, _U8, ctypes.c_int64, _F64, _F64, ctypes.c_int,
                                      _U8]
    library.slerps_inside.restype = None
    library.lock_sine_rows.argtypes = [ctypes.POINTER(SlerpCheck), _F64, _F64, ctypes.c_int64,
                                       _F64, _F64]
    library.lock_sine_rows.restype = None
    library.torso_check.argtypes = [ctypes.POINTER(Torso), _F64, _F64, _F64, ctypes.c_int64,
                                    ctypes.c_int64, ctypes.c_int, ctypes.c_double,
                                    ctypes.c_double, _F64, _F64, _U8]
    library.torso_check.restype = None
    library.inserted_keys.argtypes = [_F64, ctypes.c_int64, _I64, _U8, ctypes.c_int64, _I64,
                                      _I64, _F64, ctypes.c_int64, *order, _F64]
    library.inserted_keys.restype = None
    library.coupling_rows.argtypes = [_F64, _F64, ctypes.c_int64, ctypes.c_double, _F64]
    library.coupling_rows.restype = None
    library.key_angles.argtypes = [_F64, ctypes.c_int64, ctypes.c_int64, _I64, ctypes.c_int64,
                                   _U8, _F64, _F64, *order, _F64]
    library.key_angles.restype = None
    library.kept_keys.argtypes = [_F64, ctypes.c_int64, ctypes.c_int64, ctypes.c_double, _U8]
    library.kept_keys.restype = None
    library.nearest_dots.argtypes = [_F64, ctypes.c_int64, ctypes.c_int64, _F64]
    library.nearest_dots.restype = None
    return library


_LIBRARY = _load()


def clamp_rows(quats: np.ndarray, order: tuple, lo: np.ndarray, hi: np.ndarray,
               tolerance: float, near_gimbal: float, lock_clamp: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``limits.c``'s ``clamp_rows``: quaternions (N, 4) of the Euler ``order`` (its axes, the
    sign, the gimbal threshold) clamped to the boxes [lo, hi] (N, 3), with the thresholds on
    the middle angle's cosine near the lock; see :func:`slcompile.body.limits._clamp_rows`."""
    quats, lo, hi = _rows(quats, lo, hi, width=(4, 3, 3))
    rows = len(quats)
    result, outside, moved = np.empty((rows, 4)), np.empty(rows, np.uint8), np.empty(rows)
    *axes, sign, gimbal = order
    _LIBRARY.clamp_rows(_at(quats), rows, *axes, sign, _at(lo), _at(hi), float(tolerance),
                        gimbal, float(near_gimbal), float(lock_clamp), _at(result),
                        _at(outside), _at(moved))
    return result, outside.view(bool), moved


def _rows(*arrays: np.ndarray, width: tuple[int, ...]) -> list[np.ndarray]:
    """The arrays as C-contiguous float64, checked to have the same rows and these widths."""
    out = [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]
    rows = len(out[0])
    if any(a.shape != (rows, w) for a, w in zip(out, width)):
        raise ValueError(f"expected rows of widths {width}, got {[a.shape for a in out]}")
    return out


def euler_rows(quats: np.ndarray, order: tuple) -> np.ndarray:
    """``limits.c``'s ``euler_rows``: the Euler triples (N, 3) of quaternions (N, 4) in the
    ``order`` (its axes, the sign, the gimbal threshold); see
    :func:`slcompile.body.limits.euler_from_quaternion`."""
    (quats,) = _rows(quats, width=(4,))
    out = np.empty((len(quats), 3))
    _LIBRARY.euler_rows(_at(quats), len(quats), *order, _at(out))
    return out


def quaternion_rows(angles: np.ndarray, order: tuple) -> np.ndarray:
    """``limits.c``'s ``quaternion_rows``: the unit quaternions (N, 4) of Euler triples (N, 3)
    in the ``order``; see :func:`slcompile.body.limits.quaternion_from_euler`."""
    (angles,) = _rows(angles, width=(3,))
    out = np.empty((len(angles), 4))
    _LIBRARY.quaternion_rows(_at(angles), len(angles), *order, _at(out))
    return out


def outside_box_rows(quats: np.ndarray, order: tuple, lo: np.ndarray, hi: np.ndarray,
                     tolerance: float) -> np.ndarray:
    """``limits.c``'s ``outside_box_rows``: which quaternions (N, 4) lie more than
    ``tolerance`` outside their boxes [lo, hi] (N, 3) of the Euler ``order`` (its axes, the
    sign, the gimbal threshold); see :func:`slcompile.body.limits.outside_box`."""
    quats, lo, hi = _rows(quats, lo, hi, width=(4, 3, 3))
    out = np.empty(len(quats), np.uint8)
    _LIBRARY.outside_box_rows(_at(quats), len(quats), *order, _at(lo), _at(hi), float(tolerance),
                              _at(out))
    return out.view(bool)


def euler_in_box_rows(quats: np.ndarray, order: tuple, lo: np.ndarray, hi: np.ndarray
                      ) -> np.ndarray:
    """``limits.c``'s ``euler_in_box_rows``; see :func:`slcompile.body.limits.euler_in_box`."""
    quats, lo, hi = _rows(quats, lo, hi, width=(4, 3, 3))
    out = np.empty((len(quats), 3))
    _LIBRARY.euler_in_box_rows(_at(quats), len(quats), *order, _at(lo), _at(hi), _at(out))
    return out


def halfway_outside_rows(first: np.ndarray, last: np.ndarray, order: tuple, lo: np.ndarray,
                         hi: np.ndarray, tolerance: float) -> np.ndarray:
    """``limits.c``'s ``halfway_outside_rows``: whether the slerp halfway between the unit
    quaternions ``first`` and ``last`` (N, 4 each) lies more than ``tolerance`` outside the
    boxes [lo, hi] (N, 3) of the Euler ``order``; see
    :func:`slcompile.body.limits.halfway_outside`."""
    first, last, lo, hi = _rows(first, last, lo, hi, width=(4, 4, 3, 3))
    out = np.empty(len(first), np.uint8)
    _LIBRARY.halfway_outside_rows(_at(first), _at(last), len(first), *order, _at(lo), _at(hi),
                                  float(tolerance), _at(out))
    return out.view(bool)


def chain_pose_rows(parents: np.ndarray, offsets: np.ndarray, rotated: np.ndarray,
                    local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``chain.c``'s ``chain_pose_rows``: world positions (J, N, 3) and orientations
    (J, N, 3, 3) of a chain of J joints (root first; ``parents`` their parents' chain
    indices, -1 for the root; ``offsets`` (J, 3) their rest offsets, the root's its position)
    with the joint-local rotations ``local`` (J, N, 4) of the joints ``rotated`` (J,)."""
    parents = np.ascontiguousarray(parents, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.float64)
    rotated = np.ascontiguousarray(rotated, dtype=np.uint8)
    local = np.ascontiguousarray(local, dtype=np.float64)
    joints, rows = local.shape[:2]
    if (parents.shape != (joints,) or offsets.shape != (joints, 3)
            or rotated.shape != (joints,) or local.shape != (joints, rows, 4)
            or (parents >= np.arange(joints)).any()):
        raise ValueError(f"chain_pose_rows: parents {parents.shape}, offsets {offsets.shape}, "
                         f"local {local.shape}")
    positions, orientations = np.empty((joints, rows, 3)), np.empty((joints, rows, 3, 3))
    _LIBRARY.chain_pose_rows(joints, _at(parents), _at(offsets), _at(rotated), _at(local), rows,
                             _at(positions), _at(orientations))
    return positions, orientations


def arm_candidates(constants: ArmConstants, rows: np.ndarray, candidates: np.ndarray,
                   geometry: tuple[np.ndarray, ...], near: np.ndarray | None,
                   swivels: np.ndarray, twists: np.ndarray, score: bool, lowest_only: bool = False,
                   below: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """``arms.c``'s ``arm_candidates``: for each pair (``rows[n]``, ``candidates[n]``) the arm
    (``psi``, ``theta``, ``q_sh``, ``q_wr``) and, with ``score``, its shoulder and wrist through
    the limits (``limited_sh``, ``limited_wr``) and its ``score``.  ``geometry`` is the batch's
    per-row distance (R,), target direction, elbow side and the side across it (R, 3 each) and
    hand in the clavicle's frame (R, 3, 3); ``near`` (R,) the pronations to stay near, or None.
    With ``lowest_only``, a pair that cannot score below one of its row's worked out before it
    (the pairs are worked out the smallest swivels first), nor below ``below[row]`` (R,; a
    score the caller has already), is left unfinished (score +infinity, ``limited_wr`` NaN,
    and its whole arm NaN where its swivel's cost alone is too high): each row's lowest pair
    and score (of those below ``below``) stay what they are.  See
    :func:`slcompile.solve.arms._arms`."""
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    candidates = np.ascontiguousarray(candidates, dtype=np.int64)
    distance, t_hat, q_side, across, to_hand = (np.ascontiguousarray(a, dtype=np.float64)
                                                for a in geometry)
    count = len(rows)
    if candidates.shape != (count,) or (count and rows.max() >= len(distance)):
        raise ValueError(f"arm_candidates: {count} rows, candidates {candidates.shape}")
    near_array = None if near is None else np.ascontiguousarray(near, dtype=np.float64)
    out = {"psi": np.empty(count), "theta": np.empty(count), "q_sh": np.empty((count, 4)),
           "q_wr": np.empty((count, 4))}
    scored = {"limited_sh": np.empty((count, 4)), "limited_wr": np.empty((count, 4)),
              "score": np.empty(count)} if score else {}
    spare = np.empty(0)
    swivels = np.ascontiguousarray(swivels, dtype=np.float64)
    twists = np.ascontiguousarray(twists, dtype=np.float64)
    # scratch: each row's flexion at no pronation, worked out by its first candidate
    first_bend, first_p = np.empty((len(distance), 5)), np.empty((len(distance), 3))
    first_done = np.zeros(len(distance), np.uint8)
    row_best, order = None, None
    if score and lowest_only:
        row_best = (np.full(len(distance), np.inf) if below is None
                    else np.array(below, dtype=np.float64))
        if row_best.shape != distance.shape:
            raise ValueError(f"arm_candidates: below {row_best.shape}, {len(distance)} rows")
        order = np.argsort(np.abs(swivels[candidates % len(swivels)]), kind="stable")
    _LIBRARY.arm_candidates(
        ctypes.byref(constants), count, _at(rows), _at(candidates), _at(distance), _at(t_hat),
        _at(q_side), _at(across), _at(to_hand), None if near_array is None else _at(near_array),
        _at(swivels), len(swivels), _at(twists), int(score),
        *(_at(a) for a in (out["psi"], out["theta"], out["q_sh"], out["q_wr"])),
        *(_at(scored.get(key, spare)) for key in ("limited_sh", "limited_wr", "score")),
        _at(first_bend), _at(first_p), _at(first_done),
        None if row_best is None else _at(row_best), None if order is None else _at(order))
    return {**out, **scored}


def arm_geometry(constants: ArmConstants, parents: np.ndarray, offsets: np.ndarray,
                 rotated: np.ndarray, local: np.ndarray, ac: int, shoulder: int,
                 targets: np.ndarray, hands: np.ndarray, comfort_reach: float,
                 pole_axis: np.ndarray, ac_box: JointBox) -> tuple[np.ndarray, ...]:
    """``arms.c``'s ``arm_geometry_rows``: from the chain to the shoulder (``parents``,
    ``offsets``; ``rotated`` (J,) and ``local`` (J, N, 4) its rows' local rotations; ``ac``
    and ``shoulder`` chain indices), wrist ``targets`` (N, 3) and ``hands`` (N, 3, 3): the
    clavicle's rotations (N, 4, turned toward targets beyond ``comfort_reach`` and through
    ``ac_box``), and in its frame each row's distance (N,), direction to the target, elbow
    side and the side across it (N, 3 each) and hand asked for (N, 3, 3).  See
    :func:`slcompile.solve.arms._geometry`."""
    rows = len(targets)
    joints = len(parents)
    targets = np.ascontiguousarray(targets, dtype=np.float64)
    hands = np.ascontiguousarray(hands, dtype=np.float64)
    if targets.shape != (rows, 3) or hands.shape != (rows, 3, 3) \
            or local.shape != (joints, rows, 4):
        raise ValueError(f"arm_geometry: targets {targets.shape}, hands {hands.shape}, "
                         f"local {local.shape}")
    rotated = np.array(rotated, dtype=np.uint8)  # written: the clavicle's becomes rotated
    local = np.array(local, dtype=np.float64)  # written: the clavicle's rotations
    pole_axis = np.ascontiguousarray(pole_axis, dtype=np.float64)
    positions, orientations = np.empty((joints, rows, 3)), np.empty((joints, rows, 3, 3))
    distance, t_hat, q, side_q = (np.empty(rows), np.empty((rows, 3)), np.empty((rows, 3)),
                                  np.empty((rows, 3)))
    to_hand = np.empty((rows, 3, 3))
    _LIBRARY.arm_geometry_rows(
        ctypes.byref(constants), joints, _at(parents), _at(offsets), _at(rotated), _at(local),
        rows, ac, shoulder, _at(targets), _at(hands), float(comfort_reach), _at(pole_axis),
        ctypes.byref(ac_box), _at(positions), _at(orientations), _at(distance), _at(t_hat),
        _at(q), _at(side_q), _at(to_hand))
    return local[ac], distance, t_hat, q, side_q, to_hand


def limit_rows(constants: ArmConstants, box: JointBox, quats: np.ndarray) -> np.ndarray:
    """``arms.c``'s ``limit_rows``: one joint's rotations (N, 4) through its limits ``box``
    with the arm's thresholds (``constants``), each row as
    :func:`slcompile.body.limits.apply_limits` clamps it."""
    (quats,) = _rows(quats, width=(4,))
    out = np.empty((len(quats), 4))
    _LIBRARY.limit_rows(ctypes.byref(constants), ctypes.byref(box), _at(quats), len(quats),
                        _at(out))
    return out


def stored_rotations(tracks: list[np.ndarray]) -> np.ndarray:
    """``stored.c``'s ``stored_rotations``: the rotation keys of tracks ((J, K, 4) arrays of
    (w, x, y, z), one row of keys per joint) as a glTF stores them, row after row: (N, 4)
    float32 (x, y, z, w), each normalised and in the hemisphere of the key before it in its
    row; see :func:`slcompile.emit.animation._stored`."""
    if any(v.ndim != 3 or v.shape[2] != 4 for v in tracks):
        raise ValueError(f"stored_rotations: shapes {[v.shape for v in tracks]}")
    values = np.ascontiguousarray(np.concatenate([v.reshape(-1) for v in tracks])
                                  if len(tracks) != 1 else tracks[0], dtype=np.float64)
    shapes = np.array([v.shape[:2] for v in tracks], np.int64).reshape(-1)
    out = np.empty((values.size // 4, 4), np.float32)
    _LIBRARY.stored_rotations(_at(values), len(tracks), _at(shapes), _at(out))
    return out


def slerps_inside(check: SlerpCheck, angles: np.ndarray, coupled: np.ndarray, pairs: np.ndarray,
                  counts: np.ndarray, eased: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  near_lock: bool, inside: np.ndarray) -> None:
    """``slerps.c``'s ``slerps_inside`` for one order group: keys' Euler angles (K, J, 3), the
    bound's products (K - 1, J), the intervals ``pairs`` (P,) with their step ``counts`` and
    ``eased`` marks, the joints' boxes ``lo``, ``hi`` (J, 3).  ``inside`` (P,; bool,
    C-contiguous) is cleared, in place, for each interval still marked whose slerps stray; see
    :meth:`slcompile.solve.interpolate.PoseInterpolator._slerps_inside`."""
    angles = np.ascontiguousarray(angles, dtype=np.float64)
    keys, joints = angles.shape[:2]
    coupled, lo, hi = (np.ascontiguousarray(a, dtype=np.float64) for a in (coupled, lo, hi))
    pairs = np.ascontiguousarray(pairs, dtype=np.int64)
    counts = np.ascontiguousarray(counts, dtype=np.int64)
    eased = np.ascontiguousarray(eased, dtype=np.uint8)
    count = len(pairs)
    if (angles.shape != (keys, joints, 3) or coupled.shape != (max(keys - 1, 0), joints)
            or lo.shape != (joints, 3) or hi.shape != (joints, 3)
            or counts.shape != (count,) or eased.shape != (count,)
            or inside.shape != (count,) or inside.dtype != np.bool_
            or not inside.flags.c_contiguous
            or (count and (pairs.min() < 0 or pairs.max() >= keys - 1))):
        raise ValueError(f"slerps_inside: angles {angles.shape}, coupled {coupled.shape}, "
                         f"{count} pairs, boxes {lo.shape}")
    _LIBRARY.slerps_inside(ctypes.byref(check), _at(angles), joints, _at(coupled), _at(pairs),
                           _at(counts), _at(eased), count, _at(lo), _at(hi), int(near_lock),
                           _at(inside.view(np.uint8)))


def lock_sine_rows(check: SlerpCheck, q0: np.ndarray, q1: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``slerps.c``'s ``lock_sine_rows``: along the slerp from each q0 to its q1 (N, 4 each),
    the largest |sin| of the middle angle of the check's order and the fraction of the way
    where it is (what :func:`slerps_inside` decides a step near the lock by)."""
    q0, q1 = _rows(q0, q1, width=(4, 4))
    sine, nearest = np.empty(len(q0)), np.empty(len(q0))
    _LIBRARY.lock_sine_rows(ctypes.byref(check), _at(q0), _at(q1), len(q0), _at(sine),
                            _at(nearest))
    return sine, nearest


def torso_check(torso: Torso, wrist: np.ndarray, local: np.ndarray, hand: np.ndarray,
                pushes: bool, within: tuple[float, float] | None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``torso.c``'s ``torso_check``: hands of points ``local`` (N, P, 3) in their wrists'
    frames, placed by ``wrist`` (N, 3) and ``hand`` (N, 3, 3).  With ``pushes``, how far (N,)
    each must move and which way (N, 3) to clear the torso; with ``within`` (semi-axes), which
    have a point inside that ellipse at the torso's heights (else empty arrays).  See
    :meth:`slcompile.solve.clearance.TorsoClearance._torso_check`."""
    wrist, local, hand = (np.ascontiguousarray(a, dtype=np.float64) for a in (wrist, local, hand))
    rows = len(wrist)
    if (wrist.shape != (rows, 3) or local.ndim != 3 or local.shape[0] != rows
            or local.shape[2] != 3 or hand.shape != (rows, 3, 3)):
        raise ValueError(f"torso_check: wrist {wrist.shape}, local {local.shape}, "
                         f"hand {hand.shape}")
    push, normal = np.empty(rows if pushes else 0), np.empty((rows if pushes else 0, 3))
    near = np.empty(rows if within else 0, np.uint8)
    spare = np.empty(0)
    width, depth = within if within else (-1.0, -1.0)
    _LIBRARY.torso_check(ctypes.byref(torso), _at(wrist), _at(local), _at(hand), rows,
                         local.shape[1], int(pushes), float(width), float(depth),
                         _at(push if pushes else spare), _at(normal if pushes else spare),
                         _at(near))
    return push, normal, near.view(bool)


def inserted_keys(out: np.ndarray, angles: np.ndarray, index: np.ndarray, moved: np.ndarray,
                  pair: np.ndarray, slots: np.ndarray, fraction: np.ndarray,
                  order: tuple) -> None:
    """``densify.c``'s ``inserted_keys`` for one Euler ``order`` group: in the keys ``out``
    (rows, J, 4; float64, C-contiguous), whose inserted keys ``slots`` (N,) still hold the
    first key of their intervals ``pair`` (N,), each of the group's joints (``index``, its
    columns) that moves over its interval (``moved``, (K - 1, J)) is set to its Euler angles
    (``angles``, (K, J_g, 3)) interpolated ``fraction`` (N,) of the way, in the hemisphere of
    the key it starts from; see :meth:`slcompile.solve.interpolate.PoseInterpolator.densify`."""
    angles = np.ascontiguousarray(angles, dtype=np.float64)
    index = np.ascontiguousarray(index, dtype=np.int64)
    moved = np.ascontiguousarray(moved, dtype=np.uint8)
    pair, slots = (np.ascontiguousarray(a, dtype=np.int64) for a in (pair, slots))
    fraction = np.ascontiguousarray(fraction, dtype=np.float64)
    keys, width = angles.shape[:2]
    rows, joints = out.shape[:2]
    count = len(pair)
    if (out.dtype != np.float64 or not out.flags.c_contiguous or out.shape != (rows, joints, 4)
            or angles.shape != (keys, width, 3) or index.shape != (width,)
            or moved.shape != (max(keys - 1, 0), joints) or slots.shape != (count,)
            or fraction.shape != (count,)
            or (width and (index.min() < 0 or index.max() >= joints))
            or (count and (pair.min() < 0 or pair.max() >= keys - 1
                           or slots.min() < 0 or slots.max() >= rows))):
        raise ValueError(f"inserted_keys: out {out.shape}, angles {angles.shape}, "
                         f"{width} joints, moved {moved.shape}, {count} keys")
    _LIBRARY.inserted_keys(_at(angles), width, _at(index), _at(moved), joints, _at(pair),
                           _at(slots), _at(fraction), count, *order, _at(out))


def coupling_rows(first: np.ndarray, last: np.ndarray, floor: float) -> np.ndarray:
    """``densify.c``'s ``coupling_rows``: per row of Euler angles ``first`` and ``last``
    (N, 3 each), the densifier's bound on how far a slerp between them strays; see
    :func:`slcompile.solve.interpolate._coupling`."""
    first, last = _rows(first, last, width=(3, 3))
    out = np.empty(len(first))
    _LIBRARY.coupling_rows(_at(first), _at(last), len(first), float(floor), _at(out))
    return out


def key_angles(keys: np.ndarray, index: np.ndarray, moved: np.ndarray, lo: np.ndarray,
               hi: np.ndarray, order: tuple) -> np.ndarray:
    """``densify.c``'s ``key_angles``: the Euler angles (K, J_g, 3) in the ``order`` of the
    keys (K, J, 4) of one order group's joints (``index``, their columns), each in its box
    [lo, hi] (J_g, 3), worked out where a joint's key differs from the one before
    (``moved``, (K - 1, J)), repeated where it holds still; see
    :meth:`slcompile.solve.interpolate.PoseInterpolator._key_angles`."""
    keys, lo, hi = (np.ascontiguousarray(a, dtype=np.float64) for a in (keys, lo, hi))
    index = np.ascontiguousarray(index, dtype=np.int64)
    moved = np.ascontiguousarray(moved, dtype=np.uint8)
    count, joints = keys.shape[:2]
    width = len(index)
    if (keys.shape != (count, joints, 4) or index.shape != (width,)
            or moved.shape != (max(count - 1, 0), joints) or lo.shape != (width, 3)
            or hi.shape != (width, 3)
            or (width and (index.min() < 0 or index.max() >= joints))):
        raise ValueError(f"key_angles: keys {keys.shape}, {width} joints, moved {moved.shape}, "
                         f"boxes {lo.shape}")
    out = np.empty((count, width, 3))
    _LIBRARY.key_angles(_at(keys), count, joints, _at(index), width, _at(moved), _at(lo),
                        _at(hi), *order, _at(out))
    return out


def kept_keys(rotations: np.ndarray, tolerance: float) -> np.ndarray:
    """``keys.c``'s ``kept_keys``: per joint and key of rotations (J, K, 4), whether the key is
    kept (the first and the last, and any not within ``tolerance`` of both its neighbours);
    see :func:`slcompile.solve.motion.keyed_groups`."""
    rotations = np.ascontiguousarray(rotations, dtype=np.float64)
    if rotations.ndim != 3 or rotations.shape[2] != 4:
        raise ValueError(f"kept_keys: rotations {rotations.shape}")
    kept = np.empty(rotations.shape[:2], np.uint8)
    _LIBRARY.kept_keys(_at(rotations), rotations.shape[0], rotations.shape[1], float(tolerance),
                       _at(kept))
    return kept.view(bool)


def nearest_dots(keys: np.ndarray) -> np.ndarray:
    """``keys.c``'s ``nearest_dots``: per step between keys (K, J, 4), the smallest |dot| of a
    joint's two quaternions (K - 1,); see :func:`slcompile.solve.motion.frames_to_add`."""
    keys = np.ascontiguousarray(keys, dtype=np.float64)
    if keys.ndim != 3 or keys.shape[2] != 4 or not keys.shape[1]:
        raise ValueError(f"nearest_dots: keys {keys.shape}")
    out = np.empty(max(len(keys) - 1, 0))
    _LIBRARY.nearest_dots(_at(keys), len(keys), keys.shape[1], _at(out))
    return out
