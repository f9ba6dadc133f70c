"""The handshape lexicon: a finger and thumb pose for every one of the 261 ISWA 2010 hand bases.

Reads ``lexicon/handshapes.tsv`` (one row per hand base, S100-S204) into frozen, typed objects
(:class:`Handshape`, :class:`FingerPose`, :class:`ThumbPose`, :class:`Relation`), and
``lexicon/handshape-features.json``, the vocabulary of named finger and thumb states that each
row's ``derivation`` is written in (:class:`Features`).  The angles, their signs and the cell
languages are defined in ``lexicon/handshapes-README.md``; in short, all angles are anatomical
degrees, the same for both hands:

- a finger: ``mcp``, ``pip``, ``dip`` flexion (0 straight, + curls toward the palm) and
  ``spread`` (+ away from the middle finger; for the middle finger itself + is toward the thumb);
- the thumb: ``cmc_flex`` (carpometacarpal flexion, in the plane of the palm, + toward the
  fingers), ``cmc_abd`` (abduction out of the plane of the palm, + toward the palm side),
  ``cmc_rot`` (opposition: + turns the thumb about its length so that its pad faces the fingers
  and its bending carries the tip toward the fingertips), ``mcp`` and ``ip`` flexion.

:func:`joint_angles` turns a handshape into the skeleton's Euler angles for either hand (the left
hand is the mirror image, so the lexicon has no left/right entries), :func:`joint_rotations`
into joint-local quaternions, :func:`hand_points` into joint positions (forward kinematics over
``lexicon/skeleton``).  Every problem in a file is a :class:`HandshapeDataError` whose message
starts ``lexicon/<file>:<line>:<column> (<column name>)``.  Nothing here keeps mutable state.
"""

from __future__ import annotations

import functools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Mapping

import numpy as np

from slcompile.body import Skeleton, load_skeleton
from slcompile.body.limits import matrix_from_quaternion, quaternion_from_euler
from slcompile.ir.symbols import iswa2010
from slcompile.lexicon.tables import header_rows
from slcompile.resources import data_file

FINGERS = ("index", "middle", "ring", "pinky")
DIGITS = ("thumb",) + FINGERS
FINGER_ANGLES = ("mcp", "pip", "dip", "spread")
THUMB_ANGLES = ("cmc_flex", "cmc_abd", "cmc_rot", "mcp", "ip")
ANGLE_COLUMNS = tuple(f"{f}_{a}" for f in FINGERS for a in FINGER_ANGLES) + tuple(
    f"thumb_{a}" for a in THUMB_ANGLES)
COLUMNS = ("key", "name") + ANGLE_COLUMNS + ("relations", "derivation", "source", "confidence")
CONFIDENCES = ("high", "medium", "low")
SIDES = ("right", "left")

HANDSHAPES_FILE = ("lexicon", "handshapes.tsv")
FEATURES_FILE = ("lexicon", "handshape-features.json")
FIRST_HAND_BASE, LAST_HAND_BASE = 0x100, 0x204

# Where each angle column goes in the skeleton (right hand): joint suffix, our axis, sign.
# The frames are those of lexicon/skeleton/limits.json: fingers "arm" (z + flexion, x - toward
# the thumb), thumb "thumb" (y + toward the palm side, x + in the palm plane toward the fingers,
# z twist, - turning the pad toward the fingers).
_SPREAD_SIGN = {"index": -1.0, "middle": -1.0, "ring": 1.0, "pinky": 1.0}
JOINT_OF_COLUMN: Mapping[str, tuple[str, str, float]] = MappingProxyType({
    **{f"{f}_mcp": (f"{f}1", "z", 1.0) for f in FINGERS},
    **{f"{f}_pip": (f"{f}2", "z", 1.0) for f in FINGERS},
    **{f"{f}_dip": (f"{f}3", "z", 1.0) for f in FINGERS},
    **{f"{f}_spread": (f"{f}1", "x", _SPREAD_SIGN[f]) for f in FINGERS},
    "thumb_cmc_flex": ("thumb1", "x", 1.0),
    "thumb_cmc_abd": ("thumb1", "y", 1.0),
    "thumb_cmc_rot": ("thumb1", "z", -1.0),
    "thumb_mcp": ("thumb2", "y", 1.0),
    "thumb_ip": ("thumb3", "y", 1.0),
})
POSED_JOINTS = tuple(f"{f}{n}" for f in FINGERS for n in (1, 2, 3)) + ("thumb1", "thumb2",
                                                                        "thumb3")

# Relations: name -> (minimum, maximum number of digits, which digits may be named).
RELATION_KINDS: Mapping[str, tuple[int, int, tuple[str, ...]]] = MappingProxyType({
    "touch": (2, 5, DIGITS),            # the thumb tip touches each listed finger (or two tips)
    "crossed": (2, 2, FINGERS),         # the first finger crosses over the second
    "bent_over": (2, 2, FINGERS),       # the first finger is bent over the second
    "thumb_between": (2, 2, FINGERS),   # the thumb tip sticks out between two adjacent fingers
    "thumb_under": (1, 4, FINGERS),     # the thumb lies under (on the palm side of) these fingers
    "thumb_over": (1, 4, FINGERS),      # the thumb lies across the front of these curled fingers
    "thumb_against": (1, 1, FINGERS),   # the straight thumb lies against this finger's side
    "heel": (0, 0, ()),                 # the symbol shows the heel of the hand (no finger change)
    "between_facings": (0, 0, ()),      # the symbol is between two palm facings (orientation)
})
_ADJACENT = ("crossed", "bent_over", "thumb_between")
_RELATION = re.compile(r"([a-z_]+)(?:\(([a-z,]*)\))?")
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)")
_KEY = re.compile(r"S[0-9a-f]{3}")


class HandshapeDataError(ValueError):
    """A handshape lexicon file is malformed; the message starts with the file, line, column."""


# --- the model --------------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class FingerPose:
    """One finger, in degrees: flexion of its three joints and its spread."""

    mcp: float
    pip: float
    dip: float
    spread: float


@dataclass(frozen=True, slots=True)
class ThumbPose:
    """The thumb, in degrees: carpometacarpal flexion, abduction and opposition; MCP and IP
    flexion (see the module docstring and lexicon/handshapes-README.md)."""

    cmc_flex: float
    cmc_abd: float
    cmc_rot: float
    mcp: float
    ip: float


@dataclass(frozen=True, slots=True)
class Relation:
    """A named relation between digits that later stages need, e.g. ``touch(thumb,index)``."""

    kind: str
    digits: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.kind}({','.join(self.digits)})" if self.digits else self.kind


@dataclass(frozen=True, slots=True)
class Handshape:
    """The pose of one ISWA 2010 hand base, the same for the right and the left hand."""

    key: str
    name: str
    index: FingerPose
    middle: FingerPose
    ring: FingerPose
    pinky: FingerPose
    thumb: ThumbPose
    relations: tuple[Relation, ...]
    derivation: str
    source: str
    confidence: str

    def finger(self, name: str) -> FingerPose:
        if name not in FINGERS:
            raise KeyError(f"{name!r} is not one of the fingers {FINGERS}")
        return getattr(self, name)

    @property
    def fingers(self) -> tuple[FingerPose, FingerPose, FingerPose, FingerPose]:
        return (self.index, self.middle, self.ring, self.pinky)

    def angle(self, column: str) -> float:
        """The value of one angle column, e.g. ``angle("ring_pip")`` or ``angle("thumb_ip")``."""
        digit, _, what = column.partition("_")
        pose = self.thumb if digit == "thumb" else self.finger(digit)
        return getattr(pose, what)

    def relations_of(self, kind: str) -> tuple[Relation, ...]:
        return tuple(r for r in self.relations if r.kind == kind)


# --- reading handshapes.tsv -------------------------------------------------------------------

@functools.cache
def load_handshapes() -> Mapping[str, Handshape]:
    """The packaged handshapes of ``lexicon/handshapes.tsv``, by key (read once, immutable)."""
    return read_handshapes(data_file(*HANDSHAPES_FILE))


def read_handshapes(path: Path, *, label: str = "lexicon/handshapes.tsv",
                    complete: bool = True) -> Mapping[str, Handshape]:
    """Read and check a handshapes file; :class:`HandshapeDataError` names what is wrong.

    Every key must be an ISWA 2010 hand base whose ISWA name is copied in ``name``; with
    ``complete`` every hand base must have a row.  Angles must be within the skeleton's limits.
    """
    bases = iswa2010().bases
    limits = load_skeleton().limits
    shapes: dict[str, Handshape] = {}
    for lineno, cells in _rows(Path(path), label):
        def where(column: str) -> str:
            return f"{label}:{lineno}:{COLUMNS.index(column) + 1} ({column})"

        key = cells["key"]
        if not _KEY.fullmatch(key) or not FIRST_HAND_BASE <= int(key[1:], 16) <= LAST_HAND_BASE:
            raise HandshapeDataError(f"{where('key')}: {key!r} is not an ISWA 2010 hand base "
                                     "(S100-S204)")
        if key in shapes:
            raise HandshapeDataError(f"{where('key')}: {key} has a row already")
        if cells["name"] != bases[key].iswa_name:
            raise HandshapeDataError(f"{where('name')}: {cells['name']!r} is not the ISWA 2010 "
                                     f"name of {key}, {bases[key].iswa_name!r}")
        angles = {c: _angle(cells[c], where(c)) for c in ANGLE_COLUMNS}
        for column, value in angles.items():
            joint, axis, sign = JOINT_OF_COLUMN[column]
            lo, hi = limits[f"r_{joint}"].range(axis)
            if not lo - 1e-9 <= sign * value <= hi + 1e-9:
                allowed = sorted((lo * sign + 0.0, hi * sign + 0.0))
                raise HandshapeDataError(
                    f"{where(column)}: {value:g} is outside the skeleton's limits for r_{joint} "
                    f"(allowed {allowed[0]:g} to {allowed[1]:g} degrees)")
        relations = parse_relations(cells["relations"], where("relations"))
        for column in ("derivation", "source"):
            if cells[column] == "-":
                raise HandshapeDataError(f"{where(column)}: must say how the row was obtained")
        if cells["confidence"] not in CONFIDENCES:
            raise HandshapeDataError(f"{where('confidence')}: must be one of {CONFIDENCES}, "
                                     f"not {cells['confidence']!r}")
        fingers = {f: FingerPose(*(angles[f"{f}_{a}"] for a in FINGER_ANGLES)) for f in FINGERS}
        shapes[key] = Handshape(
            key=key, name=cells["name"], **fingers,
            thumb=ThumbPose(*(angles[f"thumb_{a}"] for a in THUMB_ANGLES)),
            relations=relations, derivation=cells["derivation"], source=cells["source"],
            confidence=cells["confidence"])
    if complete:
        missing = [k for k, b in bases.items() if b.kind == "hand" and k not in shapes]
        if missing:
            raise HandshapeDataError(f"{label}: no row for the hand base(s) {' '.join(missing)}")
    return MappingProxyType(dict(sorted(shapes.items())))


def _rows(path: Path, label: str) -> Iterable[tuple[int, dict[str, str]]]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise HandshapeDataError(f"{label}: cannot be read: {exc}") from exc
    for lineno, cells in header_rows(text, label, COLUMNS, HandshapeDataError):
        for index, (name, cell) in enumerate(zip(COLUMNS, cells), start=1):
            if not cell or cell != cell.strip():
                raise HandshapeDataError(f"{label}:{lineno}:{index} ({name}): empty cell or "
                                         "stray spaces (write '-' for nothing)")
        yield lineno, dict(zip(COLUMNS, cells))


def _angle(text: str, where: str) -> float:
    if not _NUMBER.fullmatch(text):
        raise HandshapeDataError(f"{where}: {text!r} is not a number of degrees")
    value = float(text)
    if not math.isfinite(value):
        raise HandshapeDataError(f"{where}: {text!r} is not finite")
    return value + 0.0


def parse_relations(text: str, where: str = "relations") -> tuple[Relation, ...]:
    """``-`` or space-separated relations such as ``touch(thumb,index) heel``."""
    if text == "-":
        return ()
    relations = []
    for token in text.split(" "):
        match = _RELATION.fullmatch(token)
        if match is None or match.group(1) not in RELATION_KINDS:
            raise HandshapeDataError(f"{where}: unknown relation {token!r}; known: "
                                     f"{', '.join(RELATION_KINDS)}")
        kind, args = match.group(1), match.group(2)
        digits = tuple(args.split(",")) if args else ()
        low, high, allowed = RELATION_KINDS[kind]
        if not low <= len(digits) <= high or any(d not in allowed for d in digits):
            raise HandshapeDataError(f"{where}: {token!r} must name {low} to {high} of "
                                     f"{', '.join(allowed) or 'no digits'}")
        if len(set(digits)) != len(digits):
            raise HandshapeDataError(f"{where}: {token!r} names a digit twice")
        if kind in _ADJACENT and abs(FINGERS.index(digits[0]) - FINGERS.index(digits[1])) != 1:
            raise HandshapeDataError(f"{where}: {token!r} must name two adjacent fingers")
        relation = Relation(kind, digits)
        if relation in relations:
            raise HandshapeDataError(f"{where}: {token!r} is given twice")
        relations.append(relation)
    return tuple(relations)


# --- the feature vocabulary and derivations ----------------------------------------------------

@dataclass(frozen=True)
class Features:
    """The named states of ``lexicon/handshape-features.json``: finger shapes (mcp, pip, dip),
    spreads (a spread angle per finger) and thumb shapes; ``meanings`` and ``sources`` document
    each name."""

    finger_shapes: Mapping[str, tuple[float, float, float]]
    spreads: Mapping[str, Mapping[str, float]]
    thumb_shapes: Mapping[str, ThumbPose]
    meanings: Mapping[str, str]
    sources: Mapping[str, str]


@functools.cache
def load_features() -> Features:
    """The packaged feature vocabulary (read once, immutable)."""
    return read_features(data_file(*FEATURES_FILE))


def read_features(path: Path, *, label: str = "lexicon/handshape-features.json") -> Features:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise HandshapeDataError(f"{label}: cannot be read as JSON: {exc}") from exc
    if not isinstance(data, dict):
        raise HandshapeDataError(f"{label}: the top level must be an object")
    sections = {}
    for section, fields in (("finger_shapes", ("mcp", "pip", "dip")),
                            ("spreads", None), ("thumb_shapes", THUMB_ANGLES)):
        entries = data.get(section)
        if not isinstance(entries, dict) or not entries:
            raise HandshapeDataError(f"{label}: {section!r} must be a non-empty object")
        sections[section] = entries
    meanings, sources = {}, {}
    finger_shapes, spreads, thumb_shapes = {}, {}, {}
    for section, entries in sections.items():
        for name, entry in entries.items():
            where = f"{label}: {section}[{name!r}]"
            if not isinstance(entry, dict):
                raise HandshapeDataError(f"{where}: must be an object")
            for text_field in ("meaning", "source"):
                if not isinstance(entry.get(text_field), str) or not entry[text_field]:
                    raise HandshapeDataError(f"{where}: {text_field!r} must be a non-empty string")
            key = f"{section}:{name}"
            meanings[key], sources[key] = entry["meaning"], entry["source"]
            if section == "finger_shapes":
                finger_shapes[name] = tuple(_feature_number(where, entry, f)
                                            for f in ("mcp", "pip", "dip"))
            elif section == "thumb_shapes":
                thumb_shapes[name] = ThumbPose(*(_feature_number(where, entry, f)
                                                 for f in THUMB_ANGLES))
            else:
                values = {f: _feature_number(where, entry, f) for f in FINGERS if f in entry}
                if not values:
                    raise HandshapeDataError(f"{where}: gives no finger's spread")
                spreads[name] = MappingProxyType(values)
    return Features(MappingProxyType(finger_shapes), MappingProxyType(spreads),
                    MappingProxyType(thumb_shapes), MappingProxyType(meanings),
                    MappingProxyType(sources))


def _feature_number(where: str, entry: Mapping[str, Any], field: str) -> float:
    value = entry.get(field)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise HandshapeDataError(f"{where}: {field!r} must be a number of degrees")
    return float(value)


@dataclass(frozen=True, slots=True)
class Derivation:
    """A parsed ``derivation`` cell: the named state of each digit and explicit adjustments."""

    shapes: Mapping[str, str]        # finger or "thumb" -> finger/thumb shape name
    spreads: Mapping[str, str]       # finger -> spread name (absent: "together")
    adjustments: Mapping[str, float]  # angle column -> degrees


_STATE = re.compile(r"[a-z_]+(\([a-z,]+\))?")
_ADJUSTMENT = re.compile(r"(thumb|index|middle|ring|pinky)\.([a-z_]+)=(.+)")


def parse_derivation(text: str, where: str = "derivation") -> Derivation:
    """Read ``index:straight+spread; middle,ring,pinky:fist; thumb:over(middle,ring);
    index.mcp=100``: each finger gets one shape (and optionally a spread), the thumb one thumb
    shape; ``digit.angle=degrees`` overrides one angle."""
    shapes: dict[str, str] = {}
    spreads: dict[str, str] = {}
    adjustments: dict[str, float] = {}
    for clause in text.split(";"):
        clause = clause.strip()
        adjust = _ADJUSTMENT.fullmatch(clause)
        if adjust:
            column = f"{adjust.group(1)}_{adjust.group(2)}"
            if column not in ANGLE_COLUMNS or column in adjustments:
                raise HandshapeDataError(f"{where}: {clause!r} does not adjust one angle column")
            adjustments[column] = _angle(adjust.group(3), where)
            continue
        digits, sep, words = clause.partition(":")
        if not sep or not digits or not words:
            raise HandshapeDataError(f"{where}: {clause!r} is not 'digits:state' or "
                                     "'digit.angle=degrees'")
        shape, _, spread = words.partition("+")
        for word in (shape, spread) if spread else (shape,):
            if not _STATE.fullmatch(word):
                raise HandshapeDataError(f"{where}: {word!r} in {clause!r} is not a state name")
        for digit in digits.split(","):
            if digit not in DIGITS:
                raise HandshapeDataError(f"{where}: {digit!r} in {clause!r} is not a digit")
            if digit in shapes:
                raise HandshapeDataError(f"{where}: {digit} is given a shape twice")
            if spread and digit == "thumb":
                raise HandshapeDataError(f"{where}: the thumb has no spread ({clause!r})")
            shapes[digit] = shape
            if spread:
                spreads[digit] = spread
    missing = [d for d in DIGITS if d not in shapes]
    if missing:
        raise HandshapeDataError(f"{where}: gives no state for {', '.join(missing)}")
    return Derivation(MappingProxyType(shapes), MappingProxyType(spreads),
                      MappingProxyType(adjustments))


def expand_derivation(derivation: Derivation | str, features: Features | None = None,
                      where: str = "derivation") -> dict[str, float]:
    """The angle columns a derivation gives, by the named states of ``features``."""
    if isinstance(derivation, str):
        derivation = parse_derivation(derivation, where)
    features = features or load_features()
    angles: dict[str, float] = {}
    for finger in FINGERS:
        shape = derivation.shapes[finger]
        if shape not in features.finger_shapes:
            raise HandshapeDataError(f"{where}: {finger}:{shape} is not a finger shape of the "
                                     "feature vocabulary")
        spread_name = derivation.spreads.get(finger, "together")
        spread = features.spreads.get(spread_name)
        if spread is None or finger not in spread:
            raise HandshapeDataError(f"{where}: {finger}+{spread_name} is not a spread the "
                                     "feature vocabulary gives for that finger")
        for column, value in zip(("mcp", "pip", "dip"), features.finger_shapes[shape]):
            angles[f"{finger}_{column}"] = value
        angles[f"{finger}_spread"] = spread[finger]
    thumb = features.thumb_shapes.get(derivation.shapes["thumb"])
    if thumb is None:
        raise HandshapeDataError(f"{where}: thumb:{derivation.shapes['thumb']} is not a thumb "
                                 "shape of the feature vocabulary")
    for column in THUMB_ANGLES:
        angles[f"thumb_{column}"] = getattr(thumb, column)
    angles.update(derivation.adjustments)
    return angles


# --- into the skeleton ------------------------------------------------------------------------

def joint_angles(shape: Handshape, side: str = "right") -> dict[str, tuple[float, float, float]]:
    """The skeleton's Euler angles (x, y, z in degrees, each about its axis as limits.json
    defines it) of the posed hand joints, e.g. ``{"r_index1": (-12.0, 0.0, 90.0), ...}``.

    The left hand is the mirror image of the right in the plane x = 0: x keeps its sign, y and z
    change sign (lexicon/skeleton/README.md, Mirroring).
    """
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, not {side!r}")
    axes: dict[str, dict[str, float]] = {j: {"x": 0.0, "y": 0.0, "z": 0.0} for j in POSED_JOINTS}
    for column, (joint, axis, sign) in JOINT_OF_COLUMN.items():
        axes[joint][axis] += sign * shape.angle(column)
    prefix, mirror = ("r_", 1.0) if side == "right" else ("l_", -1.0)
    return {prefix + j: (a["x"] + 0.0, mirror * a["y"] + 0.0, mirror * a["z"] + 0.0)
            for j, a in axes.items()}


def joint_rotations(shape: Handshape, side: str = "right",
                    skeleton: Skeleton | None = None) -> dict[str, np.ndarray]:
    """Joint-local unit quaternions (w, x, y, z) of the posed hand joints, built in each joint's
    Euler order (the rotation :func:`slcompile.body.apply_limits` splits again)."""
    skeleton = skeleton or load_skeleton()
    by_order: dict[str, list[tuple[str, list[float]]]] = {}
    for joint, xyz in joint_angles(shape, side).items():
        order = skeleton.limits[joint].order
        by_axis = dict(zip("xyz", xyz))
        by_order.setdefault(order, []).append((joint, [by_axis[a] for a in order]))
    built = {}
    for order, rows in by_order.items():  # one conversion per Euler order
        quats = quaternion_from_euler(np.radians([angles for _, angles in rows]), order)
        built.update({joint: q for (joint, _), q in zip(rows, quats)})
    return {joint: built[joint] for joint in joint_angles(shape, side)}


def hand_points(shape: Handshape, side: str = "right",
                skeleton: Skeleton | None = None) -> dict[str, np.ndarray]:
    """Positions (metres, in the skeleton's rest frame with the wrist in its rest place) of the
    wrist and of every thumb and finger joint and tip of the posed hand."""
    skeleton = skeleton or load_skeleton()
    prefix = "r_" if side == "right" else "l_"
    rotations = joint_rotations(shape, side, skeleton)
    wrist = prefix + "wrist"
    position = {wrist: np.array(skeleton[wrist].center, dtype=float)}
    frame = {wrist: np.eye(3)}
    chains = [("thumb", ("1", "2", "3", "_tip"))] + [(f, ("0", "1", "2", "3", "_tip"))
                                                     for f in FINGERS]
    for digit, parts in chains:
        for part in parts:
            joint = f"{prefix}{digit}{part}"
            parent = skeleton[joint].parent
            position[joint] = position[parent] + frame[parent] @ np.array(skeleton.offset(joint))
            local = rotations.get(joint)
            frame[joint] = frame[parent] @ (matrix_from_quaternion(local[None])[0]
                                            if local is not None else np.eye(3))
    return position
