"""The signing body's skeleton: joints, parents, rest centres and rotational limits.

Owns the frozen model (:class:`Joint`, :class:`AxisRange`, :class:`JointLimits`, :class:`Skeleton`)
and :func:`load_skeleton`, which reads ``lexicon/skeleton/joints.json`` and ``limits.json`` and
checks them, naming the file and entry of any problem.  The conventions (space, axes, Euler
orders, mirroring) are stated at the top of those files and in their README; applying the limits
belongs to :mod:`slcompile.body.limits`.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Hashable, Iterator, Mapping, NamedTuple, TypeVar

from slcompile.resources import data_file

AXES = ("x", "y", "z")
GROUPS = frozenset({"body", "hand", "face", "tongue"})
KINDS = frozenset({"joint", "end_site"})
ROOT = "HumanoidRoot"

Vec3 = tuple[float, float, float]
_Derived = TypeVar("_Derived")


class SkeletonDataError(ValueError):
    """A skeleton data file is malformed; the message names the file and the entry."""


class AxisRange(NamedTuple):
    """Allowed rotation about one axis, ``lo <= angle <= hi`` in degrees."""

    lo: float
    hi: float

    @property
    def is_locked(self) -> bool:
        return self.lo == 0 and self.hi == 0


LOCKED_RANGE = AxisRange(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Joint:
    """One joint (or end site) of the skeleton, in the rest pose of the output contract."""

    name: str
    parent: str | None
    center: Vec3
    group: str
    kind: str
    source: str
    fdp: str | None = None
    thesis_name: str | None = None
    aliases: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    hanim_center: Vec3 | None = None

    @property
    def is_end_site(self) -> bool:
        return self.kind == "end_site"


@dataclass(frozen=True, slots=True)
class JointLimits:
    """Ranges of a joint's three Euler angles about its parent-fixed axes.

    ``order`` names the axes in the order the rotations apply ("zyx": R = Rx @ Ry @ Rz).
    ``thesis`` keeps the thesis's printed X, Y, Z ranges and ``frame`` the family whose axis map
    converted them (see ``Skeleton.frames``); both are None for mirrored and locked entries.
    """

    joint: str
    order: str
    x: AxisRange
    y: AxisRange
    z: AxisRange
    source: str
    frame: str | None = None
    thesis: Mapping[str, AxisRange] | None = None
    mirror_of: str | None = None
    motion: Mapping[str, str] | None = None

    def range(self, axis: str) -> AxisRange:
        return {"x": self.x, "y": self.y, "z": self.z}[axis]

    @property
    def ranges_in_order(self) -> tuple[AxisRange, AxisRange, AxisRange]:
        return tuple(self.range(axis) for axis in self.order)  # type: ignore[return-value]

    @property
    def is_locked(self) -> bool:
        return self.x.is_locked and self.y.is_locked and self.z.is_locked


@dataclass(frozen=True)
class Skeleton:
    """The joints in topological order (each parent before its children) and their limits.

    ``limits`` holds every limited or locked joint; joints in ``free`` are not limited.
    ``frames`` maps each frame family of limits.json to its thesis-to-ours axis equations.
    """

    joints: tuple[Joint, ...]
    limits: Mapping[str, JointLimits]
    free: frozenset[str]
    frames: Mapping[str, Mapping[str, str]]
    _by_name: Mapping[str, Joint] = field(init=False, repr=False, compare=False)
    _children: Mapping[str, tuple[str, ...]] = field(init=False, repr=False, compare=False)
    _names: tuple[str, ...] = field(init=False, repr=False, compare=False)
    _derived: dict[Hashable, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        children: dict[str, list[str]] = {j.name: [] for j in self.joints}
        for joint in self.joints:
            if joint.parent is not None:
                children[joint.parent].append(joint.name)
        object.__setattr__(self, "_by_name", MappingProxyType({j.name: j for j in self.joints}))
        object.__setattr__(self, "_children",
                           MappingProxyType({k: tuple(v) for k, v in children.items()}))
        object.__setattr__(self, "_names", tuple(j.name for j in self.joints))
        object.__setattr__(self, "_derived", {})

    def __getstate__(self) -> dict[str, Any]:
        # what derived() worked out is not sent (kernel constants need not pickle)
        return {k: v for k, v in self.__dict__.items() if k != "_derived"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        object.__setattr__(self, "_derived", {})

    def __len__(self) -> int:
        return len(self.joints)

    def __iter__(self) -> Iterator[Joint]:
        return iter(self.joints)

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __getitem__(self, name: str) -> Joint:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"the skeleton has no joint {name!r}") from None

    @property
    def names(self) -> tuple[str, ...]:
        """The joint names in topological order (for membership, ``name in skeleton``)."""
        return self._names

    @property
    def root(self) -> Joint:
        return self.joints[0]

    def children(self, name: str) -> tuple[str, ...]:
        self[name]
        return self._children[name]

    def offset(self, name: str) -> Vec3:
        """Rest translation of a joint relative to its parent (the glTF node.translation)."""
        joint = self[name]
        if joint.parent is None:
            return joint.center
        parent = self[joint.parent].center
        return tuple(c - p for c, p in zip(joint.center, parent))  # type: ignore[return-value]

    def derived(self, key: Hashable, make: Callable[[], _Derived]) -> _Derived:
        """``make()``, worked out once per ``key`` for this skeleton: for values that depend on
        the skeleton alone (an arm's rest vectors, a chain's offsets), which the solver asks for
        in every call.  The skeleton never changes, so neither do they; ``make`` must return
        values nobody changes (numpy arrays read-only)."""
        try:
            return self._derived[key]
        except KeyError:
            value = self._derived[key] = make()
            return value

    def limits_of(self, name: str) -> JointLimits | None:
        """The joint's limits, or None when it is free; KeyError for an unknown joint."""
        self[name]
        return self.limits.get(name)


@functools.cache
def load_skeleton() -> Skeleton:
    """The packaged skeleton of ``lexicon/skeleton/`` (read once, immutable)."""
    return read_skeleton(data_file("lexicon", "skeleton", "joints.json"),
                         data_file("lexicon", "skeleton", "limits.json"))


def read_skeleton(joints_path: Path, limits_path: Path) -> Skeleton:
    """Read and check a joints file and a limits file; SkeletonDataError names what is wrong."""
    joint_list = _read_joints(Path(joints_path))
    names = {j.name for j in joint_list}
    limits, free, frames = _read_limits(Path(limits_path), names)
    return Skeleton(joints=joint_list, limits=limits, free=free, frames=frames)


# --- joints.json -----------------------------------------------------------------------------

_JOINT_KEYS = {"name", "parent", "center", "group", "kind", "source", "fdp", "thesis_name",
               "aliases", "hanim_center"}


def _read_json(path: Path, list_keys: tuple[str, ...]) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SkeletonDataError(f"{path}: cannot be read as JSON: {exc}") from exc
    if not isinstance(data, dict):
        raise SkeletonDataError(f"{path}: the top level must be an object")
    for key in list_keys:
        if not isinstance(data.get(key), list):
            raise SkeletonDataError(f"{path}: {key!r} must be a list")
    return data


def _read_joints(path: Path) -> tuple[Joint, ...]:
    raw = _read_json(path, ("joints",))["joints"]
    joints: list[Joint] = []
    seen: set[str] = set()
    for index, entry in enumerate(raw):
        joint = _parse_joint(path, index, entry)
        if joint.name in seen:
            raise SkeletonDataError(f"{path}: joints[{index}] {joint.name!r}: name used twice")
        seen.add(joint.name)
        joints.append(joint)
    return _topological(path, joints)


def _parse_joint(path: Path, index: int, entry: Any) -> Joint:
    where = f"{path}: joints[{index}]"
    if not isinstance(entry, dict):
        raise SkeletonDataError(f"{where}: must be an object")
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        raise SkeletonDataError(f"{where}: 'name' must be a non-empty string")
    where += f" {name!r}"
    unknown = set(entry) - _JOINT_KEYS
    if unknown:
        raise SkeletonDataError(f"{where}: unknown field(s) {sorted(unknown)}")
    parent = entry.get("parent")
    if parent is not None and (not isinstance(parent, str) or not parent):
        raise SkeletonDataError(f"{where}: 'parent' must be a joint name or null")
    group, kind, source = entry.get("group"), entry.get("kind"), entry.get("source")
    if group not in GROUPS:
        raise SkeletonDataError(f"{where}: 'group' must be one of {sorted(GROUPS)}, not {group!r}")
    if kind not in KINDS:
        raise SkeletonDataError(f"{where}: 'kind' must be one of {sorted(KINDS)}, not {kind!r}")
    if not isinstance(source, str) or not source:
        raise SkeletonDataError(f"{where}: 'source' must cite where the joint comes from")
    aliases = entry.get("aliases", {})
    if not isinstance(aliases, dict) or not all(isinstance(v, str) for v in aliases.values()):
        raise SkeletonDataError(f"{where}: 'aliases' must map names to strings")
    for key in ("fdp", "thesis_name"):
        if key in entry and not isinstance(entry[key], str):
            raise SkeletonDataError(f"{where}: {key!r} must be a string")
    hanim_center = entry.get("hanim_center")
    return Joint(
        name=name, parent=parent, center=_vec3(where, "center", entry.get("center")),
        group=group, kind=kind, source=source, fdp=entry.get("fdp"),
        thesis_name=entry.get("thesis_name"), aliases=MappingProxyType(dict(aliases)),
        hanim_center=None if hanim_center is None else _vec3(where, "hanim_center", hanim_center),
    )


def _vec3(where: str, key: str, value: Any) -> Vec3:
    if (not isinstance(value, list) or len(value) != 3
            or not all(_is_number(c) and math.isfinite(c) for c in value)):
        raise SkeletonDataError(f"{where}: {key!r} must be three finite numbers [x, y, z]")
    return (float(value[0]), float(value[1]), float(value[2]))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _topological(path: Path, joints: list[Joint]) -> tuple[Joint, ...]:
    """Depth-first from the root, children in file order; every joint must be reached."""
    by_name = {j.name: j for j in joints}
    roots = [j.name for j in joints if j.parent is None]
    if roots != [ROOT]:
        raise SkeletonDataError(f"{path}: exactly one joint, {ROOT}, must have parent null; "
                                f"found {roots}")
    children: dict[str, list[str]] = {j.name: [] for j in joints}
    for index, joint in enumerate(joints):
        if joint.parent is None:
            continue
        parent = by_name.get(joint.parent)
        if parent is None:
            raise SkeletonDataError(f"{path}: joints[{index}] {joint.name!r}: parent "
                                    f"{joint.parent!r} is not a joint of the file")
        if parent.is_end_site:
            raise SkeletonDataError(f"{path}: joints[{index}] {joint.name!r}: parent "
                                    f"{joint.parent!r} is an end site, which has no children")
        children[joint.parent].append(joint.name)
    ordered: list[Joint] = []
    stack = [ROOT]
    while stack:
        name = stack.pop()
        ordered.append(by_name[name])
        stack.extend(reversed(children[name]))
    if len(ordered) != len(joints):
        cut_off = sorted(set(by_name) - {j.name for j in ordered})
        raise SkeletonDataError(f"{path}: joints {cut_off} do not descend from {ROOT} "
                                "(a cycle in their parents)")
    return tuple(ordered)


# --- limits.json -----------------------------------------------------------------------------

_LIMIT_KEYS = {"joint", "order", "x", "y", "z", "frame", "thesis", "source", "motion",
               "mirror_of"}


def _read_limits(path: Path, names: set[str]
                 ) -> tuple[Mapping[str, JointLimits], frozenset[str], Mapping[str, Any]]:
    data = _read_json(path, ("limits", "locked", "free"))
    frames = data.get("frames", {})
    if not isinstance(frames, dict):
        raise SkeletonDataError(f"{path}: 'frames' must be an object")
    limits: dict[str, JointLimits] = {}
    covered: dict[str, str] = {}

    def claim(joint: Any, where: str) -> str:
        if joint not in names:
            raise SkeletonDataError(f"{where}: {joint!r} is not a joint of joints.json")
        if joint in covered:
            raise SkeletonDataError(f"{where}: {joint!r} is already given in {covered[joint]}")
        covered[joint] = where.removeprefix(f"{path}: ")
        return joint

    for index, entry in enumerate(data["limits"]):
        where = f"{path}: limits[{index}]"
        if not isinstance(entry, dict):
            raise SkeletonDataError(f"{where}: must be an object")
        name = claim(entry.get("joint"), where)
        limits[name] = _parse_limit(f"{where} {name!r}", entry, frames)
    for key in ("locked", "free"):
        for index, group in enumerate(data[key]):
            where = f"{path}: {key}[{index}]"
            if (not isinstance(group, dict) or not isinstance(group.get("joints"), list)
                    or not isinstance(group.get("source"), str)):
                raise SkeletonDataError(f"{where}: must be an object with 'joints' and 'source'")
            for joint in group["joints"]:
                claim(joint, where)
                if key == "locked":
                    limits[joint] = JointLimits(joint, "xyz", LOCKED_RANGE, LOCKED_RANGE,
                                                LOCKED_RANGE, source=group["source"])
    missing = sorted(names - set(covered))
    if missing:
        raise SkeletonDataError(f"{path}: joints without limits, 'locked' or 'free': {missing}")
    for name, entry in limits.items():
        if entry.mirror_of is not None:
            _check_mirror(path, entry, limits.get(entry.mirror_of))
    free = frozenset(names - set(limits))
    return (MappingProxyType(limits), free,
            MappingProxyType({k: MappingProxyType(dict(v)) for k, v in frames.items()}))


def _parse_limit(where: str, entry: dict, frames: Mapping[str, Any]) -> JointLimits:
    unknown = set(entry) - _LIMIT_KEYS
    if unknown:
        raise SkeletonDataError(f"{where}: unknown field(s) {sorted(unknown)}")
    order = entry.get("order")
    if not isinstance(order, str) or sorted(order) != list(AXES):
        raise SkeletonDataError(f"{where}: 'order' must be a permutation of 'xyz', not {order!r}")
    ranges = {axis: _range(where, axis, entry.get(axis)) for axis in AXES}
    for axis, rng in ranges.items():
        if not rng.lo <= 0 <= rng.hi:
            raise SkeletonDataError(f"{where}: {axis} range {list(rng)} must contain 0 "
                                    "(the rest pose)")
    mirror_of = entry.get("mirror_of")
    source = entry.get("source")
    if mirror_of is None and (not isinstance(source, str) or not source):
        raise SkeletonDataError(f"{where}: 'source' must cite the thesis row (or give mirror_of)")
    frame = entry.get("frame")
    if frame is not None and frame not in frames:
        raise SkeletonDataError(f"{where}: frame {frame!r} is not one of 'frames'")
    thesis = entry.get("thesis")
    if thesis is not None:
        if not isinstance(thesis, dict) or set(thesis) != {"X", "Y", "Z"}:
            raise SkeletonDataError(f"{where}: 'thesis' must give the X, Y and Z ranges")
        thesis = MappingProxyType({k: _range(where, f"thesis {k}", v) for k, v in thesis.items()})
    motion = entry.get("motion")
    return JointLimits(
        joint=entry["joint"], order=order, x=ranges["x"], y=ranges["y"], z=ranges["z"],
        source=source if isinstance(source, str) else f"mirror of {mirror_of}",
        frame=frame, thesis=thesis, mirror_of=mirror_of,
        motion=MappingProxyType(dict(motion)) if isinstance(motion, dict) else None,
    )


def _range(where: str, axis: str, value: Any) -> AxisRange:
    if (not isinstance(value, list) or len(value) != 2 or not all(map(_is_number, value))
            or not -180 <= value[0] <= value[1] <= 180):
        raise SkeletonDataError(f"{where}: {axis} must be [min, max] degrees with "
                                f"-180 <= min <= max <= 180, not {value!r}")
    return AxisRange(float(value[0]), float(value[1]))


def mirrored_range(axis: str, rng: AxisRange) -> AxisRange:
    """The range of the mirror-image joint: x keeps its sign, y and z change sign."""
    return rng if axis == "x" else AxisRange(-rng.hi + 0.0, -rng.lo + 0.0)


def _check_mirror(path: Path, entry: JointLimits, original: JointLimits | None) -> None:
    where = f"{path}: limits {entry.joint!r}"
    if original is None:
        raise SkeletonDataError(f"{where}: mirror_of {entry.mirror_of!r} has no limits entry")
    if entry.order != original.order:
        raise SkeletonDataError(f"{where}: order {entry.order!r} differs from the order "
                                f"{original.order!r} of {original.joint!r}")
    for axis in AXES:
        expected = mirrored_range(axis, original.range(axis))
        if entry.range(axis) != expected:
            raise SkeletonDataError(f"{where}: {axis} {list(entry.range(axis))} is not the mirror "
                                    f"of {original.joint!r}, which would be {list(expected)}")
