"""Animation clips as the emitter takes them: keyed joint rotations and root translations.

Owns :class:`Track` (a joint's rotation keys), :class:`TranslationTrack` (a node's translation
keys, for ``HumanoidRoot``) and :class:`Clip` (one animation: its tracks and the ``extras`` that
the output contract requires).  All are frozen and check themselves when built, so that an
emitted file cannot break the contract's rules on times, quaternions and extras.

Conventions (those of the output contract and ``lexicon/skeleton/README.md``):

* rotations are unit quaternions in **(w, x, y, z)** order, as in :mod:`slcompile.body.limits`,
  joint-local (relative to the parent), the identity being the rest pose; glTF stores
  (x, y, z, w), and the emitter reorders at that boundary;
* translations are the node's local translation in metres (for ``HumanoidRoot``, its position
  in avatar space; the rest value is ``Skeleton.offset(joint)``);
* times are seconds from 0 (every track's first key is at 0) and strictly increase;
* interpolation is ``"LINEAR"`` (rotations slerped) or ``"STEP"``.

Depends on no stage: joint names are checked against a skeleton by the emitter.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

INTERPOLATIONS = ("LINEAR", "STEP")
SEGMENT_KINDS = ("transition", "hold", "move")
REQUIRED_EXTRAS = ("source", "segments", "clamped")
UNIT_TOLERANCE = 1e-3
"""How far from 1 a rotation quaternion's norm may be (the emitter normalises what it writes)."""
_UNIT_SQUARED = ((1 - UNIT_TOLERANCE) ** 2, (1 + UNIT_TOLERANCE) ** 2)
"""The squared norms of unit quaternions within ``UNIT_TOLERANCE`` (one array pass fewer)."""


class ClipError(ValueError):
    """A track or clip breaks the rules above; the message names the clip or joint."""


def _times(where: str, values: Iterable[float]) -> tuple[float, ...]:
    return tuple(_times_array(where, values).tolist())


def _times_array(where: str, values: Iterable[float]) -> np.ndarray:
    """Key times checked: finite, from 0, strictly increasing (a new float64 array)."""
    times = _array(where, values, "times")
    # at once: from 0 and strictly increasing (no NaN passes a comparison) to a finite last key
    # means every key is finite; what fails is looked at again for the message
    if times.ndim == 1 and len(times) and times[0] == 0.0 and math.isfinite(times[-1]) \
            and (times[1:] > times[:-1]).all():
        return times
    if times.ndim != 1 or len(times) == 0:
        raise ClipError(f"{where}: a track needs at least one key (times of shape (n,))")
    if not np.all(np.isfinite(times)):
        raise ClipError(f"{where}: times must be finite")
    if times[0] != 0.0:
        raise ClipError(f"{where}: the first key must be at time 0, not {times[0]}")
    steps = np.diff(times)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ClipError(f"{where}: times must strictly increase ({times[k]} then "
                        f"{times[k + 1]})")
    return times


def _vectors(where: str, values: Iterable[Iterable[float]], size: int, count: int
             ) -> tuple[np.ndarray, tuple[tuple[float, ...], ...]]:
    vectors = _array(where, values, "values")
    if vectors.ndim != 2 or vectors.shape[1] != size:
        raise ClipError(f"{where}: each value must be {size} numbers, got shape {vectors.shape}")
    if len(vectors) != count:
        raise ClipError(f"{where}: {len(vectors)} values for {count} times")
    if not np.isfinite(vectors).all():
        raise ClipError(f"{where}: values must be finite")
    return vectors, tuple(map(tuple, vectors.tolist()))


def _array(where: str, values: Any, what: str) -> np.ndarray:
    try:
        return np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ClipError(f"{where}: {what} must be numbers ({exc})") from None


def _interpolation(where: str, value: str) -> str:
    if value not in INTERPOLATIONS:
        raise ClipError(f"{where}: interpolation must be one of {INTERPOLATIONS}, not {value!r}")
    return value


@dataclass(frozen=True, slots=True)
class Track:
    """Rotation keys of one joint: ``rotations_wxyz[i]`` holds at ``times_s[i]``.

    Accepts any sequences (numpy arrays included) and stores tuples of floats.
    """

    joint: str
    times_s: tuple[float, ...]
    rotations_wxyz: tuple[tuple[float, float, float, float], ...]
    interpolation: str = "LINEAR"

    path = "rotation"  # the glTF channel path (a class attribute, not a field)

    def __post_init__(self) -> None:
        where = f"rotation track of {self.joint!r}"
        times = _times(where, self.times_s)
        array, quats = _vectors(where, self.rotations_wxyz, 4, len(times))
        off = np.abs(np.linalg.norm(array, axis=1) - 1) > UNIT_TOLERANCE
        if off.any():
            raise ClipError(f"{where}: {quats[int(np.argmax(off))]} is not a unit quaternion "
                            "(w, x, y, z)")
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "rotations_wxyz", quats)
        object.__setattr__(self, "interpolation", _interpolation(where, self.interpolation))


@dataclass(frozen=True, slots=True)
class TranslationTrack:
    """Translation keys of one node (metres, local to its parent): ``translations_m[i]`` holds
    at ``times_s[i]``.  Meant for ``HumanoidRoot``, whose translation is its place in avatar
    space; the skeleton's other joints keep their rest offsets."""

    joint: str
    times_s: tuple[float, ...]
    translations_m: tuple[tuple[float, float, float], ...]
    interpolation: str = "LINEAR"

    path = "translation"

    def __post_init__(self) -> None:
        where = f"translation track of {self.joint!r}"
        times = _times(where, self.times_s)
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "translations_m",
                           _vectors(where, self.translations_m, 3, len(times))[1])
        object.__setattr__(self, "interpolation", _interpolation(where, self.interpolation))


@dataclass(frozen=True, eq=False)
class JointKeys:
    """Keys of several joints at shared times, as arrays: ``values[j, k]`` holds for
    ``joints[j]`` at ``times_s[k]``; ``path`` is ``"rotation"`` (unit quaternions (w, x, y, z))
    or ``"translation"`` (metres).  The compact form the compiler writes (one check per clip
    rather than per joint); the emitter writes one channel per joint, sharing the times."""

    joints: tuple[str, ...]
    times_s: np.ndarray
    values: np.ndarray
    path: str = "rotation"
    interpolation: str = "LINEAR"

    def __post_init__(self) -> None:
        where = f"{self.path} keys of {', '.join(self.joints[:3])}..."
        if self.path not in _PATH_WIDTH:
            raise ClipError(f"{where}: path must be rotation or translation")
        times = _times_array(where, self.times_s)
        values = _array(where, self.values, "values")
        width = _PATH_WIDTH[self.path]
        if values.shape != (len(self.joints), len(times), width):
            raise ClipError(f"{where}: values must have shape (joints, times, {width}), got "
                            f"{values.shape}")
        if self.path == "rotation":  # unit norms (which no NaN or infinity has): finite too
            squared = np.einsum("...i,...i->...", values, values)
            fine = not squared.size or (_UNIT_SQUARED[0] <= squared.min()
                                        and squared.max() <= _UNIT_SQUARED[1])
        else:
            fine = np.isfinite(values).all()
        if not fine and not np.isfinite(values).all():
            raise ClipError(f"{where}: values must be finite")
        if not fine:
            raise ClipError(f"{where}: rotations must be unit quaternions (w, x, y, z)")
        if len(set(self.joints)) != len(self.joints):
            raise ClipError(f"{where}: a joint is listed twice")
        times.flags.writeable = False
        values.flags.writeable = False
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "interpolation", _interpolation(where, self.interpolation))

    def split(self, rows: Sequence[Sequence[int]], keys: Sequence[np.ndarray]
              ) -> list[JointKeys]:
        """These keys as one :class:`JointKeys` per group: group g the joints ``rows[g]``
        (indices into ``joints``, no joint in two groups) at the keys marked in ``keys[g]``
        (a mask over ``times_s``, the first key marked).  Each group is part of keys checked
        already, so it is not checked again (a solved sign's joints make a few groups)."""
        out = []
        for members, mask in zip(rows, keys):
            mask = np.asarray(mask, bool)
            if mask.shape != self.times_s.shape or not mask[0] or not len(members):
                raise ClipError(f"{self.path} keys: a group needs joints and its keys from the "
                                "first")
            group = object.__new__(JointKeys)
            times, values = self.times_s[mask], self.values[list(members)][:, mask]
            times.flags.writeable = values.flags.writeable = False
            for name, value in (("joints", tuple(self.joints[r] for r in members)),
                                ("times_s", times), ("values", values), ("path", self.path),
                                ("interpolation", self.interpolation)):
                object.__setattr__(group, name, value)
            out.append(group)
        if len({r for members in rows for r in members}) != sum(map(len, rows)):
            raise ClipError(f"{self.path} keys: a joint is in two groups")
        return out

    def tracks(self) -> tuple[Track | TranslationTrack, ...]:
        """The same keys as one :class:`Track` (or :class:`TranslationTrack`) per joint."""
        kind = Track if self.path == "rotation" else TranslationTrack
        return tuple(kind(joint, self.times_s, self.values[j], self.interpolation)
                     for j, joint in enumerate(self.joints))


_PATH_WIDTH = {"rotation": 4, "translation": 3}


@dataclass(frozen=True)
class Clip:
    """One animation (one glTF ``animation``): a name unique in its file, its tracks (at most
    one per joint and path) and its ``extras``.

    ``extras`` must hold what the output contract requires: ``source`` (the sign as FSW),
    ``segments`` (time-ordered ``{"t0", "t1", "kind", "symbols"}``) and ``clamped`` (an int);
    ``gloss`` and ``entry`` where the input gives them; anything else JSON can hold is kept.
    """

    name: str
    tracks: tuple[Track | TranslationTrack | JointKeys, ...]
    extras: Mapping[str, Any] = field(hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ClipError(f"a clip needs a non-empty name, not {self.name!r}")
        tracks = tuple(self.tracks)
        if not tracks:
            raise ClipError(f"clip {self.name!r}: has no tracks")
        seen: set[tuple[str, str]] = set()
        for track in tracks:
            if not isinstance(track, (Track, TranslationTrack, JointKeys)):
                raise ClipError(f"clip {self.name!r}: {track!r} is not a Track")
            for joint in (track.joints if isinstance(track, JointKeys) else (track.joint,)):
                key = (joint, track.path)
                if key in seen:
                    raise ClipError(f"clip {self.name!r}: two {track.path} tracks for "
                                    f"{joint!r}")
                seen.add(key)
        object.__setattr__(self, "tracks", tracks)
        if not isinstance(self.extras, Mapping):
            raise ClipError(f"clip {self.name!r}: extras must be a mapping")
        object.__setattr__(self, "extras", freeze_json(self.extras, f"clip {self.name!r} extras"))
        _check_extras(f"clip {self.name!r}", self.extras, self.duration_s)

    @property
    def duration_s(self) -> float:
        """The time of the clip's last key."""
        return float(max(track.times_s[-1] for track in self.tracks))

    def joint_tracks(self) -> tuple[Track | TranslationTrack, ...]:
        """Every track as one per joint and path (:class:`JointKeys` split)."""
        return tuple(t for track in self.tracks
                     for t in (track.tracks() if isinstance(track, JointKeys) else (track,)))


def freeze_json(value: Any, where: str = "value") -> Any:
    """``value`` as immutable JSON data: mappings (string keys) become read-only mappings,
    lists and tuples become tuples, numpy scalars and arrays plain numbers and tuples.
    Raises ClipError for what JSON cannot hold (NaN, infinities, other types)."""
    kind = type(value)  # exact types first: the compiler freezes hundreds of thousands
    if kind in _KEPT:
        return value
    if kind is float:
        if not math.isfinite(value):
            raise ClipError(f"{where}: {value} cannot be written as JSON")
        return value
    # below, the leaves kept (and finite floats: x - x is NaN for an infinity or NaN) are
    # told inline, without a call each
    if kind is list or kind is tuple:
        return tuple([v if type(v) in _KEPT or (type(v) is float and v - v == 0.0)
                      else freeze_json(v, where) for v in value])
    if kind is dict or isinstance(value, Mapping):
        if not all(type(k) is str or isinstance(k, str) for k in value):
            raise ClipError(f"{where}: keys must be strings")
        return MappingProxyType({k: v if type(v) in _KEPT or (type(v) is float
                                                              and v - v == 0.0)
                                 else freeze_json(v, where) for k, v in value.items()})
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return tuple(freeze_json(v, where) for v in value)
    if isinstance(value, (str, bool, int)):
        return value
    if isinstance(value, float):
        return freeze_json(float(value), where)
    raise ClipError(f"{where}: {type(value).__name__} cannot be written as JSON")


_KEPT = frozenset({str, int, bool, type(None)})
"""The exact types :func:`freeze_json` keeps as they are."""


def _check_extras(where: str, extras: Mapping[str, Any], duration_s: float) -> None:
    missing = [key for key in REQUIRED_EXTRAS if key not in extras]
    if missing:
        raise ClipError(f"{where}: extras lack {missing} (the output contract requires "
                        f"{list(REQUIRED_EXTRAS)})")
    if not isinstance(extras["source"], str) or not extras["source"]:
        raise ClipError(f"{where}: extras 'source' must be the sign as FSW text")
    clamped = extras["clamped"]
    if not isinstance(clamped, int) or isinstance(clamped, bool) or clamped < 0:
        raise ClipError(f"{where}: extras 'clamped' must be a count (int >= 0), not {clamped!r}")
    if "gloss" in extras and not isinstance(extras["gloss"], str):
        raise ClipError(f"{where}: extras 'gloss' must be a string")
    if "entry" in extras and (not isinstance(extras["entry"], (str, int))
                              or isinstance(extras["entry"], bool)):
        raise ClipError(f"{where}: extras 'entry' must be a string or an int")
    segments = extras["segments"]
    if not isinstance(segments, tuple):
        raise ClipError(f"{where}: extras 'segments' must be a list of segments")
    previous = 0.0
    for index, segment in enumerate(segments):
        # frozen extras hold their mappings as read-only proxies (freeze_json)
        if type(segment) is not MappingProxyType or not segment.keys() >= _SEGMENT_KEYS:
            raise ClipError(f"{where}: segments[{index}]: must map 't0', 't1', 'kind' and "
                            "'symbols'")
        t0, t1 = segment["t0"], segment["t1"]
        if not (_is_seconds(t0) and _is_seconds(t1)):
            raise ClipError(f"{where}: segments[{index}]: 't0' and 't1' must be finite numbers "
                            "of seconds")
        if not previous <= t0 <= t1 <= duration_s + 1e-9:
            raise ClipError(f"{where}: segments[{index}]: needs {previous} <= t0 <= t1 <= the "
                            f"clip's duration {duration_s}, got t0={t0}, t1={t1} (segments in "
                            "time order)")
        previous = t0
        if segment["kind"] not in SEGMENT_KINDS:
            raise ClipError(f"{where}: segments[{index}]: 'kind' must be one of "
                            f"{SEGMENT_KINDS}")
        symbols = segment["symbols"]
        if type(symbols) is not tuple or not all(
                (type(i) is int or isinstance(i, int) and not isinstance(i, bool)) and i >= 0
                for i in symbols):
            raise ClipError(f"{where}: segments[{index}]: 'symbols' must be a list of symbol "
                            "indices (int >= 0)")


_SEGMENT_KEYS = frozenset({"t0", "t1", "kind", "symbols"})


def _is_seconds(value: Any) -> bool:
    """A number of seconds, in frozen extras (whose floats :func:`freeze_json` made finite)."""
    kind = type(value)
    return kind is float or kind is int or (isinstance(value, (int, float))
                                            and not isinstance(value, bool))
