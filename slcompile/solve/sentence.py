"""Sentences: the signs of a text played one after the other as one clip, ``sentence``.

Each sign's start is reached from the previous sign's end by a transition of its own, timed
like every transition (by the distance the hands travel and the angle the joints turn, eased
by the minimum-jerk profile): co-articulation by motion, with no return to rest between signs.
A transition that would take a hand through the torso goes round it by via poses, as the
transitions within a sign do.  Punctuation adds its pause.  Face tracks keep their timing relative to their sign.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from slcompile.body.limits import apply_limits
from slcompile.body.skeleton import Skeleton
from slcompile.ir.pose import Clip, JointKeys
from slcompile.solve import timing
from slcompile.solve.arms import ARM_JOINTS
from slcompile.solve.body import BodyModel
from slcompile.solve.clearance import TorsoClearance
from slcompile.solve.kinematics import forward_kinematics
from slcompile.solve.motion import (CLEARANCE_ROUNDS, MotionOptions, SolvedSign, frames_to_add,
                                    keyed_groups, merge_shared, stretched)
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.quaternions import angles_between

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _full(sign: SolvedSign, joints: Sequence[str]) -> np.ndarray:
    """The sign's keys (K, J, 4) over ``joints`` (identity where the sign leaves one at rest)."""
    out = np.tile(IDENTITY, (len(sign.times), len(joints), 1))
    where = {j: i for i, j in enumerate(joints)}
    for row, joint in enumerate(sign.joints):
        out[:, where[joint]] = sign.rotations[row]
    return out


def _wrists(body: BodyModel, joints: Sequence[str], poses: np.ndarray) -> np.ndarray:
    """Where the wrists are (P, 2, 3) in poses (P, J, 4), all posed at once."""
    rotations = {j: poses[:, i] for i, j in enumerate(joints)}
    fk = forward_kinematics(body.skeleton, rotations, joints=["r_wrist", "l_wrist"])
    at = [np.broadcast_to(fk.positions[w], (len(poses), 3)) for w in ("r_wrist", "l_wrist")]
    return np.stack(at, axis=1)


def sentence_clip(name: str, signs: Sequence[SolvedSign], pauses: Sequence[float],
                  body: BodyModel, options: MotionOptions) -> Clip:
    """One clip of ``signs`` in order; ``pauses[i]`` seconds of stillness before sign i."""
    fps = options.fps
    moving = set(j for s in signs for j in s.joints)
    names = set(moving)
    for prefix in ("r_", "l_"):  # the whole arm of a side that moves, for the torso's check
        if any(prefix + j in names for j in ARM_JOINTS):
            names |= {prefix + j for j in ARM_JOINTS}
    joints = tuple(j for j in body.skeleton.names if j in names)
    between = PoseInterpolator(body.skeleton, joints)
    keys: list[np.ndarray] = []
    frames: list[int] = []
    segments: list[dict] = []
    described = []
    shifts: list[tuple[float, SolvedSign]] = []
    full = [_full(sign, joints) for sign in signs]
    spans = [(sign.inner[0] if number else 0, sign.inner[1]) for number, sign in
             enumerate(signs)]
    spans[-1] = (spans[-1][0], len(signs[-1].times) - 1)
    # every transition goes from one sign's last key to the next one's first: how far the
    # wrists travel in each, all worked out at once
    # (and where one would take a hand through the torso, it goes round by via poses)
    ways: list[list[np.ndarray]] = [[]]   # per sign, the poses its transition passes
    legs: list[list[float]] = [[]]        # and how far the wrists travel on each leg
    if len(signs) > 1:
        ends = np.array([full[n][spans[n][1]] for n in range(len(signs) - 1)])
        starts = np.array([full[n][spans[n][0]] for n in range(1, len(signs))])
        meeting = np.concatenate([ends, starts])
        between.remember(meeting)
        paths = _round_the_torso(body, joints, between, ends, starts)
        vias = [pose for path in paths for pose in path[1:-1]]
        wrists = _wrists(body, joints, np.concatenate([meeting, vias]) if vias else meeting)
        count, via_at = len(ends), 2 * len(ends)
        for n, path in enumerate(paths):
            at = [n, *range(via_at, via_at + len(path) - 2), count + n]
            via_at += len(path) - 2
            ways.append(path[1:-1])
            legs.append([float(np.linalg.norm(wrists[a] - wrists[b], axis=-1).max(axis=-1))
                         for a, b in zip(at, at[1:])])
    passing = _transitions(between, full, spans, ways, legs, options, fps)
    for number, sign in enumerate(signs):
        own = full[number]
        own_frames = sign.times * fps  # whole frames, and the keys densified between them
        first, last = spans[number]
        if number:
            gap = timing.frames(pauses[number], fps, minimum=0) if pauses[number] else 0
            if gap:
                keys.append(keys[-1])
                frames.append(frames[-1] + gap)
            start = frames[-1]
            inner, inner_frames, duration = passing[number - 1]
            keys.extend(inner)
            frames.extend((start + inner_frames).tolist())
            at = start + duration
            segments.append({"t0": start / fps, "t1": at / fps,
                             "kind": "transition", "symbols": [], "sign": None})
            offset = at - own_frames[first]
        else:
            offset = 0
        for k in range(first, last + 1):
            keys.append(own[k])
            frames.append(own_frames[k] + offset)
        t_first = own_frames[sign.inner[0]] + offset
        t_last = own_frames[sign.inner[1]] + offset
        for segment in sign.segments:
            inside = segment["kind"] != "transition" or (
                segment["t0"] * fps >= own_frames[first] - 1e-6
                and segment["t1"] * fps <= own_frames[last] + 1e-6
                and (number == 0 or segment["t0"] > 0))
            if not inside:
                continue
            moved = dict(segment)
            moved["t0"] = (round(segment["t0"] * fps) + offset) / fps
            moved["t1"] = (round(segment["t1"] * fps) + offset) / fps
            moved["sign"] = number
            segments.append(moved)
        described.append({"name": sign.plan.name, "source": sign.plan.source,
                          "t0": t_first / fps, "t1": t_last / fps})
        shifts.append((offset / fps, sign))
    segments.sort(key=lambda s: (s["t0"], s["t1"]))
    for segment in segments:
        if segment["sign"] is None:
            del segment["sign"]
    times = np.asarray(frames, float) / fps
    tracks = []
    face, face_clamped = _face(shifts, times[-1], fps, body.skeleton)
    face = tuple(face)
    if joints:
        rotations = np.stack(keys, axis=1)
        # an arm joint no sign moves is keyed only where a via round the torso turns it
        used = np.array([j in moving for j in joints]) | np.any(
            np.abs(rotations - IDENTITY) > 0.0, axis=(1, 2))
        joints = tuple(j for j, u in zip(joints, used) if u)
        times, rotations, face, merge_clamped, _ = merge_shared(joints, times, rotations[used],
                                                                face, body.skeleton)
        tracks.extend(keyed_groups(joints, times, rotations))
    else:
        merge_clamped = 0
    tracks.extend(face)
    clamped = sum(s.clamped for s in signs) + face_clamped + merge_clamped
    extras = {"source": " ".join(s.plan.source for s in signs), "signs": described,
              "segments": segments, "clamped": clamped}
    return Clip(name, tuple(tracks), extras)


def _transitions(between: PoseInterpolator, full: list[np.ndarray], spans: list,
                 ways: list[list[np.ndarray]], legs: list[list[float]],
                 options: MotionOptions, fps: float) -> list[tuple[list, np.ndarray, float]]:
    """Per transition (into sign 1, 2...), the keys it passes between the two signs' keys
    (its via poses among them), their frames from its start, and its frames in all: each leg
    timed by its distance and turn, its keys at minimum-jerk fractions of the way, as many as
    a viewer's slerp between them needs to stay within the limits (all the transitions
    densified in one call, as a sign's own are, near gimbal lock too)."""
    least = len(timing.EASE_FRACTIONS) + 1
    poses, times, eased, cut, firsts = [], [], [], [], []
    at = 0.0
    for number in range(1, len(full)):
        path = [full[number - 1][spans[number - 1][1]], *ways[number],
                full[number][spans[number][0]]]
        if number > 1:  # from the transition before: no keys in between
            at += 1.0
            eased.append(False)
            cut.append(True)
        firsts.append(len(poses))
        poses.extend(path)
        times.append(at)
        for leg, (base, target) in enumerate(zip(path, path[1:])):
            degrees = float(np.degrees(angles_between(base, target)).max()) \
                if between.joints else 0.0
            at += timing.frames(timing.transition_s(degrees, legs[number][leg], options.speed),
                                fps, minimum=least)
            times.append(at)
            eased.append(True)
            cut.append(False)
    if not firsts:
        return []
    times, eased, cut = np.array(times), np.array(eased), np.array(cut)
    if between.joints:
        dense, dense_times, where = between.densify(np.stack(poses), times, eased,
                                                    least=least, cut=cut)
        # a leg whose densified way turns a joint faster than the peak speed is made longer
        # (its keys spread over the longer time), as a sign's own intervals are
        dense_times = stretched(dense_times, where,
                                frames_to_add(dense, where, times, eased, cut, fps))
        times = dense_times[where]
    else:
        dense, dense_times, where = np.stack(poses), times, np.arange(len(poses))
    done = []
    for n, first in enumerate(firsts):
        last = (firsts[n + 1] if n + 1 < len(firsts) else len(poses)) - 1
        begin, end = where[first], where[last]
        done.append((list(dense[begin + 1:end]), dense_times[begin + 1:end] - times[first],
                     float(times[last] - times[first])))
    return done


def _round_the_torso(body: BodyModel, joints: tuple[str, ...], between: PoseInterpolator,
                     ends: np.ndarray, starts: np.ndarray) -> list[list[np.ndarray]]:
    """Per transition, the poses of its way from ``ends[n]`` to ``starts[n]``: those two, with
    via poses between where the way would take a hand through the torso
    (:meth:`TorsoClearance.vias`, as within a sign: up to ``CLEARANCE_ROUNDS`` rounds, each
    checking the ways to and from the vias of the one before)."""
    paths = [[end, start] for end, start in zip(ends, starts)]
    if not joints:
        return paths
    clearance = body.memo(("clearance", joints), lambda: TorsoClearance(body.skeleton, joints))
    pending = list(range(len(paths)))
    for _ in range(CLEARANCE_ROUNDS):
        if not pending:
            break
        # every leg of a way is a transition
        found = clearance.vias_of_runs([(np.stack(paths[n]), np.ones(len(paths[n]) - 1, bool))
                                        for n in pending], between)
        for n, vias in zip(pending, found):
            for via in reversed(vias):  # from the last: indices stay valid
                paths[n].insert(via.interval + 1, via.pose)
        pending = [n for n, vias in zip(pending, found) if vias]
    return paths


def _face(shifts: list[tuple[float, SolvedSign]], end: float, fps: float, skeleton: Skeleton
          ) -> tuple[list[JointKeys], int]:
    """Each sign's face keys moved to where the sign plays; overlapping keys of neighbouring
    signs add up as offsets from rest (translations) or as turns (rotations), which go
    through the limits (each sign's turn was within them, their sum need not be); and how many
    rotations the limits changed."""
    by_path: dict[str, dict[str, list[tuple[np.ndarray, np.ndarray]]]] = {}
    for shift, sign in shifts:
        for track in sign.face:
            for row, joint in enumerate(track.joints):
                by_path.setdefault(track.path, {}).setdefault(joint, []).append(
                    (np.round((track.times_s + shift) * fps) / fps, track.values[row]))
    tracks, clamped = [], 0
    for path, joints in by_path.items():
        names = tuple(sorted(joints))
        grid = np.unique(np.concatenate([[0.0, end]] + [t for parts in joints.values()
                                                         for t, _ in parts]))
        grid = grid[(grid >= 0) & (grid <= end + 1e-9)]
        totals = {}
        for joint in names:
            parts = joints[joint]
            rest = parts[0][1][0]
            total = np.tile(rest, (len(grid), 1))
            for t, v in parts:
                sampled = np.stack([np.interp(grid, t, v[:, c], left=rest[c], right=rest[c])
                                    for c in range(v.shape[1])], axis=-1)
                total = total + (sampled - rest)
            totals[joint] = total
        if path == "rotation":  # every joint's turns through the limits in one call
            totals, report = apply_limits(
                {joint: total / np.linalg.norm(total, axis=-1, keepdims=True)
                 for joint, total in totals.items()}, skeleton)
            clamped += report.count
        tracks.append(JointKeys(names, grid, np.stack([totals[j] for j in names]), path=path))
    return tracks, clamped
