"""What each non-hand symbol means to the analysis: a small frozen record per base, built from
the movement and non-manual lexicons (``movements.py``, ``nonmanual.py``), behind one
:class:`Templates` lookup."""

from __future__ import annotations

import functools
from types import MappingProxyType
from typing import Mapping, NamedTuple

from slcompile.ir.phonology import Articulator
from slcompile.ir.symbols import HEX, iswa2010
from slcompile.lexicon.movements import (AnyMovement, ContactTemplate, FingerMovement,
                                         load_movements)
from slcompile.lexicon.nonmanual import Dynamic, NonManualPose, Pause, Refinement, load_nonmanual

MOVING_ACTIONS = frozenset({"change", "pulse", "oscillate", "circle", "path"})
DYNAMIC_MARKS = {"simultaneous": ("simultaneous",), "simultaneous_alternating":
                 ("simultaneous", "alternating"), "alternating": ("every_other_time",),
                 "gradual": ("gradual",)}


class MovementTemplate(NamedTuple):
    """A movement base: ``category`` contact, finger or path; ``path`` the path kind (for a
    contact its kind, for a finger movement its motion); ``entry`` the lexicon row, which knows
    what each fill and rotation means."""

    category: str
    path: str
    plane: str
    size: str
    repetition: int
    alternating: bool
    contact: str
    multiple: bool
    entry: AnyMovement
    hands: Mapping[str, str | None]
    """:meth:`hand` of each fill, read from ``entry`` once, at load (asked for every arrow)."""
    angles: Mapping[str, int | None]
    """:meth:`angle` of each rotation digit, likewise."""

    def hand(self, fill: str) -> str | None:
        """right, left or both for an arrowhead fill; None for a building block."""
        return self.hands.get(fill)

    def angle(self, rotation: str) -> int | None:
        """Written direction of a rotation in degrees counter-clockwise from the top of the
        page, as the lexicon reads this base's glyphs (None where the rotation only lays out)."""
        return self.angles.get(rotation)


class NonManualTemplate(NamedTuple):
    """A head, face or trunk base: the articulator it moves (None for a symbol that only frames
    or places, like the head circle), its action in words, and whether it is a motion."""

    articulator: Articulator | None
    action: str
    moving: bool


class Templates(NamedTuple):
    movements: Mapping[str, MovementTemplate]
    nonmanuals: Mapping[str, NonManualTemplate]
    dynamics: Mapping[str, tuple[str, ...]]
    refinements: Mapping[str, Refinement]
    pauses: Mapping[str, float]

    def refinement(self, key: str) -> tuple[str, tuple[str, ...]] | None:
        """Kind and tokens of a detailed-location symbol key, or None."""
        entry = self.refinements.get(key[:4])
        if entry is None or key[4] not in entry.fills or key[5] not in entry.rotations.table \
                and entry.rotations.rule == "map":
            return None
        return entry.kind, entry.value(key[4], key[5]).tokens

    def pause(self, base: str) -> float | None:
        """Seconds of the pause a punctuation base stands for."""
        return self.pauses.get(base)

    def movement(self, base: str) -> MovementTemplate | None:
        return self.movements.get(base)

    def nonmanual(self, base: str) -> NonManualTemplate | None:
        return self.nonmanuals.get(base)

    def dynamic(self, base: str) -> tuple[str, ...]:
        return self.dynamics.get(base, ())


def _movement(entry: AnyMovement) -> MovementTemplate:
    hands = MappingProxyType({fill: variant.side for fill, variant in entry.fills.items()})
    angles = MappingProxyType({rotation: _angle(entry, rotation) for rotation in HEX})
    if isinstance(entry, ContactTemplate):
        return MovementTemplate("contact", entry.contact, "-", "-", entry.repetition, False,
                                entry.contact, entry.multiple, entry, hands, angles)
    if isinstance(entry, FingerMovement):
        return MovementTemplate("finger", entry.motion, entry.plane or "-", entry.size or "-",
                                entry.repetition, entry.timing == "alternating", "", False, entry,
                                hands, angles)
    return MovementTemplate("path", entry.path, entry.plane, entry.size or "-", entry.repetition,
                            entry.timing == "alternating", "", False, entry, hands, angles)


def _angle(entry: AnyMovement, rotation: str) -> int | None:
    direction = entry.rotations.direction(rotation)
    return None if direction is None else int(round(direction.angle)) % 360


def _nonmanual(pose: NonManualPose) -> NonManualTemplate:
    name = iswa2010().bases[pose.key].iswa_name.lower()
    articulator = None if pose.action.kind in ("frame", "site") else Articulator(pose.articulator)
    return NonManualTemplate(articulator, name, pose.action.kind in MOVING_ACTIONS)


def _marks(dynamic: Dynamic) -> tuple[str, ...]:
    marks = []
    if dynamic.speed > 1:
        marks.append("fast")
    elif dynamic.tension >= 0.5:
        marks.append("tense")
    elif dynamic.speed < 0.7:
        marks.append("slow")
    elif dynamic.speed < 1 and dynamic.tension == 0:
        marks.append("relaxed")
    return tuple(marks) + DYNAMIC_MARKS.get(dynamic.timing or "", ())


@functools.cache
def load_templates() -> Templates:
    movements = {key: _movement(entry) for key, entry in load_movements().items()}
    nonmanuals = {}
    dynamics = {}
    refinements = {}
    pauses = {}
    for key, entry in load_nonmanual().items():
        if isinstance(entry, Refinement) and entry.articulator == "location":
            refinements[key] = entry
        if isinstance(entry, Pause):
            pauses[key] = entry.seconds
        if isinstance(entry, NonManualPose) and entry.articulator in {a.value for a in Articulator}:
            nonmanuals[key] = _nonmanual(entry)
        elif isinstance(entry, NonManualPose) and entry.action.kind in ("frame", "site"):
            nonmanuals[key] = NonManualTemplate(None, entry.name.lower(), False)
        elif isinstance(entry, Dynamic):
            dynamics[key] = _marks(entry)
    return Templates(MappingProxyType(movements), MappingProxyType(nonmanuals),
                     MappingProxyType(dynamics), MappingProxyType(refinements),
                     MappingProxyType(pauses))
