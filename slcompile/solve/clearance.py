"""Hands kept out of the torso between keys: via poses where the played path would go through.

The reaching solver keeps each hand sample out of the torso (``reach._keep_out_of_torso``), but
what a viewer plays between two keys is an interpolation of every joint's rotation, and the
hand it carries can cut through the body on the way (from rest to a place in front of the
chest, say, or from one side of the chest to the other).  :class:`TorsoClearance` follows the
arms along every interval between keys of many signs at once (the arm joints' Euler angles
interpolated as :class:`~slcompile.solve.interpolate.PoseInterpolator` does, the hand's points
carried by the wrist, forward kinematics over all samples in one pass) and, for each interval
whose path takes a hand point into the torso, gives a via pose: the path's deepest pose with
the wrist moved out along the torso's normal, re-solved by the batched arm solver
(:func:`~slcompile.solve.arms.solve_arms`, so that the joint limits are applied in the one
place they are).  The torso is :class:`~slcompile.solve.body.BodyModel`'s (an ellipse between
the vl5 and vt1 heights); the spine is taken at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from slcompile import native
from slcompile.body.limits import euler_in_box, quaternion_from_euler
from slcompile.body.skeleton import Skeleton
from slcompile.solve.arms import ARM_JOINTS, solve_arms
from slcompile.solve.body import TORSO_DEPTH_M, TORSO_SEMI_AXES_M
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.quaternions import angles_between, slerp

TRANSITION_SAMPLES = 7
STROKE_SAMPLES = 1
"""Fractions of the way (evenly spread, the keys not counted) at which a transition and a
stroke's step between two samples are followed at least."""
STROKE_STEP_RADIANS = np.radians(15.0)
"""A stroke's step in which an arm joint turns further is followed at one more fraction per
this angle (up to ``TRANSITION_SAMPLES``): a step where the arm swings round can take the hand
through the chest and out again between two fractions (a midpoint alone missed 11 cm)."""
TRANSITION_STEP_RADIANS = np.radians(6.0)
MOST_SAMPLES = 31
"""A transition near the torso is followed at a fraction per this much of its largest joint
turn (up to ``MOST_SAMPLES``): a hand can graze a corner of the chest for a tenth of the way
(seven fractions missed 2.5 cm between two signs of a text)."""
END_FRACTIONS = np.array([1.0, 2.0, 30.0, 31.0]) / 32
"""Fractions near its ends at which a transition near the torso is followed too: its densified
keys, which a viewer plays and the judge checks, crowd there (minimum-jerk timing), where the
evenly spread fractions are an eighth of the way apart."""
_ARM_CHAIN_PARENTS = np.arange(-1, len(ARM_JOINTS))
"""The parents in an arm's chain (``_Arm.chain``): its root, then each joint on the last."""
DEEPER_THAN_KEY_M = 0.01
"""The way from or to a key inside the torso gets a via where it goes this much deeper than
that key."""
REFINE_NEAR_M = 0.1
"""A transition is followed finely only where one of its first samples has the hand this near
the torso (a hand that grazes the chest between two samples is near it at both)."""
RESHAPE_NEAR_M = 0.05
"""A hand changing shape along a way is posed only where straight lines between its keys'
points pass this near the torso (a finger's arc strays from them by a few centimetres)."""
CLEAR_MARGIN_M = 0.015
"""How far outside the torso's ellipse a via puts the hand's deepest point (the check itself
uses the ellipse as it is: the body's, already a little generous)."""
SIDES = ("right", "left")


class Via(NamedTuple):
    """A pose (J, 4) to put ``fraction`` of the way through interval ``interval`` (between key
    ``interval`` and the next), and how far (metres) the path there was inside the torso."""

    interval: int
    fraction: float
    pose: np.ndarray
    depth: float


@dataclass(frozen=True, eq=False)
class _Arm:
    """One side's arm inside a pose array: columns of its arm joints and of the joints below
    the wrist, the rest geometry of both and the arm joints' limit boxes."""

    side: str
    columns: np.ndarray          # (4,) ARM_JOINTS in the pose's joints
    chain: np.ndarray            # (5, 3) the arm's root (its sternoclavicular joint) at rest,
                                 # then each arm joint's offset from its parent
    orders: tuple                # per arm joint its Euler order (None: a free joint)
    lo: np.ndarray               # (4, 3) radians
    hi: np.ndarray
    hand_parents: np.ndarray     # per joint below the wrist: its parent's row (-1: the wrist)
    hand_offsets: np.ndarray     # (H, 3)
    hand_columns: np.ndarray     # (H,) column in the pose (-1: not keyed, at rest)
    middle: int                  # row of the middle finger's base (the palm's centre with it)
    reach: float                 # the farthest a hand point can be from the wrist


@dataclass(frozen=True, eq=False)
class TorsoClearance:
    """Torso clearance over a fixed list of joints (poses are arrays (J, 4) of (w, x, y, z))."""

    skeleton: Skeleton
    joints: tuple[str, ...]

    def __post_init__(self) -> None:
        arms = []
        for side in SIDES:
            prefix = "r_" if side == "right" else "l_"
            names = [prefix + j for j in ARM_JOINTS]
            if not all(n in self.joints for n in names):
                continue
            arms.append(self._arm(side, prefix, names))
        object.__setattr__(self, "_arms", tuple(arms))
        low, high = (self.skeleton[n].center[1] for n in ("vl5", "vt1"))
        chest = self.skeleton["vt6"].center
        object.__setattr__(self, "_torso", (low, high, chest[0], chest[2] + TORSO_DEPTH_M))
        ax, az = TORSO_SEMI_AXES_M
        exit_a, exit_b = ax + CLEAR_MARGIN_M, az + CLEAR_MARGIN_M
        object.__setattr__(self, "_kernel_torso", native.Torso(
            *self._torso, ax, az, ax ** 2, az ** 2, exit_a, exit_b, exit_a ** 2, exit_b ** 2))

    def _arm(self, side: str, prefix: str, names: list[str]) -> _Arm:
        skeleton = self.skeleton
        index = {j: i for i, j in enumerate(self.joints)}
        limits = [skeleton.limits_of(n) for n in names]
        lo = np.array([[np.radians(r.lo) for r in l.ranges_in_order] if l else [0.0] * 3
                       for l in limits])
        hi = np.array([[np.radians(r.hi) for r in l.ranges_in_order] if l else [0.0] * 3
                       for l in limits])
        below, rows = [], {prefix + "wrist": -1}
        for name in skeleton.names:
            if skeleton[name].parent in rows:
                rows[name] = len(below)
                below.append(name)
        return _Arm(side, np.array([index[n] for n in names]),
                    np.array([skeleton[skeleton[names[0]].parent].center]
                             + [skeleton.offset(n) for n in names], float),
                    tuple(l.order if l else None for l in limits), lo, hi,
                    np.array([rows[skeleton[n].parent] for n in below]),
                    np.array([skeleton.offset(n) for n in below], float).reshape(-1, 3),
                    np.array([index.get(n, -1) for n in below]),
                    rows.get(prefix + "middle1", -1), _farthest(skeleton, prefix + "wrist", below))

    # --- geometry ---------------------------------------------------------------------------

    def _hand_points(self, arm: _Arm, keys: np.ndarray) -> np.ndarray:
        """The hand's points (K, P, 3) in the wrist's frame for poses (K, J, 4): the wrist,
        every joint below it, and the palm's centre (halfway to the middle finger's base);
        worked out once per distinct hand (a sign's keys repeat a few handshapes)."""
        rows = keys[:, np.maximum(arm.hand_columns, 0)].reshape(len(keys), -1)
        # told apart by a projection (a 1-D sort, far cheaper than sorting rows), checked
        _, first, back = np.unique(rows @ np.sin(np.arange(1, rows.shape[1] + 1)),
                                   return_index=True, return_inverse=True)
        back = back.ravel()
        if not np.array_equal(rows[first][back], rows):
            return self._hand_shape(arm, keys)
        return self._hand_shape(arm, keys[first])[back]

    def _hand_shape(self, arm: _Arm, keys: np.ndarray) -> np.ndarray:
        """:meth:`_hand_points` of each of ``keys`` (forward kinematics below the wrist, in one
        C pass: ``slcompile/native/chain.c``)."""
        count = len(keys)
        keyed = arm.hand_columns >= 0
        local = np.empty((len(arm.hand_parents), count, 4))
        local[keyed] = keys[:, arm.hand_columns[keyed]].transpose(1, 0, 2)
        position, _ = native.chain_pose_rows(arm.hand_parents, arm.hand_offsets, keyed, local)
        position = position.transpose(1, 0, 2)
        palm = position[:, arm.middle] / 2 if arm.middle >= 0 else np.zeros((count, 3))
        return np.concatenate([np.zeros((count, 1, 3)), position, palm[:, None]], axis=1)

    def _arm_angles(self, arm: _Arm, keys: np.ndarray, intervals: np.ndarray
                    ) -> list[np.ndarray | None]:
        """Per arm joint, the Euler angles (K, 3; in the joint's box) of the keys (K, J, 4)
        that ``intervals`` start or end at (zeros at the others), None for a free joint:
        worked out once for every way :meth:`_arm_along` follows over those intervals."""
        ends = np.unique(np.concatenate([intervals, intervals + 1]))
        out: list[np.ndarray | None] = []
        for j, (column, order) in enumerate(zip(arm.columns, arm.orders)):
            if order is None:
                out.append(None)
                continue
            angles = np.zeros((len(keys), 3))
            angles[ends] = euler_in_box(keys[ends, column], order,
                                        np.tile(arm.lo[j], (len(ends), 1)),
                                        np.tile(arm.hi[j], (len(ends), 1)))
            out.append(angles)
        return out

    def _arm_along(self, arm: _Arm, keys: np.ndarray, arm_angles: list[np.ndarray | None],
                   pair: np.ndarray, fraction: np.ndarray) -> np.ndarray:
        """The arm joints' rotations (N, 4, 4) at ``fraction`` of the way from key ``pair``
        to the next: limited joints interpolated in their Euler angles (``arm_angles``, see
        :meth:`_arm_angles`), as the densified keys are, free ones slerped."""
        out = np.empty((len(pair), len(ARM_JOINTS), 4))
        for j, (column, order, angles) in enumerate(zip(arm.columns, arm.orders, arm_angles)):
            if order is None:
                quats = keys[:, column]
                out[:, j] = slerp(quats[pair], quats[pair + 1], fraction)
                continue
            wanted = angles[pair] + fraction[:, None] * (angles[pair + 1] - angles[pair])
            out[:, j] = quaternion_from_euler(wanted, order)
        return out

    def _hand_along(self, arm: _Arm, keys: np.ndarray, offsets: np.ndarray,
                    pair: np.ndarray, fraction: np.ndarray, wrist: np.ndarray,
                    hand: np.ndarray) -> np.ndarray:
        """The hand's points (N, P, 3, wrist frame) at ``fraction`` of the way from key
        ``pair`` to the next, given each key's (``offsets``) and the wrist's place and frame
        there: where the hand changes shape near the torso, its joints slerped and posed (a
        curling finger sweeps out an arc, which straight lines between its ends cut inside),
        elsewhere the straight lines between the keys' own."""
        local = offsets[pair] + fraction[:, None, None] * (offsets[pair + 1] - offsets[pair])
        reshaped = np.any(offsets[pair] != offsets[pair + 1], axis=(1, 2))
        if reshaped.any():
            reshaped &= self._torso_check(wrist, local, hand, RESHAPE_NEAR_M, pushes=False)[2]
        reshaped = np.flatnonzero(reshaped)
        if len(reshaped):
            poses = np.zeros((len(reshaped), keys.shape[1], 4))
            columns = arm.hand_columns[arm.hand_columns >= 0]
            poses[:, columns] = slerp(keys[pair[reshaped]][:, columns],
                                      keys[pair[reshaped] + 1][:, columns], fraction[reshaped])
            local[reshaped] = self._hand_shape(arm, poses)
        return local

    def _wrist_frames(self, arm: _Arm, rotations: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
        """Wrist positions (N, 3) and hand orientations (N, 3, 3) of arm rotations (N, 4, 4)
        (the spine at rest), in one C pass (``slcompile/native/chain.c``): the chain is the
        arm's root at rest, then its joints."""
        local = np.empty((len(ARM_JOINTS) + 1, len(rotations), 4))
        local[1:] = rotations.transpose(1, 0, 2)
        positions, frames = native.chain_pose_rows(_ARM_CHAIN_PARENTS, arm.chain,
                                                   _ARM_CHAIN_PARENTS >= 0, local)
        return positions[-1], frames[-1]

    def wrists(self, keys: np.ndarray) -> np.ndarray:
        """Wrist positions (K, sides, 3) of poses (K, J, 4), the sides in ``SIDES`` order."""
        return np.stack([self._wrist_frames(arm, keys[:, arm.columns])[0]
                         for arm in self._arms], axis=1).reshape(len(keys), -1, 3)

    def _near(self, wrist: np.ndarray, reach: float) -> np.ndarray:
        """Which wrists (N, 3) lie within ``reach`` metres of the torso's box (a bound: a
        hand whose wrist is farther has no point inside)."""
        low, high, cx, cz = self._torso
        ax, az = TORSO_SEMI_AXES_M
        return ((wrist[:, 1] > low - reach) & (wrist[:, 1] < high + reach)
                & (np.abs(wrist[:, 0] - cx) < ax + reach) & (np.abs(wrist[:, 2] - cz) < az + reach))

    def _torso_check(self, wrist: np.ndarray, local: np.ndarray, hand: np.ndarray,
                     within: float | None = None, pushes: bool = True
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For hands of points ``local`` (N, P, 3, in the wrist's frame) at ``wrist`` (N, 3)
        with frames ``hand`` (N, 3, 3): with ``pushes``, how far (N,) each hand must move, and
        which way (N, 3, horizontal), for every point inside the torso to be
        ``CLEAR_MARGIN_M`` outside it (0, and the way +z, where none is inside; the way is out
        along the torso's normal at the point deepest inside); with ``within`` (metres), which
        hands (N,) have a point within about that distance of the torso (inside its ellipse
        grown by that much, at its heights).  Hand by hand in C
        (``slcompile/native/torso.c``); the numpy form it replaced is
        tests/reference_clearance.py."""
        ax, az = TORSO_SEMI_AXES_M
        return native.torso_check(self._kernel_torso, wrist, local, hand, pushes,
                                  None if within is None else (ax + within, az + within))

    # --- the check --------------------------------------------------------------------------

    def _followed(self, arm: _Arm, keys: np.ndarray, arm_angles: list[np.ndarray | None],
                  intervals: np.ndarray, counts: np.ndarray | None,
                  fractions: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """The ways of ``intervals`` (from key i to i + 1) followed at ``counts`` fractions
        each, evenly spread (or at ``fractions``, the same for each): per sample its
        interval, fraction, how far its hand must move to
        get out of the torso (0 where it need not) and which way, its wrist and hand frame,
        and whether the hand passes within ``REFINE_NEAR_M`` of the torso.  Samples whose wrist
        is too far for any point to be inside, or between two keys inside (the reaching's to
        fix: a via cannot help them), are left out; the way from or to one key inside (a touch
        on the chest, say) counts only where it goes ``DEEPER_THAN_KEY_M`` deeper."""
        arm_keys = keys[:, arm.columns]
        if fractions is not None:
            pair, fraction = np.repeat(intervals, len(fractions)), np.tile(fractions,
                                                                           len(intervals))
        else:
            pair = np.repeat(intervals, counts)
            step = np.arange(len(pair)) - np.repeat(np.cumsum(counts) - counts, counts)
            fraction = (step + 1) / (np.repeat(counts, counts) + 1)
        wrist, hand = self._wrist_frames(arm, self._arm_along(arm, keys, arm_angles, pair,
                                                              fraction))
        near = self._near(wrist, arm.reach)
        pair, fraction, wrist, hand = pair[near], fraction[near], wrist[near], hand[near]
        met = np.unique(np.concatenate([pair, pair + 1]))
        offsets = np.zeros((len(keys), len(arm.hand_parents) + 2, 3))
        if len(met):
            offsets[met] = self._hand_points(arm, keys[met])
        key_wrist, key_hand = self._wrist_frames(arm, arm_keys[met])
        key_push = np.zeros(len(keys))
        key_push[met] = self._torso_check(key_wrist, offsets[met], key_hand)[0]
        clear = (key_push[pair] == 0) | (key_push[pair + 1] == 0)
        pair, fraction, wrist, hand = pair[clear], fraction[clear], wrist[clear], hand[clear]
        local = self._hand_along(arm, keys, offsets, pair, fraction, wrist, hand)
        push, normal, near = self._torso_check(wrist, local, hand, REFINE_NEAR_M)
        ends = np.maximum(key_push[pair], key_push[pair + 1])
        push = np.where(push > np.where(ends > 0, ends + DEEPER_THAN_KEY_M, 0.0), push, 0.0)
        return pair, fraction, push, normal, wrist, hand, near

    def vias(self, keys: np.ndarray, checked: np.ndarray, eased: np.ndarray,
             between: PoseInterpolator) -> list[Via]:
        """A via pose for every interval marked in ``checked`` (K - 1,) whose path takes a
        hand into the torso where neither of its keys is (a key inside stays: a via cannot
        help it): at the path's deepest sample, with the arm of the hand inside re-solved for
        its wrist moved out of the torso (the hand's orientation kept), the rest of the pose
        interpolated.  Transitions (``eased``) are followed at ``TRANSITION_SAMPLES``
        fractions of the way, and again at one a ``TRANSITION_STEP_RADIANS`` of their largest
        joint turn where that is more and they pass near the torso; the steps of a stroke at
        ``STROKE_SAMPLES`` or one a ``STROKE_STEP_RADIANS`` (:meth:`_followed`)."""
        if not self._arms or len(keys) < 2:
            return []
        found: dict[int, tuple[float, float, str, np.ndarray, np.ndarray]] = {}
        for arm in self._arms:
            arm_keys = keys[:, arm.columns]
            moving = np.abs(np.diff(arm_keys, axis=0)).max(axis=(1, 2)) > 1e-9
            intervals = np.flatnonzero(checked & moving)
            if not len(intervals):
                continue
            turn = angles_between(arm_keys[intervals], arm_keys[intervals + 1]).max(axis=1)
            strokes = np.clip(np.ceil(turn / STROKE_STEP_RADIANS).astype(int), STROKE_SAMPLES,
                              TRANSITION_SAMPLES)
            fine = np.clip(np.ceil(turn / TRANSITION_STEP_RADIANS).astype(int),
                           TRANSITION_SAMPLES, MOST_SAMPLES)
            arm_angles = self._arm_angles(arm, keys, intervals)
            parts = [self._followed(arm, keys, arm_angles, intervals,
                                    np.where(eased[intervals], TRANSITION_SAMPLES, strokes))]
            # a transition that passes near the torso followed near its ends too, and more
            # finely where it turns far
            close = np.zeros(len(keys), bool)
            close[parts[0][0][parts[0][6]]] = True
            near = eased[intervals] & close[intervals]
            if near.any():
                parts.append(self._followed(arm, keys, arm_angles, intervals[near], None,
                                            END_FRACTIONS))
            finer = near & (fine > TRANSITION_SAMPLES)
            if finer.any():
                parts.append(self._followed(arm, keys, arm_angles, intervals[finer],
                                            fine[finer]))
            pair, fraction, push, normal, wrist, hand = (
                np.concatenate([part[n] for part in parts]) for n in range(6))
            # each interval's deepest sample
            inside = np.flatnonzero(push > 0)
            if not len(inside):
                continue
            order = inside[np.lexsort((push[inside], pair[inside]))]
            last = np.append(pair[order][1:] != pair[order][:-1], True)
            for at in order[last]:
                interval, depth = int(pair[at]), float(push[at])
                if interval in found and found[interval][1] >= depth:
                    continue
                found[interval] = (float(fraction[at]), depth, arm.side,
                                   wrist[at] + depth * normal[at], hand[at])
        if not found:
            return []
        poses = {i: between.between(keys[i], keys[i + 1], [f])[0]
                 for i, (f, *_) in found.items()}
        for arm in self._arms:
            moved = [i for i, v in found.items() if v[2] == arm.side]
            targets = [found[i][3] for i in moved]
            hands = [found[i][4] for i in moved]
            # the other arm's hand may be in the torso at the via too (both hands going to
            # the throat, say): it is moved out there as well, or the via leaves it inside
            others = sorted(i for i, v in found.items() if v[2] != arm.side)
            if others:
                posed = np.array([poses[i] for i in others])
                wrist, hand = self._wrist_frames(arm, posed[:, arm.columns])
                push, normal, _ = self._torso_check(wrist, self._hand_points(arm, posed), hand)
                for n in np.flatnonzero(push > 0):
                    moved.append(others[n])
                    targets.append(wrist[n] + push[n] * normal[n])
                    hands.append(hand[n])
            if not moved:
                continue
            elbow = np.array([poses[i][arm.columns[2]] for i in moved])
            solved = solve_arms(self.skeleton, arm.side, np.array(targets), np.array(hands),
                                pronation=2 * np.arctan2(elbow[:, 2], elbow[:, 0]))
            prefix = "r_" if arm.side == "right" else "l_"
            for n, i in enumerate(moved):
                for j, column in zip(ARM_JOINTS, arm.columns):
                    turned = solved.rotations[prefix + j][n]
                    # in the hemisphere of the interpolated rotation, as keys are kept
                    poses[i][column] = turned if turned @ poses[i][column] >= 0 else -turned
        return [Via(i, found[i][0], poses[i], found[i][1]) for i in sorted(found)]

    def vias_of_runs(self, runs: list[tuple[np.ndarray, np.ndarray]],
                     between: PoseInterpolator) -> list[list[Via]]:
        """:meth:`vias` of many runs of keys checked in one call, each run its keys (K, J, 4)
        and which of its intervals are transitions (K - 1,); none from one run's last key to
        the next one's first.  Per run its vias, intervals counted within the run."""
        keys = np.concatenate([own for own, _ in runs])
        checked = np.concatenate([np.append(np.ones(len(eased), bool), False)
                                  for _, eased in runs])[:-1]
        eased = np.concatenate([np.append(eased, False) for _, eased in runs])[:-1]
        starts = np.cumsum([0] + [len(own) for own, _ in runs])
        out: list[list[Via]] = [[] for _ in runs]
        for via in self.vias(keys, checked, eased, between):
            m = int(np.searchsorted(starts, via.interval, side="right")) - 1
            out[m].append(via._replace(interval=via.interval - int(starts[m])))
        return out


def _farthest(skeleton: Skeleton, wrist: str, below: list[str]) -> float:
    """The longest chain of rest offsets from the wrist to a joint below it: no pose of the
    hand puts a point farther away."""
    length = {wrist: 0.0}
    for name in below:
        length[name] = length[skeleton[name].parent] + float(np.linalg.norm(skeleton.offset(name)))
    return max(length.values())
