"""Reading where things are: the written position of a hand or a contact, against the head
circle, the shoulder line, or (with neither written) neutral signing space.

* **Head.** Every head and face symbol draws the head circle (36x35 units).  A position is its
  page offset from the circle's centre, matched to the nearest body site of ``lexicon/sites.tsv``
  by where SignWriting draws that site (hands and contact stars stand around the circle, not
  over the face); further than ``near_site_units`` from every site, the hand stands in front of
  the nearest one (settings: ``lexicon/reading-settings.tsv``).  A hand whose centre is written
  outside the circle stays on that side of the head, whatever site it is matched to: below the
  circle its palm is below the chin, beside it on that side of the face, above it above the eyes
  (``clear_of_head_m`` beyond each); drawn around the face, not on it, a hand at a site stands
  in front of it (a contact still puts the touching point on the contact's site).  A hand read
  at its own shoulder, which its arm cannot reach, stands in front of it (``r_shoulder_front``).
  A detailed-location symbol's site keeps the hand on its written side (:func:`at_named_site`).
* **Contacts against the head.** A contact star is read where it is written, with two
  exceptions that follow the hand it belongs to (the nearest hand symbol, as the movement rules
  attach it), since hands are written at the position of contact: a star read as the touching
  hand's own shoulder, which that arm cannot reach, is read at the hand's written place instead
  (a star written beside a hand below-right of the head: SAY, BIRTHDAY), as is a star read as
  either shoulder whose hand is written below the circle at the lower face (WATER, SWEET: the
  star drawn out beside the hand's top); and a contact of a hand
  written below the head circle on the face (nose, cheeks, mouth, chin) touches it from below,
  under the chin, where the hand is drawn (THANK-YOU, DENY, CUTE); the ear, for such a hand
  written at the lower face, is the lower cheek on that side, reached from below (HOME, SKIN).
* **Touching from the side.** For the plan (not the reading, which keeps the site written), a
  hand written beside the head circle touches a middle face site on its own side, and its own
  side's cheek, from that side (:func:`side_of_touch`: MOTHER, FATHER, CUSTODY).
* **Trunk.** With no head but a shoulder line (trunk group, S36d-S375), offsets are read from the
  line's centre, which stands for the middle of the shoulders.
* **Neutral.** With neither, the hands are in neutral space in front of the lower chest; their
  offsets from the centre of the written hands spread them around it, but no lower than the
  ``neutral_lowest_site`` (the stomach): a hand written further down is a column of writing (a
  compound, a fingerspelled word), not a hand held at the hips.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace
from typing import Mapping, NamedTuple

from slcompile.body.skeleton import load_skeleton
from slcompile.ir.phonology import Location
from slcompile.ir.sign import Symbol
from slcompile.lexicon.settings import ReadingSettings
from slcompile.lexicon.sites import METRES_PER_UNIT, Site


class Frame(NamedTuple):
    """The page reference of one sign: its kind, its page point, and that point's page position
    relative to the head centre."""

    kind: str
    origin: tuple[float, float]
    head_relative: tuple[float, float]
    circle: tuple[float, float] = (0.0, 0.0)
    """Left and right page x of the head circle (head frames only)."""
    circle_y: tuple[float, float] = (0.0, 0.0)
    """Top and bottom page y of the head circle (head frames only)."""
    hands: tuple[Symbol, ...] = ()
    """The hand symbols written (head frames only): a contact star is the nearest one's."""
    heads: tuple[Symbol, ...] = ()
    """Every head circle written (head frames only): a sign written as a sequence of faces
    reads each hand and star against the nearest (:func:`near_head`)."""


class WrittenPoint(NamedTuple):
    """The page point a hand symbol is read at (its site is matched from ``x``, ``y``), and the
    symbol's centre, which says on which side of the head circle the hand is written."""

    x: float
    y: float
    centre: tuple[float, float]


def reference_frame(symbols: tuple[Symbol, ...], settings: ReadingSettings) -> Frame:
    heads = tuple(s for s in symbols if s.kind == "head" and _is_head_circle(s))
    if heads:
        return _head_frame(heads[0], tuple(s for s in symbols if s.kind == "hand"), heads)
    trunk = [s for s in symbols if s.kind == "trunk"]
    if trunk:
        return Frame("trunk", trunk[0].centre, (0.0, settings.shoulders_page_y))
    hands = [s for s in symbols if s.kind == "hand"] or list(symbols)
    xs = [s.centre[0] for s in hands]
    ys = [s.centre[1] for s in hands]
    centre = ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2) if hands else (500.0, 500.0)
    return Frame("neutral", centre, (0.0, 0.0))


def _head_frame(head: Symbol, hands: tuple[Symbol, ...], heads: tuple[Symbol, ...]) -> Frame:
    return Frame("head", head.centre, (0.0, 0.0), (head.x, head.x + head.size[0]),
                 (head.y, head.y + head.size[1]), hands, heads)


def near_head(frame: Frame, point: tuple[float, float]) -> Frame:
    """The frame of the head circle nearest a page point (centre to centre; ties: the first
    written), for a sign that draws more than one: a compound written as a row of faces, each
    with its hands (ATHEROSCLEROSIS), or a face drawn again below itself as it changes
    (SURPRISE, UNCERTAIN); the frame itself otherwise."""
    if len(frame.heads) < 2:
        return frame
    head = min(frame.heads, key=lambda h: math.dist(h.centre, point))
    return frame if head.centre == frame.origin else _head_frame(head, frame.hands, frame.heads)


def _is_head_circle(symbol: Symbol) -> bool:
    """A symbol that draws the head circle: about 36 units across, some variants wider (marks
    beside it: S2ff20 is 48 wide, S2ff02 44) or shorter (the open chin of S2ff10 is 29 tall)."""
    width, height = symbol.size
    return 30 <= width <= 50 and 28 <= height <= 42


def written_point(symbol: Symbol, frame: Frame) -> WrittenPoint:
    """Where a hand symbol says the hand is.  Against the head circle hands are drawn around
    the face, not over it: a hand above or below the circle (overlapping it horizontally) is at
    its edge nearest the circle, at its own centre across; a hand beside the circle is at its
    edge nearest the circle, at its own height.  Elsewhere, its centre.  The symbol's centre
    goes with the point, for the side of the circle it is written on."""
    centre = centre_x, centre_y = symbol.centre
    if frame.kind != "head":
        return WrittenPoint(centre_x, centre_y, centre)
    frame = near_head(frame, centre)
    width, height = symbol.size
    nearest_x = min(max(frame.origin[0], symbol.x), symbol.x + width)
    nearest_y = min(max(frame.origin[1], symbol.y), symbol.y + height)
    overlaps = symbol.x < frame.circle[1] and symbol.x + width > frame.circle[0]
    point = (centre_x, nearest_y) if overlaps else (nearest_x, centre_y)
    return WrittenPoint(*point, centre)


def locate(point: tuple[float, float], frame: Frame, sites: Mapping[str, Site],
           settings: ReadingSettings, mirror: bool = False, side: str | None = None
           ) -> Location:
    """The Location of a page point in ``frame``: a hand's :func:`written_point` (whose centre
    keeps it on its side of the head circle) or a contact star's centre (a plain pair, read
    with the contact exceptions of :func:`_contact_site` against a head circle).  ``side``,
    the hand placed ("right" or "left", the signer's), puts a hand read at its own shoulder
    in front of it (:data:`OWN_SHOULDER_FRONT`)."""
    if frame.kind == "head":
        frame = near_head(frame, point.centre if isinstance(point, WrittenPoint) else point)
    dx, dy = point[0] - frame.origin[0], point[1] - frame.origin[1]
    if mirror:
        dx = -dx
    offset = (round(dx, 2), round(dy, 2))
    if frame.kind == "neutral":
        neutral = sites["neutral"]
        x, y, z = _shift(neutral.position, dx, dy, 0.0)
        target = (x, max(y, sites[settings.neutral_lowest_site].position[1]), z)
        return Location(site="neutral", reference="neutral", page_offset=offset, target=target,
                        near_site=True)
    page = (frame.head_relative[0] + dx, frame.head_relative[1] + dy)
    site = _nearest_site(page, sites)
    if frame.kind == "head" and not isinstance(point, WrittenPoint) and frame.hands:
        site = _contact_site(site, point, frame, sites)
    if side is not None and site.name == OWN_SHOULDER[side] and \
            OWN_SHOULDER_FRONT[side] in sites:
        site = sites[OWN_SHOULDER_FRONT[side]]
    distance = math.dist(site.page, page) if site.on_page else 0.0
    near = distance <= settings.near_site_units
    target = _shift(site.position, 0.0, 0.0, 0.0 if near else settings.in_front_m)
    if frame.kind == "head" and isinstance(point, WrittenPoint):
        sides = _written_sides(point.centre, frame, mirror)
        if near and sides:  # drawn around the face, not touching it: in front of the site
            target = _shift(target, 0.0, 0.0, settings.in_front_m)
        target = _clear_of_head(target, sides, settings)
    return Location(site=site.name, reference=frame.kind, page_offset=offset, target=target,
                    near_site=near, distance=round(distance, 2))


def at_named_site(location: Location, name: str, symbol: Symbol, frame: Frame,
                  sites: Mapping[str, Site], settings: ReadingSettings,
                  mirror: bool = False) -> Location:
    """``location`` (of hand ``symbol``) moved to the body site ``name`` that a detailed-location
    symbol names, on the side of the head circle the hand is written on, as :func:`locate`
    keeps it: written outside the circle it stands in front of the site and clear of the head,
    and a lower-face site named for a hand written below the circle is under the chin, reached
    from below (DIRTY, PIG: the prefix names the chin, the hand is drawn under it)."""
    site = sites[name]
    target = site.position
    if frame.kind == "head":
        sides = _written_sides(symbol.centre, near_head(frame, symbol.centre), mirror)
        if "below" in sides and name in FACE_FROM_BELOW and "under_chin" in sites:
            site = sites["under_chin"]
        forward = settings.in_front_m if sides else 0.0
        target = _clear_of_head(_shift(site.position, 0.0, 0.0, forward), sides, settings)
    return replace(location, site=site.name, near_site=True, target=target)


def _nearest_site(page: tuple[float, float], sites: Mapping[str, Site]) -> Site:
    candidates = [s for s in sites.values() if s.page is not None and s.name != "neutral"]
    distances = [math.dist(s.page, page) for s in candidates]
    return candidates[distances.index(min(distances))]  # the first nearest


OWN_SHOULDER = {"right": "r_shoulder", "left": "l_shoulder"}
"""The shoulder of each hand's own arm, which its hand cannot touch."""
OWN_SHOULDER_FRONT = {"right": "r_shoulder_front", "left": "l_shoulder_front"}
"""Where a hand read at its own shoulder stands instead: in front of it (sites.tsv)."""
SHOULDERS = frozenset(OWN_SHOULDER.values())
"""Both shoulders: a star of a hand written below the head circle at the lower face that reads
as either is the hand's touch at the face (:func:`_contact_site`)."""
EAR_CHEEKS = {"r_ear": "r_cheek_below", "l_ear": "l_cheek_below"}
"""The ears, and the lower cheek on the same side, reached from below, that a star reading as
the ear stands for when its hand is written below the head circle at the lower face (its
written place reads as one of :data:`FACE_FROM_BELOW`): the star is drawn out beside the hand's
top, at the ear's height, as in HOME, SKIN, TOMORROW, CHEWING, which touch the cheek or jaw
with the hand drawn under the face (sites.tsv).  On the dev dictionary this reads 17 signs'
hands as a signer makes them and three (SECRETARY, its pencil behind the ear, written the
same way) at the lower cheek rather than the ear."""
FACE_FROM_BELOW = frozenset({"nose", "r_cheek", "l_cheek", "mouth", "chin"})
"""Face sites a hand written below the head circle touches from below (``under_chin``): the
lower face; not the ears, whose stars are read at the lower cheek (:data:`EAR_CHEEKS`), not
under the chin."""


def _contact_site(site: Site, star: tuple[float, float], frame: Frame,
                  sites: Mapping[str, Site]) -> Site:
    """The site of a contact star written against the head circle, after the two exceptions of
    the module docstring: read at its hand's written place when the star reads as that hand's
    own shoulder, or as either shoulder when the hand is written below the circle at the lower
    face (:data:`FACE_FROM_BELOW`: the star drawn beside the hand's top, out toward the
    shoulder line: WATER, SWEET, RIVER; the hand is written at the position of contact); at
    the lower cheek, from below, when that hand is written so and the star reads as the ear
    (:data:`EAR_CHEEKS`); under the chin when that hand is written below the circle and the
    star reads as a face site.
    The hand is the nearest hand symbol (ties: the first written)."""
    hand = min(frame.hands, key=lambda h: math.dist(h.centre, star))
    side = "right" if hand.rotation < 8 else "left"  # page sides, as the star is read
    frame = near_head(frame, hand.centre)
    written = written_point(hand, frame)
    at_hand = _nearest_site((written.x - frame.origin[0], written.y - frame.origin[1]), sites)
    below = "below" in _written_sides(written.centre, frame, False)
    if site.name == OWN_SHOULDER[side] or (
            below and site.name in SHOULDERS and at_hand.name in FACE_FROM_BELOW):
        site = at_hand
    if below and site.name in EAR_CHEEKS and at_hand.name in FACE_FROM_BELOW \
            and EAR_CHEEKS[site.name] in sites:
        return sites[EAR_CHEEKS[site.name]]
    if site.name in FACE_FROM_BELOW and below and "under_chin" in sites:
        site = sites["under_chin"]
    return site


FACE_FROM_THE_SIDE = frozenset({"forehead", "nose", "mouth", "chin"})
"""Sites on the middle of the face that a hand written beside the head circle touches on its
own side of the face, from that side (:func:`side_of_touch`)."""

FROM_BELOW_BESIDE = frozenset({"under_chin"})
"""Sites a hand written below the head circle touches from below (:func:`_contact_site`) on
its own side when it is also written beside the circle (:func:`side_of_touch`)."""

CHEEKS = {"r_cheek": "right", "l_cheek": "left"}
"""The cheeks, and the page side of the head circle a hand is written on to touch one from the
side (:func:`side_of_touch`)."""


EARS_FROM_ABOVE = {"r_ear": "r_ear_above", "l_ear": "l_ear_above"}
"""The ears, and where a hand written above the head circle touches one: the ear from above
(:func:`side_of_touch`)."""


def side_of_touch(symbols: tuple[Symbol, ...], hand: Symbol, site: str, *,
                  mirror: bool = False) -> str | None:
    """The site a hand touches for a contact read at ``site`` when the hand is written beside the
    (nearest) head circle, left or right of it and not below: the side of a middle face site
    (:data:`FACE_FROM_THE_SIDE`) toward the hand (``r_chin_side``, ...), or the cheek on the
    hand's side touched from that side (``r_cheek_side``); page sides, as the contact star is
    read.  A hand written below and beside the circle touches the underside of the chin
    (:data:`FROM_BELOW_BESIDE`) on its side (``r_under_chin_side``), so that it stays beside
    the face as written.  An ear touched by a hand written above the circle is touched from above
    (``r_ear_above``: GOVERNMENT, FULL-OF-KNOWLEDGE; the ear itself is touched from the side).
    Hands are written at the position of contact (SignSpelling Rule 1): MOTHER and FATHER, the
    hand drawn beside the face, touch the chin or forehead with the thumb from that side, the
    hand beside the face, not in front of it; CUSTODY's hand beside the face touches the cheek
    from beside it.  ``mirror`` (a left-handed signer) swaps the sides, of the hand and of a
    cheek read from the page.  None for any other hand or site: the reading's site is touched
    as it is."""
    heads = tuple(s for s in symbols if s.kind == "head" and _is_head_circle(s))
    if (site not in FACE_FROM_THE_SIDE and site not in CHEEKS and site not in EARS_FROM_ABOVE
            and site not in FROM_BELOW_BESIDE) or not heads:
        return None
    frame = near_head(_head_frame(heads[0], (), heads), hand.centre)
    sides = _written_sides(hand.centre, frame, False)
    if site in EARS_FROM_ABOVE:
        return EARS_FROM_ABOVE[site] if "above" in sides else None
    beside = sorted(sides & {"left", "right"})
    if not beside or ("below" in sides) != (site in FROM_BELOW_BESIDE):
        return None
    side = beside[0]
    if mirror:
        side = {"left": "right", "right": "left"}[side]
        site = {"r_cheek": "l_cheek", "l_cheek": "r_cheek"}.get(site, site)
    if site in CHEEKS:
        return f"{site}_side" if CHEEKS[site] == side else None
    return f"{side[0]}_{site}_side"


def _shift(position, dx_units: float, dy_units: float, forward: float):
    """Move a body point by a page offset (right on the page = -X, down = -Y) and forward."""
    return (round(position[0] - dx_units * METRES_PER_UNIT, 4),
            round(position[1] - dy_units * METRES_PER_UNIT, 4),
            round(position[2] + forward, 4))


def _written_sides(centre: tuple[float, float], frame: Frame, mirror: bool) -> frozenset[str]:
    """The sides of the head circle a symbol's centre is written on: "left" and "right" of the
    page (swapped for a mirrored signer), "above", "below"."""
    (left, right), (top, bottom) = frame.circle, frame.circle_y
    sides = set()
    if centre[0] < left:
        sides.add("right" if mirror else "left")
    elif centre[0] > right:
        sides.add("left" if mirror else "right")
    if centre[1] < top:
        sides.add("above")
    elif centre[1] > bottom:
        sides.add("below")
    return frozenset(sides)


def _clear_of_head(target, sides: frozenset[str], settings: ReadingSettings):
    """Keep a hand written outside the head circle on that side of the head: ``clear_of_head_m``
    below the chin (below the circle), above the eyes (above it; the skull base is at eye
    height), on the signer's left or right of the middle of the face (left or right of it on
    the page)."""
    chin, skull = _head_points()
    clear = settings.clear_of_head_m
    x, y, z = target
    if "left" in sides:  # the page's left is the signer's left, +X
        x = max(x, skull[0] + clear)
    if "right" in sides:
        x = min(x, skull[0] - clear)
    if "above" in sides:
        y = max(y, skull[1] + clear)
    if "below" in sides:
        y = min(y, chin[1] - clear)
    return (round(x, 4), round(y, 4), z)


@functools.cache
def _head_points() -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The bottom of the chin and the skull base on the default body."""
    centres = {j.name: j.center for j in load_skeleton().joints}
    return centres["chin_bottom"], centres["skullbase"]
