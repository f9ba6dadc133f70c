"""Laying one sign out in time: from rest, through its phases, back to rest.

:func:`lay_out` gathers a sign's poses per phase from its solved hand samples (:func:`_posed`:
the arm and finger rotations of every hand, where the wrists are, the clamp count), measures
the ways between them once (:func:`_ways`) and times them (:func:`_timed`): each transition
as long as its distance and turn ask (:func:`transition_frames`, eased by the minimum-jerk
profile when densified), each hold as its dynamics say, each stroke as its path and the
joint-speed bound ask (:mod:`.timing`); a sign planned longer than ``timing.MAX_SIGN_S`` is
timed again, faster.  The result (:class:`Laid`) is the sign's keys before the keys between
them are filled in (:mod:`.interpolate`, in :mod:`.motion`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from slcompile.ir.plan import Plan
from slcompile.solve import timing
from slcompile.solve.arms import ARM_JOINTS
from slcompile.solve.body import BodyModel
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.quaternions import angles_between
from slcompile.solve.samples import Sample, phase_keys


@dataclass(frozen=True)
class MotionOptions:
    """How signs are timed: key times on a grid of ``fps`` frames per second; ``speed``
    multiplies every sign's own speed."""

    fps: float = 30.0
    speed: float = 1.0


def finger_joints(body: BodyModel, side: str) -> tuple[str, ...]:
    """The joints of a hand below the wrist (end sites left out), in skeleton order."""
    return body.memo(("finger_joints", side), lambda: _finger_joints(body, side))


def _finger_joints(body: BodyModel, side: str) -> tuple[str, ...]:
    prefix = "r_" if side == "right" else "l_"
    wrist = prefix + "wrist"
    names = []
    skeleton = body.skeleton
    below = {wrist}
    for name in skeleton.names:
        parent = skeleton[name].parent
        if parent in below:
            below.add(name)
            if not name.endswith("_tip"):
                names.append(name)
    return tuple(names)


def lay_out(plan: Plan, index: int, samples, solved, body: BodyModel,
             options: MotionOptions) -> Laid:
    """The sign in time (:func:`_timed`) from its poses (:func:`_posed`) and the ways between
    them (:func:`_ways`)."""
    posed = _posed(plan, index, samples, solved, body)
    return _timed(plan, posed, _ways(plan, posed), options)


class Posed(NamedTuple):
    """A sign's poses before they are timed: its joints, the interpolator over them, the rest
    pose, per phase the poses (M, J, 4) of all hands and where the wrists are (M, sides, 3),
    the wrists at rest and the clamp count."""

    joints: tuple[str, ...]
    between: PoseInterpolator
    rest: np.ndarray
    phase_poses: list[np.ndarray]
    wrists: list[np.ndarray]
    rest_wrists: np.ndarray
    clamped: int
    settling: list[tuple[np.ndarray, np.ndarray]]
    """Per phase, the joints (J,) and sides (sides,) of the hands that a move phase places
    without a stroke of their own (:func:`_settled`); none for a hold phase."""


def _posed(plan: Plan, index: int, samples, solved, body: BodyModel) -> Posed:
    sides = [s for s in plan.hands if (index, s) in solved]
    joints: list[str] = []
    for side in sides:
        prefix = "r_" if side == "right" else "l_"
        joints += [prefix + j for j in ARM_JOINTS] + list(finger_joints(body, side))
    rest = np.zeros((len(joints), 4))
    rest[:, 0] = 1.0
    between = body.memo(("interpolator", tuple(joints)),
                        lambda: PoseInterpolator(body.skeleton, tuple(joints)))
    clamped = 0
    # per side, every sample's pose (arm then fingers) and its samples by phase; the clamp
    # count is every sample's (each belongs to one phase)
    side_poses, by_phase = {}, {}
    for side in sides:
        rows, result = samples[(index, side)], solved[(index, side)]
        fingers = finger_joints(body, side)
        # each (handshape, curl) looked up once: a hand's samples share a few
        shapes: dict[tuple[str, float], int] = {}
        which = [shapes.setdefault((row.handshape, row.curl), len(shapes)) for row in rows]
        finger_rows = np.stack([body.finger_array(shape, side, curl, fingers)
                                for shape, curl in shapes])[which]
        side_poses[side] = np.concatenate([result.arm, finger_rows], axis=1)
        by_phase[side] = _rows_by_phase(rows)
        counts = [body.hand(shape, side, curl).clamped for shape, curl in shapes]
        clamped += int(result.clamped.sum()) + sum(counts[n] for n in which)
    # per phase, the poses (M, J, 4) of all hands and where the wrists are
    phase_poses: list[np.ndarray] = []
    wrists: list[np.ndarray] = []
    settling: list[tuple[np.ndarray, np.ndarray]] = []
    last_row = {side: -1 for side in sides}
    for p, phase in enumerate(plan.phases):
        count = phase_keys(phase) if phase.kind == "move" else 1
        poses = np.empty((count, len(joints), 4))
        poses[:] = rest
        wrist_here = np.zeros((count, len(sides), 3))
        settle_joints = np.zeros(len(joints), bool)
        settle_sides = np.zeros(len(sides), bool)
        column = 0
        for s_index, side in enumerate(sides):
            width = side_poses[side].shape[1]
            picked = by_phase[side].get(p, [])
            if picked and phase.kind == "move":
                hand = phase.hand(side)
                if hand is not None and hand.stroke is None:
                    settle_joints[column:column + width] = True
                    settle_sides[s_index] = True
            if not picked and last_row[side] >= 0:  # the hand keeps its last pose
                picked = [last_row[side]]
            if picked:
                if len(picked) == count and picked[-1] - picked[0] == count - 1:
                    take = slice(picked[0], picked[-1] + 1)  # a run of rows (most are)
                elif len(picked) == count:
                    take = picked
                else:
                    take = [picked[min(k * len(picked) // count, len(picked) - 1)]
                            for k in range(count)]
                poses[:, column:column + width] = side_poses[side][take]
                wrist_here[:, s_index] = solved[(index, side)].wrist[take]
                last_row[side] = picked[-1]
            column += width
        phase_poses.append(poses)
        wrists.append(wrist_here)
        settling.append((settle_joints, settle_sides))

    rest_wrists = np.array([body.skeleton[("r_" if s == "right" else "l_") + "wrist"].center
                            for s in sides]).reshape(len(sides), 3)
    return Posed(tuple(joints), between, rest, phase_poses, wrists, rest_wrists, clamped,
                 settling)


def _timed(plan: Plan, posed: Posed, ways: Ways, options: MotionOptions, hurry: float = 1.0
           ) -> Laid:
    """The sign's poses in time.  A sign planned longer than ``timing.MAX_SIGN_S`` (many
    repetitions, say) is timed once more, ``hurry`` times faster (joint speeds still bound
    it), unless its dynamics mark it slow."""
    fps = options.fps
    speed = plan.speed * options.speed * hurry
    joints, between, rest = posed.joints, posed.between, posed.rest
    times: list[int] = [0]  # in frames
    first_inner = 0
    keys: list[np.ndarray] = [rest]
    eased: list[bool] = []  # per interval between keys: is it a transition
    segments: list[dict] = []
    frame = 0
    phase_spans = []
    for p, phase in enumerate(plan.phases):
        poses = posed.phase_poses[p]
        if phase.kind == "hold":
            approach = _transition_frames(ways.into[p], speed, fps, from_rest=p == 0)
            before = frame
            frame = _ease_into(keys, times, eased, frame, poses[0], approach)
            if p == 0:
                first_inner = len(keys) - 1
            if p == 0 or frame > before:
                segments.append(_segment(before, frame, "transition"))
            hold = timing.frames(timing.hold_s(speed, plan.tense, p == len(plan.phases) - 1)
                                 * phase.weight, fps)
            keys.append(poses[0])
            times.append(frame + hold)
            eased.append(False)
            phase_spans.append((frame, frame + hold))
            segments.append(_segment(frame, frame + hold, "hold", phase))
            frame += hold
        else:
            joints_set = posed.settling[p][0]
            if joints_set.any():  # hands without a stroke of their own reach their place first
                lead = _settled(keys[-1], poses[0], joints_set)
                approach = _transition_frames(ways.into[p], speed, fps, from_rest=p == 0)
                before = frame
                frame = _ease_into(keys, times, eased, frame, lead, approach)
                if p == 0 or frame > before:
                    segments.append(_segment(before, frame, "transition"))
            at = _stroke_frames(ways.strokes[p], ways.steps[p], phase.weight, speed, fps)
            start = frame
            if p == 0:
                first_inner = len(keys)
            for k in range(len(poses)):
                keys.append(poses[k])
                times.append(start + int(at[k]))
                eased.append(False)
            frame = start + int(at[-1])
            phase_spans.append((start, frame))
            segments.append(_segment(start, frame, "move", phase))
    if phase_spans:  # too short a sign (a touch, say) holds its last pose longer
        short = timing.frames(timing.MIN_SIGN_S / speed, fps) - (frame - phase_spans[0][0])
        if short > 0:
            keys.append(keys[-1])
            times.append(frame + short)
            eased.append(False)
            frame += short
            segments[-1]["f1"] = frame
            phase_spans[-1] = (phase_spans[-1][0], frame)
    inner = (frame - phase_spans[0][0]) / fps if phase_spans else 0.0
    if hurry < 4.0 and plan.speed >= 1.0 and inner > timing.MAX_SIGN_S / options.speed:
        # a second or third try: the joint-speed bound may keep part of the time
        return _timed(plan, posed, ways, options,
                      hurry=hurry * min(2.0, inner * options.speed / timing.MAX_SIGN_S * 1.1))
    inner_last = len(keys) - 1
    back = _transition_frames(ways.back, speed, fps, from_rest=True)
    end_start = frame
    frame = _ease_into(keys, times, eased, frame, rest, back)
    segments.append(_segment(end_start, frame, "transition"))

    return Laid(plan, joints, between, np.stack(keys), np.asarray(times, float),
                 np.array(eased, bool), first_inner, inner_last, tuple(phase_spans), frame,
                 tuple(segments), posed.clamped, speed)


class Laid(NamedTuple):
    """A sign laid out in time, before the keys between its poses are filled in: ``keys``
    (K, J, 4) at ``frames`` (K,), which intervals are transitions (``eased``, K - 1)."""

    plan: Plan
    joints: tuple[str, ...]
    between: PoseInterpolator
    keys: np.ndarray
    frames: np.ndarray
    eased: np.ndarray
    first_inner: int
    inner_last: int
    phase_spans: tuple[tuple[int, int], ...]
    end: int
    segments: tuple[dict, ...]
    clamped: int
    speed: float


def _rows_by_phase(rows: list[Sample]) -> dict[int, list[int]]:
    grouped: dict[int, list[int]] = {}
    for i, row in enumerate(rows):
        grouped.setdefault(row.phase, []).append(i)
    return grouped


def _segment(f0: int, f1: int, kind: str, phase=None) -> dict:
    segment: dict = {"f0": f0, "f1": f1, "kind": kind,
                     "symbols": list(phase.symbols) if phase is not None else []}
    if phase is not None:
        segment["hands"] = {side: list(h.symbols) for side, h in phase.hands if h.symbols}
        contacts = {side: h.key.site for side, h in phase.hands
                    if h.key.contact is not None and h.stroke is None}
        if contacts:
            segment["contacts"] = contacts
    return segment


def _settled(last: np.ndarray, placed: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """The pose a move phase starts from: the last pose, with the hands the phase places
    without a stroke of their own (``joints``) already where it places them.  A hand written
    in a step where only the other hand moves is shown there while it moves, not carried
    there by the other hand's stroke (the conformance judge reads such a hand at the move's
    start: FORECASTER, CAROSEL, ROOFER)."""
    return np.where(joints[:, None], placed, last)


class Ways(NamedTuple):
    """What timing a sign needs of its poses, whatever its speed (a sign timed again faster
    measures nothing again): per phase the transition into it (:func:`_way`; for a move
    phase, of the hands it places without a stroke of their own; None where none is timed),
    and for a move phase its strokes' (length, turn, passes) and the largest joint turn of
    each step along its keys (degrees, one per key; none for a hold); the transition back to
    rest."""

    into: list[tuple[float, float] | None]
    strokes: list[list[tuple[float, float, int]]]
    steps: list[np.ndarray]
    back: tuple[float, float] | None


def _ways(plan: Plan, posed: Posed) -> Ways:
    """The :class:`Ways` of a sign's poses, key after key as :func:`_timed` lays them (a
    transition too small to time adds no key)."""
    into: list[tuple[float, float] | None] = []
    strokes: list[list[tuple[float, float, int]]] = []
    steps: list[np.ndarray] = []
    last, last_wrists = posed.rest, posed.rest_wrists
    for p, phase in enumerate(plan.phases):
        poses, wrist_here = posed.phase_poses[p], posed.wrists[p]
        if phase.kind == "hold":
            into.append(_way(last, poses[0], last_wrists, wrist_here[0]))
            strokes.append([])
            steps.append(np.zeros(0))
            last = poses[0]
        else:
            joints_set, sides_set = posed.settling[p]
            way = None
            if joints_set.any():  # hands without a stroke of their own reach their place first
                lead = _settled(last, poses[0], joints_set)
                lead_wrists = np.where(sides_set[:, None], wrist_here[0], last_wrists)
                way = _way(last, lead, last_wrists, lead_wrists)
                if way is not None:
                    last = lead
            into.append(way)
            strokes.append([_stroke_measure(h.stroke) for _, h in phase.hands
                            if h.stroke is not None])
            steps.append(_steps(last, poses))
            last = poses[-1]
        last_wrists = wrist_here[-1]
    return Ways(into, strokes, steps, _way(last, posed.rest, last_wrists, posed.rest_wrists))


def transition_frames(a: np.ndarray, b: np.ndarray, wrists_a: np.ndarray,
                       wrists_b: np.ndarray, speed: float, fps: float, *, from_rest: bool
                       ) -> int:
    """Frames a transition from pose ``a`` to ``b`` (wrists from ``wrists_a`` to ``wrists_b``)
    takes (0 where it is too small to time)."""
    return _transition_frames(_way(a, b, wrists_a, wrists_b), speed, fps, from_rest=from_rest)


def _way(a: np.ndarray, b: np.ndarray, wrists_a: np.ndarray, wrists_b: np.ndarray
         ) -> tuple[float, float] | None:
    """How far a transition goes: its largest joint turn (degrees) and hand travel (metres);
    None where there is no joint or both are too small to time."""
    if not len(a):
        return None
    degrees = float(np.degrees(angles_between(a, b)).max())
    # the longest travel: sqrt of the largest square (sqrt keeps the order, to the bit)
    travel = wrists_a - wrists_b
    hand = float(np.sqrt(np.add.reduce(travel * travel, axis=-1).max())) if len(wrists_a) \
        else 0.0
    if degrees < 0.05 and hand < 1e-4:
        return None
    return degrees, hand


def _transition_frames(way: tuple[float, float] | None, speed: float, fps: float, *,
                       from_rest: bool) -> int:
    if way is None:
        return 0
    return timing.frames(timing.transition_s(*way, speed, from_rest=from_rest), fps,
                         minimum=len(timing.EASE_FRACTIONS) + 1)


def _ease_into(keys: list, times: list, eased: list, frame: int, target: np.ndarray,
               duration: int) -> int:
    """A transition from the last pose to ``target`` over ``duration`` frames (its eased
    keys come with the densifying, :meth:`PoseInterpolator.densify`); returns the frame where
    ``target`` is reached."""
    if duration == 0:
        return frame
    keys.append(target)
    times.append(frame + duration)
    eased.append(True)
    return frame + duration


def _stroke_measure(stroke) -> tuple[float, float, int]:
    """A stroke's path length, turn (its turn or its fingers' curl, the larger, in degrees)
    and passes."""
    turn = float(np.abs(np.diff(stroke.turn)).sum()) if stroke.turn else 0.0
    curl = float(np.abs(np.diff(stroke.fingers)).sum()) if stroke.fingers else 0.0
    return stroke.length, max(turn, curl), stroke.repetition


def _steps(previous: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """The largest joint turn (degrees) of each step from one key to the next, from
    ``previous`` through ``poses`` (one per pose; zeros where there is no joint)."""
    if not len(previous):
        return np.zeros(len(poses))
    chain = np.concatenate([previous[None], poses], axis=0)
    return np.degrees(angles_between(chain[:-1], chain[1:])).max(axis=-1)


def _stroke_frames(strokes: list[tuple[float, float, int]], steps: np.ndarray, weight: float,
                   speed: float, fps: float) -> np.ndarray:
    """Frames from a move phase's start to each of its keys (one per step of ``steps``,
    :func:`_steps`): its slowest stroke's time (:func:`_stroke_measure`) spread evenly over
    the keys, each step at least as long as no joint turns faster than
    ``timing.PEAK_DEGREES_S`` over it, and a frame.  Only a step that turns far (a hand
    changing shape within the stroke, say) is slowed, not the whole movement: bounding every
    step by the largest made such strokes two or three times as long as their paths ask."""
    seconds = 0.0
    for length, turn, passes in strokes:
        seconds = max(seconds, timing.stroke_s(length, turn, passes, speed))
    count = len(steps)
    each = np.maximum(np.maximum(seconds * weight / count, steps / timing.PEAK_DEGREES_S),
                      1.0 / fps)
    if (each == each[0]).all():   # evenly spread, as exactly as frames allow
        duration = timing.frames(float(each[0] * count), fps, minimum=count)
        return np.array([round(duration * (k + 1) / count) for k in range(count)])
    ends = np.cumsum(each)
    duration = timing.frames(float(ends[-1]), fps, minimum=count)
    return np.round(duration * ends / ends[-1]).astype(int)
