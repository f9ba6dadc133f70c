"""One clip as a glTF animation: its samplers, channels and the arrays they read.

Owns how a :class:`~slcompile.ir.pose.Clip` is written (the contract's rules): a sampler and
a channel per joint, channels in skeleton order (translation before rotation), identical time
arrays shared, rotations as unit (x, y, z, w) with each key in the hemisphere of the one
before, the clip's ``extras`` as JSON with sorted keys.  The arrays of all the clip's
tracks are converted together (a clip has a few dozen small arrays: numpy calls per array
would cost more than the work) and go, one accessor's bytes at a time, through a ``stage``
callable (the writer's: it stores them and returns accessor indices).  The result, an
:class:`Animation`, becomes a JSON object (:meth:`Animation.as_json`) or straight its text
(:meth:`Animation.json_text`, for a file spooled to disk).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Callable, Iterator, NamedTuple, Optional

import numpy as np

from slcompile import native
from slcompile.ir.pose import Clip, ClipError, JointKeys, TranslationTrack

INPUT_VIEW = "animation-input"
OUTPUT_VIEW = "animation-output"
_PATH_ORDER = {"translation": 0, "rotation": 1}
_ACCESSOR_TYPE = {"translation": "VEC3", "rotation": "VEC4"}
_FLOAT_BYTES = 4

Bounds = Optional[tuple[list[float], list[float]]]
Stage = Callable[[bytes, int, str, str, Bounds], int]
"""``stage(data, count, accessor_type, view, bounds) -> accessor index``: ``data`` is the
accessor's float32 little-endian bytes (``count`` elements), ``bounds`` its ``min`` and
``max`` (or None for none)."""


class _Keys(NamedTuple):
    """A track's keys as arrays: ``values[j, k]`` holds for ``joints[j]`` at ``times[k]``."""

    path: str
    joints: tuple[str, ...]
    times: np.ndarray
    values: np.ndarray


class Channel(NamedTuple):
    """A channel and its sampler: ``node``'s ``path`` keyed at the times of accessor
    ``input`` to the values of accessor ``output``."""

    node: int
    path: str
    input: int
    output: int
    interpolation: str


class Animation(NamedTuple):
    """A glTF animation: its channels in the order written, each with its own sampler, and
    the clip's (frozen) ``extras``."""

    name: str
    channels: tuple[Channel, ...]
    extras: Mapping[str, Any]

    def as_json(self) -> dict:
        """The glTF animation object."""
        return {"name": self.name,
                "samplers": [{"input": c.input, "output": c.output,
                              "interpolation": c.interpolation} for c in self.channels],
                "channels": [{"sampler": i, "target": {"node": c.node, "path": c.path}}
                             for i, c in enumerate(self.channels)],
                "extras": thaw(self.extras)}

    def json_text(self, text_of: Callable[[Any], str]) -> str:
        """``text_of(self.as_json())`` (``text_of`` being the writer's JSON form: compact,
        sorted keys), with the samplers and channels written directly: a dictionary has
        hundreds of thousands of them, and this is several times faster than the json module.
        Paths and interpolations are from fixed sets of plain words (no escaping)."""
        channels = ",".join([_CHANNEL_TEXT % (i, c.node, c.path)
                             for i, c in enumerate(self.channels)])
        samplers = ",".join([_SAMPLER_TEXT % (c.input, c.interpolation, c.output)
                             for c in self.channels])
        return (f'{{"channels":[{channels}],"extras":{text_of(self.extras)},'
                f'"name":{text_of(self.name)},"samplers":[{samplers}]}}')


_CHANNEL_TEXT = '{"sampler":%d,"target":{"node":%d,"path":"%s"}}'
_SAMPLER_TEXT = '{"input":%d,"interpolation":"%s","output":%d}'


def animation_of(clip: Clip, index: Mapping[str, int], stage: Stage) -> Animation:
    """The glTF animation of ``clip`` over nodes ``index`` (joint name -> node)."""
    tracks = [_keys(track) for track in clip.tracks]
    for keys in tracks:
        unknown = sorted(set(keys.joints) - index.keys())
        if unknown:
            raise ClipError(f"clip {clip.name!r}: the skeleton has no joint(s) {unknown}")
    times = _times_f32(clip, tracks)
    rows = {path: _rows(_stored(path, [k.values for k in tracks if k.path == path]),
                        [k for k in tracks if k.path == path])
            for path in _PATH_ORDER}
    channels = []
    for track, keys, (data, first, last) in zip(clip.tracks, tracks, times):
        count = len(keys.times)
        times_accessor = stage(data, count, "SCALAR", INPUT_VIEW, ([first], [last]))
        for joint in keys.joints:
            output = stage(next(rows[keys.path]), count, _ACCESSOR_TYPE[keys.path],
                           OUTPUT_VIEW, None)
            channels.append(Channel(index[joint], keys.path, times_accessor, output,
                                    track.interpolation))
    channels.sort(key=lambda c: (c.node, _PATH_ORDER[c.path]))
    return Animation(clip.name, tuple(channels), clip.extras)


def _keys(track) -> _Keys:
    if isinstance(track, JointKeys):
        return _Keys(track.path, track.joints, track.times_s, track.values)
    values = track.translations_m if isinstance(track, TranslationTrack) \
        else track.rotations_wxyz
    return _Keys(track.path, (track.joint,), np.array(track.times_s), np.array(values)[None])


def _times_f32(clip: Clip, tracks: list[_Keys]) -> list[tuple[bytes, float, float]]:
    """Each track's times as stored (float32 bytes) with their min and max: the first and
    the last, once it is checked that float32 keeps them strictly increasing."""
    flat = np.concatenate([keys.times for keys in tracks]).astype("<f4")
    ends = np.cumsum([len(keys.times) for keys in tracks])
    starts = np.concatenate([[0], ends[:-1]])
    closer = np.diff(flat) <= 0
    closer[ends[:-1] - 1] = False  # from one track's last key to the next one's first
    if closer.any():
        keys = tracks[int(np.searchsorted(ends, int(np.argmax(closer)), side="right"))]
        raise ClipError(f"clip {clip.name!r}: {keys.path} keys of {', '.join(keys.joints)!r} "
                        "are closer than float32 can keep apart")
    data = flat.tobytes()
    firsts, lasts = flat[starts].tolist(), flat[ends - 1].tolist()
    return [(data[_FLOAT_BYTES * start:_FLOAT_BYTES * end], first, last)
            for start, end, first, last in zip(starts.tolist(), ends.tolist(), firsts, lasts)]


def _stored(path: str, values: list[np.ndarray]) -> bytes:
    """The values of many tracks ((J, K, 3 or 4) arrays, one row of keys per joint) as stored,
    row after row: translations as they are, rotations (w, x, y, z) as unit (x, y, z, w), each
    key in the hemisphere of the one before in its row (the same rotations), little-endian
    float32."""
    if not values:
        return b""
    if path == "translation":
        return np.concatenate([v.reshape(-1, 3) for v in values]).astype("<f4").tobytes()
    return native.stored_rotations(values).tobytes()  # in C: slcompile/native/stored.c


def _rows(data: bytes, tracks: list[_Keys]) -> Iterator[bytes]:
    """``data`` (as :func:`_stored` gives it) cut into one joint's row of keys at a time."""
    offset = 0
    for keys in tracks:
        size = keys.values.shape[1] * keys.values.shape[2] * _FLOAT_BYTES
        for _ in keys.joints:
            yield data[offset:offset + size]
            offset += size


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
