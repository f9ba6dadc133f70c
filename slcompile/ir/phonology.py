"""The phoneme representation: what a sign box says the body does, in time.

``analyse`` turns a :class:`~slcompile.ir.sign.Sign` into a :class:`Reading`: for each
articulator, a timeline of :class:`Segment` objects (holds and movements) in order.  Every
phoneme keeps the indices of the symbols it came from (``symbols``: indices into the sign's
spatial symbols, from 0), so later stages can say which symbol produced which motion.

Directions are in avatar space (the output contract's: metres, +Y up, the avatar faces +Z, +X is
the avatar's own left); page directions are angles counter-clockwise from the top of the page.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from slcompile.errors import Diagnostic

Vec3 = tuple[float, float, float]


class Articulator(enum.Enum):
    RIGHT_HAND = "right_hand"
    LEFT_HAND = "left_hand"
    HEAD = "head"
    BROWS = "brows"
    EYES = "eyes"
    CHEEKS = "cheeks"
    MOUTH = "mouth"
    TONGUE_JAW = "tongue_jaw"
    TORSO = "torso"


class Side(enum.Enum):
    RIGHT = "right"
    LEFT = "left"

    @property
    def other(self) -> "Side":
        return Side.LEFT if self is Side.RIGHT else Side.RIGHT

    @property
    def articulator(self) -> Articulator:
        return Articulator.RIGHT_HAND if self is Side.RIGHT else Articulator.LEFT_HAND


@dataclass(frozen=True, slots=True, kw_only=True)
class HandConfiguration:
    """Handshape and orientation of one hand, from one hand symbol.

    ``plane`` (wall or floor) and ``facing`` (palm, side, back: what the reader sees) come from
    the fill; ``palm`` is the resulting palm direction (toward the signer, away, up, down,
    sideways); ``finger_angle`` is the written finger direction on the page in degrees,
    counter-clockwise from the top, already unmirrored for rotations 8-f; ``finger_direction`` the
    same in avatar space (a unit vector).
    """

    handshape: str
    plane: str
    facing: str
    palm: str
    palm_normal: Vec3
    finger_angle: int
    finger_direction: Vec3
    mirrored: bool
    symbol: int
    fingers: tuple[tuple[str, tuple[float, ...]], ...] = ()
    """The finger configuration of the handshape, from the handshape lexicon, in degrees:
    index, middle, ring, pinky as (mcp, pip, dip, spread); thumb as (cmc_flex, cmc_abd,
    cmc_rot, mcp, ip)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Location:
    """Where a hand is: the nearest body ``site``, the ``reference`` the page position was read
    against (head, trunk or neutral space), the page offset from that reference in FSW units, and
    the target point on the default body in metres."""

    site: str
    reference: str
    page_offset: tuple[float, float]
    target: Vec3
    near_site: bool
    distance: float = 0.0
    """How far (FSW units) the written position is from the site's written place."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Movement:
    """A movement of a hand (or both), from one arrow (``category`` path) or finger-movement
    symbol (``category`` finger, ``path`` the finger motion)."""

    category: str
    path: str
    plane: str
    direction: Vec3
    page_angle: int
    size: str
    repetition: int
    alternating: bool
    hands: str
    symbols: tuple[int, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Contact:
    """A contact: ``kind`` touch, grasp, between, strike, brush, rub or surface; repeated or not;
    ``site`` is a body site or ``other_hand``."""

    kind: str
    repeated: bool
    site: str
    symbols: tuple[int, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Dynamics:
    """Dynamics and timing marks that apply to the whole sign."""

    fast: bool = False
    slow: bool = False
    tense: bool = False
    relaxed: bool = False
    simultaneous: bool = False
    alternating: bool = False
    every_other_time: bool = False
    gradual: bool = False
    symbols: tuple[int, ...] = ()

    def marks(self) -> tuple[str, ...]:
        names = ("fast", "slow", "tense", "relaxed", "simultaneous", "alternating",
                 "every_other_time", "gradual")
        return tuple(name for name in names if getattr(self, name))


@dataclass(frozen=True, slots=True, kw_only=True)
class NonManual:
    """A pose or action of the head, face or torso, from one symbol of the head, face or trunk
    groups, named by its lexicon entry."""

    key: str
    action: str
    symbols: tuple[int, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Segment:
    """One step of an articulator's timeline: a ``hold`` (a configuration kept) or a ``move``
    (a transition carrying a movement).  ``step`` orders segments across articulators: segments
    with the same step happen at the same time."""

    kind: str
    step: int
    hand: HandConfiguration | None = None
    location: Location | None = None
    movement: Movement | None = None
    contact: Contact | None = None
    nonmanual: NonManual | None = None
    symbols: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class Reading:
    """The analysis of one sign: the timelines, the dynamics, the body shift of the lane (-1
    signer's left, 0, +1 right), the symbols no rule realised, and the diagnostics."""

    timelines: tuple[tuple[Articulator, tuple[Segment, ...]], ...]
    dynamics: Dynamics
    lane_shift: int
    refinements: tuple[tuple[str, str, tuple[str, ...]], ...] = ()
    """Detailed-location symbols of the temporal prefix: (key, kind, tokens such as the site,
    level or sector they name), which refine the hands' locations."""
    unrealised: tuple[int, ...] = ()
    diagnostics: tuple[Diagnostic, ...] = field(default=())
    left_handed: bool = False
    """Read for a left-handed signer: mirrored, the left hand leading."""

    def timeline(self, articulator: Articulator) -> tuple[Segment, ...]:
        return next((segments for a, segments in self.timelines if a is articulator), ())

    @property
    def articulators(self) -> tuple[Articulator, ...]:
        return tuple(a for a, _ in self.timelines)
