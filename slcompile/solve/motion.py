"""Stage 4, solve: plans -> animation clips (:class:`~slcompile.ir.pose.Clip`).

:func:`solve_plans` poses many signs at once: it turns every plan into hand samples
(:mod:`.samples`), solves them (:mod:`.reach`, batched over the signs) and lays each sign out
in time (:mod:`.layout`): from rest, through its phases, back to rest, every joint's keys at
the times the motion needs, with via poses where a hand would pass through the torso between
two keys (:mod:`.clearance`), densified so that interpolation stays within the limits
(:mod:`.interpolate`), each interval as long as the way its densified keys take needs for no
joint to turn faster than ``timing.PEAK_DEGREES_S``.  Face, head and torso poses are keyed on
their own times (:mod:`.face`).  Joint limits are applied inside the solvers only
(``apply_limits``); their counts add up into each clip's ``extras.clamped``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Sequence

import numpy as np

from slcompile import native
from slcompile.body.limits import apply_limits, quaternion_multiply
from slcompile.body.skeleton import Skeleton
from slcompile.ir.plan import Plan
from slcompile.ir.pose import Clip, JointKeys
from slcompile.solve import timing
from slcompile.solve.body import BodyModel
from slcompile.solve.clearance import TorsoClearance, Via
from slcompile.solve.face import face_tracks
from slcompile.solve.layout import Laid, MotionOptions, lay_out, transition_frames
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.quaternions import angles_between, any_of_four, slerp
from slcompile.solve.reach import solve_samples
from slcompile.solve.samples import plan_samples

__all__ = ["BATCH", "MotionOptions", "SolvedSign", "frames_to_add", "keyed_groups", "solve_plans",
           "solved_one_by_one", "stretched"]

BATCH = 768
"""Plans solved together.  The solver's cost is mostly per call (60 to 70 batched arm solves a
batch, whatever its size), so larger batches are cheaper a sign: measured on 1,500 signs, 512
takes about 20% less CPU than 128, and about 60 MB more at the peak.  On the dev dictionary
with --jobs 2, 768 against 512 (three runs each, alternately): compile 9.07 to 9.20 s against
9.32 to 9.38 s, batch 9.81 to 10.03 s against 10.11 to 10.20 s, the batch's process tree 263
MB at its peak against 240 MB; 1,024 gained no more and took the batch to 280 MB."""
DENSIFY_SIGNS = 64
"""Signs densified, or checked for the torso between keys, in one call: densified keys and
followed paths are many (every joint, float64), so a whole batch at once would hold about
100 MB more at its peak.  64 takes no more time than 128 (on 2,048 entries: 1.58 and 1.59
ms a sign) and 15 MB less at a batch's peak (the batch command's process tree: 244 MB
against 283 MB with --jobs 2)."""
STILL = 1e-9
"""How far (in every component of its quaternion) a joint's key may be from another and still
be the same rotation: a joint whose keys all are of its first does not move, and a key of the
same rotation as the keys on both sides of it adds nothing."""
CLEARANCE_ROUNDS = 2
"""Rounds of via poses: the second checks the ways to and from the first round's vias."""


@dataclass(frozen=True, eq=False)
class SolvedSign:
    """One sign's keyed motion: arm and hand joints on shared ``times``, face tracks, the
    segments and the clamp count; ``inner`` = (first, last) key index of the sign proper
    (without the movement from and back to rest), for joining signs into a sentence."""

    plan: Plan
    joints: tuple[str, ...]
    times: np.ndarray
    rotations: np.ndarray
    face: tuple[JointKeys, ...]
    segments: tuple[dict, ...]
    clamped: int
    inner: tuple[int, int]
    extras: dict

    def clip(self) -> Clip:
        tracks = list(keyed_groups(self.joints, self.times, self.rotations)) if self.joints \
            else []
        tracks.extend(self.face)
        return Clip(self.plan.name, tuple(tracks), self.extras)


def keyed_groups(joints: tuple[str, ...], times: np.ndarray, rotations: np.ndarray
                 ) -> list[JointKeys]:
    """The keys that move: a key of a joint that holds still on both sides (the same rotation
    as the keys before and after it) adds nothing to the interpolation and is dropped; joints
    left with the same key times share one :class:`JointKeys` (one times accessor)."""
    keep = native.kept_keys(rotations, STILL)  # (J, K), in C: slcompile/native/keys.c
    groups: dict[bytes, list[int]] = {}
    for row in range(len(joints)):
        groups.setdefault(keep[row].tobytes(), []).append(row)
    # checked once as a whole, then split (the groups are parts of it)
    return JointKeys(joints, times, rotations).split(
        list(groups.values()), [keep[rows[0]] for rows in groups.values()])


def solve_plans(plans: Sequence[Plan], body: BodyModel,
                options: MotionOptions = MotionOptions()) -> list[SolvedSign]:
    """Every plan solved and timed (order kept), ``BATCH`` plans at a time (the batched
    solver's arrays grow with the batch; this keeps memory flat in the number of signs)."""
    return list(solved_one_by_one(plans, body, options))


def solved_one_by_one(plans: Sequence[Plan], body: BodyModel,
                      options: MotionOptions = MotionOptions()) -> Iterator[SolvedSign]:
    """:func:`solve_plans` handing out each sign as it is finished: a caller that turns it
    into what it keeps (a clip, a file) holds a batch's densified keys one sign at a time."""
    for start in range(0, len(plans), BATCH):
        chunk = plans[start:start + BATCH]
        samples = {(i, side): plan_samples(plan, side) for i, plan in enumerate(chunk)
                   for side in plan.hands}
        solved = solve_samples(samples, body)
        laid = [lay_out(plan, i, samples, solved, body, options) for i, plan in enumerate(chunk)]
        del samples, solved  # laid out: what a batch holds at its peak is its keys
        laid = _cleared(laid, body, options)
        for i, keys in enumerate(_densified(laid, options.fps)):
            finished = _finish(*_slowed(laid[i], *keys), body, options)
            laid[i] = None  # finished (the densifying never looks back)
            yield finished


# --- laying a sign out in time ---------------------------------------------------------------


def _cleared(laid: list[Laid], body: BodyModel, options: MotionOptions) -> list[Laid]:
    """The signs with via poses where a hand would pass through the torso between two keys
    (:meth:`TorsoClearance.vias`), up to ``DENSIFY_SIGNS`` signs over the same joints checked
    in one call (the paths followed are many); the signs given vias are checked again (the
    ways to and from each via), up to ``CLEARANCE_ROUNDS`` rounds."""
    laid = list(laid)
    pending = range(len(laid))
    for _ in range(CLEARANCE_ROUNDS):
        groups: dict[int, list[int]] = {}
        for i in pending:
            if laid[i].joints:
                groups.setdefault(id(laid[i].between), []).append(i)
        changed = []
        for members in (members[start:start + DENSIFY_SIGNS] for members in groups.values()
                        for start in range(0, len(members), DENSIFY_SIGNS)):
            joints = laid[members[0]].joints
            clearance = body.memo(("clearance", joints),
                                  lambda: TorsoClearance(body.skeleton, joints))
            found = clearance.vias_of_runs([(laid[i].keys, laid[i].eased) for i in members],
                                           laid[members[0]].between)
            for i, own in zip(members, found):
                if own:
                    laid[i] = _with_vias(laid[i], own, clearance, options.fps)
                    changed.append(i)
        pending = sorted(changed)
        if not pending:
            break
    return laid


def _with_vias(laid: Laid, vias: list[Via], clearance: TorsoClearance, fps: float
               ) -> Laid:
    """The sign with each via pose put in its interval: a transition becomes two (each as
    long as its own way needs: the hand goes out around the body and in again), a stroke's
    interval is split where the via lies on it, longer where the joint-speed bound asks;
    every key, segment and span after the via moves by the time added."""
    keys, frames, eased = list(laid.keys), list(laid.frames), list(laid.eased)
    segments = [dict(s) for s in laid.segments]
    spans = [list(s) for s in laid.phase_spans]
    end, first_inner, inner_last = laid.end, laid.first_inner, laid.inner_last
    for via in sorted(vias, key=lambda v: -v.interval):  # from the last: indices stay valid
        i = via.interval
        a, b = frames[i], frames[i + 1]
        start, target = keys[i], keys[i + 1]
        wrists = clearance.wrists(np.stack([start, via.pose, target]))
        if eased[i]:
            first = transition_frames(start, via.pose, wrists[0], wrists[1], laid.speed, fps,
                                       from_rest=i == 0)
            second = transition_frames(via.pose, target, wrists[1], wrists[2], laid.speed,
                                        fps, from_rest=i + 1 == len(keys) - 1)
            if first + second < b - a:
                first = round((b - a) * first / max(first + second, 1))
                second = b - a - first
        else:  # a stroke: the via where it lies on the way, no joint faster than the bound
            first = max(via.fraction * (b - a), _turn_frames(start, via.pose, fps))
            second = max((1 - via.fraction) * (b - a), _turn_frames(via.pose, target, fps))
            added = max(0, int(np.ceil(first + second - (b - a) - 1e-9)))
            second = b - a + added - first
        shift = a + first + second - b
        frames = frames[:i + 1] + [a + first] + [f + shift for f in frames[i + 1:]]
        keys.insert(i + 1, via.pose)
        eased.insert(i + 1, eased[i])
        segments, spans, end = _later(segments, spans, end, b, shift)
        first_inner += first_inner > i
        inner_last += inner_last > i
    return laid._replace(keys=np.stack(keys), frames=np.asarray(frames, float),
                         eased=np.array(eased, bool), first_inner=first_inner,
                         inner_last=inner_last, phase_spans=tuple(map(tuple, spans)), end=end,
                         segments=tuple(segments))


def _later(segments: list[dict], spans: list, end: float, at: float, shift: float):
    """Segments, phase spans and end with every frame from ``at`` on ``shift`` later."""
    for segment in segments:
        segment["f0"] += shift if segment["f0"] >= at else 0
        segment["f1"] += shift if segment["f1"] >= at else 0
    return segments, [[f + shift if f >= at else f for f in span] for span in spans], \
        end + shift


def _slowed(laid: Laid, dense: np.ndarray, frames: np.ndarray, where: np.ndarray,
            added: np.ndarray) -> tuple[Laid, np.ndarray, np.ndarray, np.ndarray]:
    """The sign with each interval ``added[k]`` frames longer (its densified keys spread over
    the longer time): the way between two keys can be far longer than the angle between
    them, where an Euler-angle path goes round a joint's box; every later key, segment and
    span moves by the time added."""
    slow = np.flatnonzero(added > 0)
    if not len(slow):
        return laid, dense, frames, where
    segments, spans, end = [dict(s) for s in laid.segments], \
        [list(s) for s in laid.phase_spans], laid.end
    for k in slow[::-1]:
        segments, spans, end = _later(segments, spans, end, laid.frames[k + 1], added[k])
    return laid._replace(segments=tuple(segments), phase_spans=tuple(map(tuple, spans)),
                         end=end), dense, stretched(frames, where, added), where


def stretched(frames: np.ndarray, where: np.ndarray, added: np.ndarray) -> np.ndarray:
    """Densified key frames (D,) with each interval between the keys at ``where`` made
    ``added[k]`` frames longer where that is positive (its keys spread over the longer time,
    every later one moved by the time added)."""
    frames = frames.copy()
    for k in np.flatnonzero(added > 0)[::-1]:  # from the last: the frames before stay put
        first, last = where[k], where[k + 1]
        a, b = frames[first], frames[last]
        frames[first:last + 1] = a + (frames[first:last + 1] - a) * (b - a + added[k]) / (b - a)
        frames[last + 1:] += added[k]
    return frames


def _turn_frames(a: np.ndarray, b: np.ndarray, fps: float) -> float:
    """Frames (fractional) the largest joint turn from ``a`` to ``b`` takes at
    ``timing.PEAK_DEGREES_S``."""
    return float(np.degrees(angles_between(a, b)).max()) / timing.PEAK_DEGREES_S * fps


def _densified(laid: list[Laid], fps: float
               ) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Every sign's keys densified (:meth:`PoseInterpolator.densify`; transitions eased), in
    order, up to ``DENSIFY_SIGNS`` signs over the same joints in one call (their keys end to
    end, nothing inserted between one sign's last key and the next one's first; a bounded
    call, as densified keys are many); and per interval the frames it must be longer for no
    joint to turn faster than ``timing.PEAK_DEGREES_S`` along the way the densified keys take
    (``timing.EASE_PEAK_FACTOR`` more for a transition; see :func:`_slowed`)."""
    groups: dict[int, list[int]] = {}
    for i, sign in enumerate(laid):
        groups.setdefault(id(sign.between), []).append(i)
    chunks: dict[int, list[int]] = {}  # sign -> the signs densified with it
    for members in groups.values():
        for start in range(0, len(members), DENSIFY_SIGNS):
            chunk = members[start:start + DENSIFY_SIGNS]
            for i in chunk:
                chunks[i] = chunk
    done: dict[int, tuple] = {}
    for i in range(len(laid)):
        if i not in done:
            done.update(_densify_together(laid, chunks[i], fps))
        yield done.pop(i)


def _densify_together(laid: list[Laid], members: list[int], fps: float) -> dict[int, tuple]:
    """:func:`_densified` of the signs ``members`` (over the same joints), by sign."""
    between = laid[members[0]].between
    if not between.joints:
        return {i: (laid[i].keys, laid[i].frames, np.arange(len(laid[i].keys)),
                    np.zeros(len(laid[i].eased))) for i in members}
    least = len(timing.EASE_FRACTIONS) + 1
    keys = np.concatenate([laid[i].keys for i in members])
    frames = np.concatenate([laid[i].frames for i in members])
    eased = np.concatenate([np.append(laid[i].eased, False) for i in members])[:-1]
    cut = np.concatenate([np.append(np.zeros(len(laid[i].eased), bool), True)
                          for i in members])[:-1]
    dense, dense_frames, where = between.densify(keys, frames, eased, least=least, cut=cut)
    added = frames_to_add(dense, where, frames, eased, cut, fps)
    out, start = {}, 0
    for i in members:
        count = len(laid[i].keys)
        first, last = where[start], where[start + count - 1]
        out[i] = (dense[first:last + 1], dense_frames[first:last + 1],
                  where[start:start + count] - first,
                  np.maximum(added[start:start + count - 1], 0.0))
        start += count
    return out


def frames_to_add(dense: np.ndarray, where: np.ndarray, frames: np.ndarray, eased: np.ndarray,
                  cut: np.ndarray, fps: float) -> np.ndarray:
    """Per interval between the keys at ``frames`` (K,), densified to ``dense`` (the keys at
    ``where``), the whole frames it must be longer for no joint to turn faster than
    ``timing.PEAK_DEGREES_S`` along the way the densified keys take (``timing.EASE_PEAK_FACTOR``
    more where ``eased``; none where ``cut``; 0 or less where it is long enough)."""
    # each interval's way: its densified steps' largest joint turns added up (a bound on
    # every joint's own way; one arc cosine per step, not per joint), per interval (a
    # running sum over all the signs would carry the rounding of the signs before into this
    # one's intervals): the last key is the last dense one
    nearest = native.nearest_dots(dense)  # in C: slcompile/native/keys.c
    way = np.degrees(np.add.reduceat(2 * np.arccos(np.clip(nearest, 0.0, 1.0)), where[:-1]))
    needed = way * np.where(eased, timing.EASE_PEAK_FACTOR, 1.0) / timing.PEAK_DEGREES_S
    return np.where(cut, 0.0, np.ceil(needed * fps - np.diff(frames) - 1e-9))


def _finish(laid: Laid, dense: np.ndarray, dense_frames: np.ndarray, where: np.ndarray,
            body: BodyModel, options: MotionOptions) -> SolvedSign:
    """The solved sign from its densified keys: the joints that move, its face, extras."""
    plan, joints, fps = laid.plan, laid.joints, options.fps
    times_s = dense_frames / fps
    if joints:
        # a joint moves where some key is more than STILL off its first in some component: the
        # largest and the smallest key against the first tell (rounding keeps the order of
        # differences), two reductions instead of a difference of every key
        first = dense[0]
        moving = any_of_four((dense.max(axis=0) - first > STILL)
                             | (first - dense.min(axis=0) > STILL))
        rotations = np.transpose(dense, (1, 0, 2))[moving]
    else:
        moving, rotations = np.zeros(0, bool), np.zeros((0, len(dense), 4))
    kept = tuple(j for j, m in zip(joints, moving.tolist()) if m)
    face, face_clamped = face_tracks(plan, list(laid.phase_spans), laid.end, fps,
                                     body.skeleton)
    times_s, rotations, face, merge_clamped, where_merged = merge_shared(
        kept, times_s, rotations, face, body.skeleton)
    where = where_merged[where]  # the laid keys' places among the keys now
    segment_dicts = tuple(_seconds(s, fps) for s in laid.segments)
    clamped = laid.clamped + face_clamped + merge_clamped
    extras = {"source": plan.source, "segments": segment_dicts, "clamped": clamped}
    if plan.gloss is not None:
        extras["gloss"] = plan.gloss
    if plan.entry is not None:
        extras["entry"] = plan.entry
    if plan.origin != "composed":
        extras["origin"] = plan.origin
    if not kept and not face:  # nothing moves: keep the root still so the clip has a track
        kept = ("HumanoidRoot",)
        rotations = np.tile([1.0, 0.0, 0.0, 0.0], (1, len(times_s), 1))
    inner = (int(where[min(laid.first_inner, laid.inner_last)]), int(where[laid.inner_last]))
    return SolvedSign(plan=plan, joints=kept, times=times_s, rotations=rotations, face=face,
                      segments=segment_dicts, clamped=clamped, inner=inner, extras=extras)


def merge_shared(joints: tuple[str, ...], times: np.ndarray, rotations: np.ndarray,
                 face: tuple[JointKeys, ...], skeleton: Skeleton):
    """A non-manual rotation of a joint the arm also moves (a shrug of the clavicle, say) is
    composed onto the arm's keys (sampled at the arm's times), so each joint has one track;
    the composed keys go through the limits (each part was within them, their product need
    not be), and where a viewer's slerp between two composed keys would leave the limits (two
    keys on the edge of a range, the other angles turning far) keys are put between them
    (:func:`_inside_between`).  Returns the key times, the rotations, the face's other tracks,
    how many rotations the limits changed, and where each given key now is.
    A sentence needs it too: one sign's arm may move the joint another sign's face shrugs."""
    shared = [(t, j) for t in face if t.path == "rotation" for j in t.joints if j in joints]
    if not shared:
        return times, rotations, face, 0, np.arange(len(times))
    rotations = rotations.copy()
    composed = {}
    for track, joint in shared:
        row = track.joints.index(joint)
        sampled = np.stack([np.interp(times, track.times_s, track.values[row][:, c])
                            for c in range(4)], axis=-1)
        sampled /= np.linalg.norm(sampled, axis=-1, keepdims=True)
        composed[joint] = quaternion_multiply(
            sampled, composed.get(joint, rotations[joints.index(joint)]))
    limited, report = apply_limits(composed, skeleton)
    for joint, keys in limited.items():
        rotations[joints.index(joint)] = keys
    times, rotations, where = _inside_between(joints, times, rotations, tuple(limited),
                                              skeleton)
    merged = []
    for track in face:
        if track.path != "rotation" or not set(track.joints) & set(joints):
            merged.append(track)
            continue
        keep = [i for i, j in enumerate(track.joints) if j not in joints]
        if keep:
            merged.append(JointKeys(tuple(track.joints[i] for i in keep), track.times_s,
                                    track.values[keep]))
    return times, rotations, tuple(merged), report.count, where


def _inside_between(joints: tuple[str, ...], times: np.ndarray, rotations: np.ndarray,
                    composed: tuple[str, ...], skeleton: Skeleton
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The keys (J, K, 4) at ``times`` with keys put in where the ``composed`` joints' slerps
    would leave their limits (:meth:`PoseInterpolator.densify` of those joints); every other
    joint is keyed there on its own slerp, which a viewer shows between its keys anyway.
    Also where each given key now is."""
    index = [joints.index(joint) for joint in composed]
    between = skeleton.derived(("interpolator", composed),  # layout's, where it has one
                               lambda: PoseInterpolator(skeleton, composed))
    dense, dense_times, where = between.densify(np.transpose(rotations[index], (1, 0, 2)), times)
    if len(dense_times) == len(times):
        return times, rotations, where
    pair = np.clip(np.searchsorted(times, dense_times, side="right") - 1, 0, len(times) - 2)
    fraction = (dense_times - times[pair]) / (times[pair + 1] - times[pair])
    out = slerp(rotations[:, pair], rotations[:, pair + 1], fraction[None])
    out[:, where] = rotations
    out[index] = np.transpose(dense, (1, 0, 2))
    return dense_times, out, where


def _seconds(segment: dict, fps: float) -> dict:
    out = dict(segment)  # its other keys in order, then t0 and t1
    out["t0"] = out.pop("f0") / fps
    out["t1"] = out.pop("f1") / fps
    return out


