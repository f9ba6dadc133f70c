"""Face, head and torso motion: the plan's :class:`~slcompile.ir.plan.FacePose` objects as
joint rotations and facial-bone translations, keyed on their own times.

A pose starts with its phase: it is reached ``RAMP_S`` after the phase begins (within the
phase's segment, so the symbol's segment shows it), held to the end of the sign and released
with the return to rest, or until a later pose of its articulator replaces it: a neutral one
(like "eyes open") releases it by the middle of its phase, and the face's pose after a
neutral one starts once that phase is over (the face is at rest for all of it); on the face
(``FACE_TURNS``) any other later pose (a pulsing one too) fades it out as it fades in (a
face written in turn is one face, then the next, not their sum).  A pulsing pose (a blink,
a nod) is done its number of times within its phase and released.  Poses held together on
the same joint add up (their Euler angles, their offsets).  Rotations go through the joint
limits like every other rotation.
"""

from __future__ import annotations

import numpy as np

from slcompile.body.limits import apply_limits, quaternion_from_euler
from slcompile.body.skeleton import Skeleton
from slcompile.ir.plan import Plan
from slcompile.ir.pose import JointKeys

RAMP_S = 0.12
FACE_TURNS = frozenset({"brows", "eyes", "cheeks", "mouth", "tongue_jaw"})
"""The articulators whose poses written in turn replace one another (the face itself); head
and torso poses add up as before, until a neutral one (they carry the arms the hands are
placed with)."""


def _weights(plan: Plan, spans: list[tuple[int, int]], end: int, ramp: int
             ) -> list[tuple[object, list[tuple[int, float]]]]:
    """Per face pose, its weight over time as (frame, weight) breakpoints."""
    found = []
    last_end = spans[-1][1] if spans else end
    held = _held(plan, spans, ramp)
    for index, phase in enumerate(plan.phases):
        if index >= len(spans):
            break
        start, stop = spans[index]
        for pose in phase.face:
            if pose.pulses:
                points = [(max(0, start - 1), 0.0)] if start > 0 else [(0, 0.0)]
                width = max(2, (stop - start) // pose.pulses)
                for n in range(pose.pulses):
                    a = start + n * width
                    points += [(a + width // 2, 1.0), (a + width, 0.0)]
            else:
                turns = held[pose.articulator]
                begin, on, _ = next(t for p, t in turns if p == index)
                later = next((t for p, t in turns if p > index and (
                    pose.articulator in FACE_TURNS or t[2] is not None)), None)
                if later is None:
                    points = [(begin, 0.0), (on, 1.0), (max(on, last_end), 1.0), (end, 0.0)]
                elif later[2] is not None:  # a later neutral pose of the articulator ends it
                    off = max(on + 1, later[2])
                    points = [(begin, 0.0), (on, 1.0), (max(on, off - ramp), 1.0), (off, 0.0)]
                else:  # the articulator's next pose replaces it: out as that one comes in
                    points = [(begin, 0.0), (on, 1.0), (max(on, later[0]), 1.0),
                              (max(on + 1, later[1]), 0.0)]
            found.append((pose, _clean(points)))
    return found


def _held(plan: Plan, spans: list[tuple[int, int]], ramp: int
          ) -> dict[str, list[tuple[int, tuple[int, int, int | None]]]]:
    """Per articulator, the phases of its poses in order (a pulsing one too: it replaces the
    pose held before it), each with the frames where it starts to come in and where it is
    full, and for a neutral pose (every offset and angle zero) the frame by which the poses
    before it are released (the middle of its phase; None for any other pose).  A pose comes
    in once the one before is full, and after a neutral one once that one's phase is over."""
    found: dict[str, list[tuple[int, tuple[int, int, int | None]]]] = {}
    for index, phase in enumerate(plan.phases[:len(spans)]):
        start, stop = spans[index]
        for pose in phase.face:
            turns = found.setdefault(pose.articulator, [])
            if turns and turns[-1][0] == index:   # one turn of the articulator per phase
                continue
            begin = max(0, start - ramp)
            if turns and pose.articulator in FACE_TURNS:
                # not before the pose before is full; after a neutral one, once its phase ends
                begin = max(begin, turns[-1][1][1])
                if turns[-1][1][2] is not None:
                    begin = max(begin, spans[turns[-1][0]][1])
            values = [v for _, xyz in pose.joints + pose.bones for v in xyz]
            neutral = start + (stop - start) // 2 if (
                values and not any(values) and not pose.pulses) else None
            turns.append((index, (begin, max(begin, min(start + ramp, max(start, stop - 1))),
                                  neutral)))
    return found


def _clean(points: list[tuple[int, float]]) -> list[tuple[int, float]]:
    """Breakpoints with strictly increasing frames (a later point at the same frame wins)."""
    out: list[tuple[int, float]] = []
    for frame, weight in sorted(points, key=lambda p: p[0]):
        if out and out[-1][0] == frame:
            out[-1] = (frame, weight)
        else:
            out.append((frame, weight))
    return out


def face_tracks(plan: Plan, spans: list[tuple[int, int]], end: int, fps: float,
                skeleton: Skeleton) -> tuple[tuple[JointKeys, ...], int]:
    """Rotation and translation keys of the face, head and torso, and how many rotations the
    limits changed."""
    if not any(phase.face for phase in plan.phases):  # most signs
        return (), 0
    poses = _weights(plan, spans, end, max(1, round(RAMP_S * fps)))
    if not poses:
        return (), 0
    frames = sorted({0, end, *(f for _, points in poses for f, _ in points)})
    frames = [f for f in frames if f <= end]
    grid = np.asarray(frames, float)
    weight = {id(pose): np.interp(grid, [f for f, _ in pts], [w for _, w in pts])
              for pose, pts in poses}
    angles: dict[str, np.ndarray] = {}
    offsets: dict[str, np.ndarray] = {}
    for pose, _ in poses:
        w = weight[id(pose)][:, None]
        for joint, xyz in pose.joints:
            if joint in skeleton:
                angles[joint] = angles.get(joint, 0.0) + w * np.asarray(xyz, float)
        for bone, offset in pose.bones:
            if bone in skeleton:
                offsets[bone] = offsets.get(bone, 0.0) + w * np.asarray(offset, float)
    tracks: list[JointKeys] = []
    clamped = 0
    times = grid / fps
    moving_angles = {j: a for j, a in angles.items() if np.any(np.abs(a) > 1e-9)}
    if moving_angles:
        names = tuple(j for j in skeleton.names if j in moving_angles)
        wanted = {}
        for joint in names:
            limits = skeleton.limits_of(joint)
            order = limits.order if limits is not None else "xyz"
            by_axis = dict(zip("xyz", moving_angles[joint].T))
            wanted[joint] = quaternion_from_euler(
                np.radians(np.stack([by_axis[a] for a in order], axis=-1)), order)
        limited, report = apply_limits(wanted, skeleton)
        clamped += report.count
        tracks.append(JointKeys(names, times, np.stack([limited[j] for j in names])))
    moving_offsets = {b: o for b, o in offsets.items() if np.any(np.abs(o) > 1e-9)}
    if moving_offsets:
        names = tuple(b for b in skeleton.names if b in moving_offsets)
        values = np.stack([np.asarray(skeleton.offset(b), float) + moving_offsets[b]
                           for b in names])
        tracks.append(JointKeys(names, times, values, path="translation"))
    return tuple(tracks), clamped
