"""One clip as a glTF animation, made ready for a writer: :func:`staged_animation`.

Owns how a :class:`~slcompile.ir.pose.Clip` is written (the contract's rules): a sampler and
a channel per joint, channels in skeleton order (translation before rotation), identical time
arrays shared, rotations as unit (x, y, z, w) with each key in the hemisphere of the one
before, the clip's ``extras`` as JSON with sorted keys.  The arrays of all the clip's
tracks are converted together (a clip has a few dozen small arrays: numpy calls per array
would cost more than the work).

The result, a :class:`StagedAnimation`, holds everything of the animation that does not
depend on the rest of the file: its arrays' float32 bytes with a digest each (for sharing)
and its JSON text with a ``%d`` where each accessor index goes.  It is made where the clip
is solved (a worker process: it is a few bytes objects, quick to send back) and a writer
(:class:`~slcompile.emit.writer.GltfWriter`) only places it in the file.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Mapping
from typing import Any, Callable, Iterator, NamedTuple, Optional

import numpy as np

from slcompile import native
from slcompile.emit.buffers import FLOAT
from slcompile.ir.pose import Clip, ClipError, JointKeys, TranslationTrack

INPUT_VIEW = "animation-input"
OUTPUT_VIEW = "animation-output"
_PATH_ORDER = {"translation": 0, "rotation": 1}
_ACCESSOR_TYPE = {"translation": "VEC3", "rotation": "VEC4"}
_FLOAT_BYTES = 4

Bounds = Optional[tuple[list[float], list[float]]]


class StagedAnimation(NamedTuple):
    """A clip's glTF animation before it has a place in a file: ``arrays`` (each distinct
    array of the clip once, in the order they are first used; their float32 little-endian
    bytes one after another in ``data``), and the animation object's JSON ``text`` (compact,
    sorted keys, every other ``%`` doubled) with a ``%d`` for each accessor index, array
    ``slots[i]``'s going in the i-th.  Made for one skeleton's nodes (``index``).

    Each array is a plain tuple ``(key, view, end, accessor)`` (tens of thousands a worker
    sends back: a class's instances would cost far more to unpickle): ``key`` is a digest of
    its view, type, whether it has bounds and bytes (equal arrays, equal keys), its bytes end
    at ``end`` in ``data`` and start where the one before ends, and ``accessor`` is its
    accessor's JSON text with a ``%d`` for the bufferView's index and one for the offset in
    it."""

    name: str
    data: bytes
    arrays: tuple[tuple[bytes, str, int, str], ...]
    text: str
    slots: tuple[int, ...]

    def text_with(self, accessors: list[int]) -> str:
        """The animation's JSON text with array i's accessor index ``accessors[i]``."""
        return self.text % tuple([accessors[slot] for slot in self.slots])


class _Keys(NamedTuple):
    """A track's keys as arrays: ``values[j, k]`` holds for ``joints[j]`` at ``times[k]``."""

    path: str
    joints: tuple[str, ...]
    times: np.ndarray
    values: np.ndarray


_CHANNEL_TEXT = '{"sampler":%d,"target":{"node":%d,"path":"%s"}}'
_SAMPLER_TEXT = '{"input":%%d,"interpolation":"%s","output":%%d}'


def staged_animation(clip: Clip, index: Mapping[str, int],
                     text_of: Callable[[Any], str]) -> StagedAnimation:
    """The animation of ``clip`` over nodes ``index`` (joint name -> node), its JSON written
    by ``text_of`` (the writer's form: compact, sorted keys) where it is not written directly
    (samplers and channels: a dictionary has hundreds of thousands, and this is several times
    faster than the json module; paths and interpolations are plain words)."""
    tracks = [_keys(track) for track in clip.tracks]
    for keys in tracks:
        if not index.keys() >= set(keys.joints):
            unknown = sorted(set(keys.joints) - index.keys())
            raise ClipError(f"clip {clip.name!r}: the skeleton has no joint(s) {unknown}")
    times = _times_f32(clip, tracks)
    rows = {path: _rows(_stored(path, [k.values for k in tracks if k.path == path]),
                        [k for k in tracks if k.path == path])
            for path in _PATH_ORDER}
    pieces: list[bytes] = []
    arrays: list[tuple] = []
    numbers: dict[bytes, int] = {}
    size = 0

    def stage(data: bytes, count: int, accessor_type: str, view: str, bounds: Bounds) -> int:
        nonlocal size
        digest = _tagged(view, accessor_type, bounds is not None).copy()
        digest.update(data)
        key = digest.digest()
        number = numbers.get(key)
        if number is None:
            number = numbers[key] = len(arrays)
            pieces.append(data)
            size += len(data)
            arrays.append((key, view, size, _accessor_text(count, accessor_type, bounds)))
        return number

    channels = []  # (node, path order, path, input array, output array, interpolation)
    for track, keys, (data, first, last) in zip(clip.tracks, tracks, times):
        count = len(keys.times)
        times_array = stage(data, count, "SCALAR", INPUT_VIEW, ([first], [last]))
        for joint in keys.joints:
            output = stage(next(rows[keys.path]), count, _ACCESSOR_TYPE[keys.path],
                           OUTPUT_VIEW, None)
            channels.append((index[joint], _PATH_ORDER[keys.path], keys.path, times_array,
                             output, track.interpolation))
    channels.sort(key=lambda c: c[:2])
    channel_text = ",".join([_CHANNEL_TEXT % (i, c[0], c[2]) for i, c in enumerate(channels)])
    sampler_text = ",".join([_SAMPLER_TEXT % c[5] for c in channels])
    text = (f'{{"channels":[{channel_text}],'
            f'"extras":{text_of(clip.extras).replace("%", "%%")},'
            f'"name":{text_of(clip.name).replace("%", "%%")},"samplers":[{sampler_text}]}}')
    slots = tuple([number for c in channels for number in (c[3], c[4])])
    return StagedAnimation(clip.name, b"".join(pieces), tuple(arrays), text, slots)


def _accessor_text(count: int, accessor_type: str, bounds: Bounds) -> str:
    """The JSON text of an accessor of ``count`` float ``accessor_type`` elements with
    ``bounds`` (``min`` and ``max`` lists, or None), with ``%d`` for its bufferView and its
    byteOffset: compact with sorted keys, the floats (finite) as json writes them."""
    limits = "" if bounds is None else (f'"max":[{",".join(map(float.__repr__, bounds[1]))}],'
                                        f'"min":[{",".join(map(float.__repr__, bounds[0]))}],')
    return (f'{{"bufferView":%d,"byteOffset":%d,"componentType":{FLOAT},"count":{count},'
            f'{limits}"type":"{accessor_type}"}}')


@functools.cache
def _tagged(view: str, accessor_type: str, bounded: bool):
    """A digest begun with what, besides its bytes, makes an array the same as another."""
    return hashlib.blake2b(f"{view} {accessor_type} {bounded};".encode(), digest_size=16)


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
