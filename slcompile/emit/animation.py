"""One clip as a glTF animation: its samplers, channels and the arrays they read.

Owns how a :class:`~slcompile.ir.pose.Clip` is written (the contract's rules): a sampler and
a channel per joint, channels in skeleton order (translation before rotation), identical time
arrays shared, rotations as unit (x, y, z, w) with each key in the hemisphere of the one
before, the clip's ``extras`` thawed into JSON with sorted keys.  The arrays go through an
``add`` callable (the writer's: it stores them and returns accessor indices) and, for the
values of many joints at once, its ``add_each``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Callable

import numpy as np

from slcompile.ir.pose import Clip, ClipError, JointKeys, TranslationTrack

INPUT_VIEW = "animation-input"
OUTPUT_VIEW = "animation-output"
_PATH_ORDER = {"translation": 0, "rotation": 1}

Add = Callable[..., int]
"""``add(values, accessor_type=..., view=..., bounds=False) -> accessor index``."""
AddEach = Callable[..., list[int]]
"""``add_each(values, accessor_type=..., view=...) -> an accessor index per row of values``
(J, K, ...), as ``add`` of each row would give (without bounds)."""


def animation_of(clip: Clip, index: Mapping[str, int], add: Add, add_each: AddEach) -> dict:
    """The glTF animation object of ``clip`` over nodes ``index`` (joint name -> node)."""
    channels_of = []  # (node, path order, path, times accessor, output accessor, interpolation)
    for track in clip.tracks:
        joints = track.joints if isinstance(track, JointKeys) else (track.joint,)
        unknown = sorted(set(joints) - set(index))
        if unknown:
            raise ClipError(f"clip {clip.name!r}: the skeleton has no joint(s) {unknown}")
        times = add(_times_f32(clip, track), accessor_type="SCALAR", view=INPUT_VIEW,
                    bounds=True)
        if isinstance(track, JointKeys):
            outputs = _outputs(track.path, track.values, add_each)
        elif isinstance(track, TranslationTrack):
            outputs = _outputs("translation", np.array(track.translations_m)[None], add_each)
        else:
            outputs = _outputs("rotation", np.array(track.rotations_wxyz)[None], add_each)
        for joint, output in zip(joints, outputs):
            channels_of.append((index[joint], _PATH_ORDER[track.path], track.path, times,
                                output, track.interpolation))
    channels_of.sort(key=lambda c: c[:2])
    samplers = [{"input": c[3], "output": c[4], "interpolation": c[5]} for c in channels_of]
    channels = [{"sampler": i, "target": {"node": c[0], "path": c[2]}}
                for i, c in enumerate(channels_of)]
    return {"name": clip.name, "samplers": samplers, "channels": channels,
            "extras": thaw(clip.extras)}


def _times_f32(clip: Clip, track) -> np.ndarray:
    times = np.array(track.times_s, dtype=np.float32)
    if np.any(np.diff(times) <= 0):
        where = ", ".join(track.joints) if isinstance(track, JointKeys) else track.joint
        raise ClipError(f"clip {clip.name!r}: {track.path} keys of {where!r} are closer "
                        "than float32 can keep apart")
    return times


def _outputs(path: str, values: np.ndarray, add_each: AddEach) -> list[int]:
    """One output accessor per joint of ``values`` (J, K, 3 or 4): translations as they are,
    rotations (w, x, y, z) as unit (x, y, z, w), each key in the hemisphere of the one before
    (the same rotations)."""
    if path == "translation":
        return add_each(values, accessor_type="VEC3", view=OUTPUT_VIEW)
    q = values / np.linalg.norm(values, axis=-1, keepdims=True)
    flips = np.concatenate([np.zeros((len(q), 1), bool),
                            np.sum(q[:, 1:] * q[:, :-1], axis=-1) < 0], axis=1)
    q = q * np.where(np.logical_xor.accumulate(flips, axis=1), -1.0, 1.0)[..., None]
    q_xyzw = np.ascontiguousarray(q[..., [1, 2, 3, 0]], dtype="<f4")  # as stored, at once
    return add_each(q_xyzw, accessor_type="VEC4", view=OUTPUT_VIEW)


def thaw(value: Any) -> Any:
    """Frozen JSON data (see :func:`slcompile.ir.pose.freeze_json`) as dicts with sorted keys
    and lists."""
    if isinstance(value, (str, int, float)) or value is None:  # most values: leaves
        return value
    if isinstance(value, tuple):
        return [thaw(v) for v in value]
    if isinstance(value, Mapping):
        return {key: thaw(value[key]) for key in sorted(value)}
    return value
