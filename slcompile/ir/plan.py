"""The motion plan: what the body should do in one sign, before any joint is solved.

``resolve`` makes a :class:`Plan` from a reading (composed from the phonemes) or from the
whole-sign keyframe lexicon (``lexicon/signs/``); ``solve`` turns any plan into joint rotations
in time.  A plan is a sequence of :class:`Phase` objects (one per step of the reading: holds and
movements done together by every articulator); each hand has, per phase, a :class:`HandKey`
(where it is and how it is turned and shaped at the end of the phase) and for a movement a
:class:`Stroke` (the path from the phase's start).  Positions are relative to a body site, so
that a plan fits any body.

Space: the output contract's (metres, +Y up, the avatar faces +Z, +X = the avatar's own left).
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]

HAND_POINTS = ("palm", "index_tip", "middle_tip", "ring_tip", "pinky_tip", "thumb_tip",
               "knuckles", "fingers_back", "hand_side")
"""Points of the hand that can be placed at a target (``HandKey.point``): the palm's centre on
its surface, a fingertip, the middle knuckles of a closed hand, the back of the fingers, the
little-finger edge."""


@dataclass(frozen=True, slots=True)
class HandKey:
    """One hand at the end of a phase: ``point`` of the hand at ``site`` + ``offset`` (a body
    site of ``lexicon/sites.tsv``, or ``other_hand``: the other hand's palm), turned so that
    the palm normal and finger direction are ``palm`` and ``finger``, shaped as ``handshape``
    (a hand base of the handshape lexicon)."""

    site: str
    offset: Vec3
    palm: Vec3
    finger: Vec3
    handshape: str
    point: str = "palm"
    contact: str | None = None
    """The contact kind (touch, grasp, strike, brush, rub, between) when the hand touches."""


@dataclass(frozen=True, slots=True)
class Stroke:
    """A hand's movement over a phase: ``path`` samples the hand point's offset from where the
    phase starts (metres; first (0, 0, 0)), one pass; ``turn`` the hand's extra rotation along
    it (``turn_axis``, degrees per sample); ``fingers`` a finger curl (degrees added to the flexion of
    the fingers) per sample; done ``repetition`` times, returning between passes unless the
    path is ``closed``."""

    path: tuple[Vec3, ...]
    turn_axis: Vec3 = (0.0, 0.0, 0.0)
    turn: tuple[float, ...] = ()
    turn_toward: bool = False
    """When true, ``turn_axis`` is the direction the fingers bend toward (a wrist flex) rather
    than the axis of the turn."""
    fingers: tuple[float, ...] = ()
    repetition: int = 1
    closed: bool = False
    alternating: bool = False
    kind: str = "path"

    @property
    def length(self) -> float:
        """The path's length in metres (one pass)."""
        total = 0.0
        for (ax, ay, az), (bx, by, bz) in zip(self.path, self.path[1:]):
            total += ((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2) ** 0.5
        return total


@dataclass(frozen=True, slots=True)
class HandPhase:
    """What one hand does in a phase: reach ``key`` (holding it for a hold), or move along
    ``stroke`` from where it is and end at ``key``; ``symbols`` are the symbols it realises."""

    key: HandKey
    stroke: Stroke | None = None
    symbols: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True)
class FacePose:
    """A pose of the head, face or torso that holds from its phase on: joint rotations
    (degrees about the joint's x, y, z) and facial-bone offsets (metres); ``pulses`` > 0 makes
    it an action done that many times and released (a blink, a nod)."""

    articulator: str
    joints: tuple[tuple[str, Vec3], ...]
    bones: tuple[tuple[str, Vec3], ...]
    pulses: int = 0
    symbols: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True)
class Phase:
    """One step of the sign: ``kind`` hold or move; per hand (``"right"``/``"left"``) its
    :class:`HandPhase`; the face poses that start here; how long it takes relative to the
    usual (``weight``)."""

    kind: str
    hands: tuple[tuple[str, HandPhase], ...]
    face: tuple[FacePose, ...] = ()
    weight: float = 1.0

    def hand(self, side: str) -> HandPhase | None:
        for hand_side, hand in self.hands:
            if hand_side == side:
                return hand
        return None

    @property
    def symbols(self) -> tuple[int, ...]:
        found = {i for _, h in self.hands for i in h.symbols}
        found.update(i for pose in self.face for i in pose.symbols)
        return tuple(sorted(found))


@dataclass(frozen=True, slots=True)
class Plan:
    """A sign's motion plan.  ``origin`` is ``composed`` (from the symbols) or ``keyframes``
    (from the whole-sign lexicon); ``speed`` scales every duration's inverse (fast > 1);
    ``tense`` adds holds; ``symbols`` lists the symbols the plan realises."""

    name: str
    source: str
    phases: tuple[Phase, ...]
    gloss: str | None = None
    entry: str | int | None = None
    origin: str = "composed"
    speed: float = 1.0
    tense: bool = False
    hands: tuple[str, ...] = ()
    """The hands the sign uses, in the order they were written."""
