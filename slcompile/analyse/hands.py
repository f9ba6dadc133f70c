"""Reading hand symbols: which hand each one is, its configuration, and the order of a hand
written more than once.

Rules (each documented in ``lexicon/README-reading.md``):

* **Side.** Rotations 0-7 are the right hand, 8-f the left (signwriting-notes §4.1, §4.3: 86% of
  the dev dictionary's two-hand signs agree); ``left_handed`` swaps them.
* **Two hands of one half.** When every hand symbol is of one half and two of them stand apart
  (their boxes do not overlap horizontally) and the temporal prefix does not put a movement
  between them, they are two hands, the one further right on the page the right hand, when an
  arrow moves the other hand (confirmed) or they are the same symbol (warning SW304, a guess);
  two different shapes with no arrow are one hand changing shape.  Before that, of two
  different shapes one written with its fingers straight out from its own half (rotation 6 of
  a right-hand symbol, e of a left-hand one) is the other hand drawn unmirrored (a base hand
  across the body: THREE-WEEKS, SOCCER), unless the prefix puts a movement between them
  (warning SW304).
* **One shape drawn unmirrored for both hands.** A hand with two or more symbols more than the
  other hand, two of them the same shape side by side (one height, apart, nothing of that hand
  written or listed in the prefix between them), gives the copy nearer the other hand's
  symbols to the other hand.
* **A hand written more than once** is one hand changing: the temporal prefix orders the
  symbols (a shape written twice takes the places the prefix gives its key in turn); without it,
  their positions along the hand's arrow do; without an arrow, the writing order does (warning
  SW302).  Written three or more times, each shape is held in a step of its own, between the
  movements the prefix puts before and after it (without the prefix, after all of them).
* **Orientation.** The fill gives the plane (0-2 wall, 3-5 floor) and what the reader sees
  (palm, side, back); the rotation the finger direction, 45 degrees a step counter-clockwise,
  8-f mirrored (clockwise).
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import NamedTuple

from slcompile import errors
from slcompile.errors import Diagnostic
from slcompile.ir.phonology import HandConfiguration, Side, Vec3
from slcompile.ir.sign import Sign, Symbol
from slcompile.lexicon.handshapes import load_handshapes

FACINGS = ("palm", "side", "back")


class HandSymbol(NamedTuple):
    index: int
    symbol: Symbol
    side: Side


def side_of(symbol: Symbol, left_handed: bool) -> Side:
    side = Side.RIGHT if symbol.rotation < 8 else Side.LEFT
    return side.other if left_handed else side


def page_angle(rotation: int) -> int:
    """Written direction in degrees counter-clockwise from the top of the page; rotations 8-f
    are the mirror images of 0-7 and turn clockwise."""
    return rotation * 45 if rotation < 8 else (-(rotation - 8) * 45) % 360


def direction_on(plane: str, angle: int) -> Vec3:
    """Avatar-space unit vector of a page direction: in the wall plane the top of the page is up,
    in the floor plane it is away from the signer (+Z); the page's left is the signer's left
    (+X)."""
    sin, cos = EIGHT_DIRECTIONS.get(angle) or _sin_cos(angle)
    return (sin, cos, 0.0) if plane == "wall" else (sin, 0.0, cos)


def _sin_cos(angle: int) -> tuple[float, float]:
    """Sine and cosine of a page angle, rounded so that right angles give exact 0 and 1."""
    sin, cos = math.sin(math.radians(angle)), math.cos(math.radians(angle))
    return round(sin, 12) + 0.0, round(cos, 12) + 0.0


EIGHT_DIRECTIONS = MappingProxyType({angle: _sin_cos(angle) for angle in range(0, 360, 45)})
""":func:`_sin_cos` of the eight directions a rotation writes (nearly every hand and arrow is
one of them), worked out once."""


def configuration(index: int, symbol: Symbol, side: Side,
                  side_view_palm: str = "midline") -> HandConfiguration:
    fill, rotation, base = symbol.fill, symbol.rotation, symbol.base
    plane = "wall" if fill < 3 else "floor"
    facing = FACINGS[fill % 3]
    angle = page_angle(rotation)
    fingers = direction_on(plane, angle)
    normal, palm = _palm(plane, facing, fingers, side, side_view_palm == "outward")
    return HandConfiguration(handshape=base, plane=plane, facing=facing, palm=palm,
                             palm_normal=normal, finger_angle=angle, finger_direction=fingers,
                             mirrored=rotation >= 8, symbol=index,
                             fingers=finger_configuration(base))


def finger_configuration(base: str) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """The handshape lexicon's finger and thumb angles of a hand base."""
    shape = load_handshapes()[base]
    index, middle, ring, pinky, thumb = (shape.index, shape.middle, shape.ring, shape.pinky,
                                         shape.thumb)
    return (("index", (index.mcp, index.pip, index.dip, index.spread)),
            ("middle", (middle.mcp, middle.pip, middle.dip, middle.spread)),
            ("ring", (ring.mcp, ring.pip, ring.dip, ring.spread)),
            ("pinky", (pinky.mcp, pinky.pip, pinky.dip, pinky.spread)),
            ("thumb", (thumb.cmc_flex, thumb.cmc_abd, thumb.cmc_rot, thumb.mcp, thumb.ip)))


def _palm(plane: str, facing: str, fingers: Vec3, side: Side,
          outward: bool) -> tuple[Vec3, str]:
    """Palm normal and its name.  Wall plane: the reader (the signer, writing expressively)
    sees the palm (it faces the signer, -Z), the back (the palm faces away, +Z) or the side.
    Floor plane: palm up (+Y), palm down (-Y) or the side.  A side view turns the palm toward the
    body's midline: +X for the right hand, -X for the left (the setting ``side_view_palm``)."""
    if facing != "side":
        if plane == "wall":
            return ((0.0, 0.0, -1.0), "toward the signer") if facing == "palm" else (
                (0.0, 0.0, 1.0), "away from the signer")
        return ((0.0, 1.0, 0.0), "up") if facing == "palm" else ((0.0, -1.0, 0.0), "down")
    axis = (0.0, 0.0, 1.0) if plane == "wall" else (0.0, 1.0, 0.0)
    normal = _cross(axis, fingers) if plane == "floor" else _cross(fingers, axis)
    if (side is Side.LEFT) != outward:
        normal = tuple(-v for v in normal)
    names = {1.0: "to the signer's left", -1.0: "to the signer's right"}
    name = names.get(round(normal[0]), "up" if normal[1] > 0.5 else "down")
    x, y, z = normal
    return (round(x, 12) + 0.0, round(y, 12) + 0.0, round(z, 12) + 0.0), name


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def assign_hands(sign: Sign, symbols: tuple[Symbol, ...], left_handed: bool, entry: int | None,
                 arrows_for: frozenset[Side] = frozenset()
                 ) -> tuple[dict[Side, list[HandSymbol]], list[Diagnostic]]:
    """Group the hand symbols by hand.  ``arrows_for`` are the hands that arrows say move."""
    hands = [HandSymbol(i, s, side_of(s, left_handed)) for i, s in enumerate(symbols)
             if s.kind == "hand"]
    found: list[Diagnostic] = []
    by_side: dict[Side, list[HandSymbol]] = {Side.RIGHT: [], Side.LEFT: []}
    for hand in hands:
        by_side[hand.side].append(hand)
    for side in (Side.RIGHT, Side.LEFT):
        one_half = by_side[side]
        if len(one_half) != 2 or by_side[side.other]:
            continue
        confirmed = side.other in arrows_for  # an arrow moves the hand not written
        if confirmed and not _apart(*one_half):  # stacked: the prefix lists the dominant first
            prefix = sign.sequence_keys
            first, second = sorted(one_half, key=lambda h: (
                prefix.index(h.symbol.key) if h.symbol.key in prefix else len(prefix), h.index))
            dominant, other = (first, second) if not left_handed else (second, first)
            by_side = {side: [dominant._replace(side=side)],
                       side.other: [other._replace(side=side.other)]}
            break
        if _prefix_moves_between(sign, one_half):
            continue
        across = [h for h in one_half if _points_outward(h.symbol)]
        if len(across) == 1 and one_half[0].symbol.base != one_half[1].symbol.base:
            # one of two shapes written pointing straight out from its own side: a base hand
            # across the body, the other hand's, drawn unmirrored (on the page also beside the
            # other shape on its own side: 6 more finger directions read on the dev dictionary
            # than when kept to the other hand's side)
            (crossing,) = across
            own = one_half[0] if one_half[1] is crossing else one_half[1]
            by_side = {side: [own], side.other: [crossing._replace(side=side.other)]}
            found.append(errors.warning(
                "SW304", f"a {side.value}-hand symbol points straight out from its side beside "
                "another shape: read as the other hand, drawn unmirrored", crossing.symbol.span,
                "write the other hand with a mirrored symbol", entry))
            break
        if not _apart(*one_half):
            continue
        changing = one_half[0].symbol.key != one_half[1].symbol.key and not arrows_for
        if changing:  # two different shapes and nothing moving: one hand, shape by shape
            continue
        right, left = sorted(one_half, key=lambda h: -h.symbol.centre[0])
        if left_handed:
            right, left = left, right
        by_side = {Side.RIGHT: [right._replace(side=Side.RIGHT)],
                   Side.LEFT: [left._replace(side=Side.LEFT)]}
        if not confirmed:
            found.append(errors.warning(
                "SW304", f"two {side.value}-hand symbols stand apart: read as two hands, the "
                "one further right as the right hand", left.symbol.span,
                "write the left hand with a rotation 8-f (a mirrored symbol)", entry))
        break
    return _balance(sign, by_side), found


def _balance(sign: Sign, by_side: dict[Side, list[HandSymbol]]) -> dict[Side, list[HandSymbol]]:
    """A hand given two or more symbols more than the other, two of them the same shape side
    by side (at one height, standing apart, no movement between them in the prefix): the
    writer drew both hands with that unmirrored symbol (two fists that open into a mirrored
    pair of 5s, MANY); not when the prefix lists another shape between them, or another of
    the hand's symbols is written between them on their line (one hand fingerspelling).  The
    copy nearer the other hand's symbols is the other hand's."""
    for side in (Side.RIGHT, Side.LEFT):
        more, fewer = by_side[side], by_side[side.other]
        if not fewer or len(more) < len(fewer) + 2:
            continue
        others_x = sum(h.symbol.centre[0] for h in fewer) / len(fewer)
        pairs = [(a, b) for i, a in enumerate(more) for b in more[i + 1:]
                 if a.symbol.key == b.symbol.key and _apart(a, b) and _level(a, b)
                 and not _prefix_moves_between(sign, [a, b])
                 and not _prefix_shapes_between(sign, a.symbol.key)
                 and not _written_between(a, b, more)]
        if len(pairs) != 1:  # none, or several: nothing says which
            continue
        moved = min(pairs[0], key=lambda h: abs(h.symbol.centre[0] - others_x))
        return {side: [h for h in more if h is not moved],
                side.other: sorted(fewer + [moved._replace(side=side.other)],
                                   key=lambda h: h.index)}
    return by_side


def _prefix_shapes_between(sign: Sign, key: str) -> bool:
    """The temporal prefix lists another hand shape between the first two places of ``key``:
    the copies are one hand's shapes in turn (fingerspelling), not two hands' at once."""
    prefix = sign.sequence_keys
    places = [i for i, k in enumerate(prefix) if k == key]
    return len(places) >= 2 and any(
        "S100" <= k[:4] <= "S204" for k in prefix[places[0] + 1:places[1]])


def _written_between(a: HandSymbol, b: HandSymbol, hand: list[HandSymbol]) -> bool:
    """Another symbol of the hand stands between ``a`` and ``b`` on their line: a row of
    shapes written one after another (fingerspelling with no prefix)."""
    low, high = sorted((a.symbol.centre[0], b.symbol.centre[0]))
    return any(low < h.symbol.centre[0] < high and _level(h, a) for h in hand
               if h is not a and h is not b)


def _level(a: HandSymbol, b: HandSymbol) -> bool:
    """Centres at one height: less than half the taller symbol apart."""
    return abs(a.symbol.centre[1] - b.symbol.centre[1]) * 2 < max(a.symbol.size[1],
                                                                  b.symbol.size[1])


def order_hand(sign: Sign, hands: list[HandSymbol], arrow_angle: int | None,
               entry: int | None) -> tuple[list[HandSymbol], list[Diagnostic]]:
    """The symbols of one hand in time order (see the module rules)."""
    if len(hands) < 2:
        return hands, []
    along = hands
    if arrow_angle is not None:
        dx = -math.sin(math.radians(arrow_angle))  # page x grows to the right
        dy = -math.cos(math.radians(arrow_angle))  # page y grows down
        along = sorted(hands, key=lambda h: h.symbol.centre[0] * dx + h.symbol.centre[1] * dy)
    # the prefix lists a shape written twice twice (fingerspelling): the copies take its places
    # in turn, in their order along the arrow (else the writing order)
    places = prefix_positions(sign, [h.index for h in along])
    if places is not None:
        return [h for _, h in sorted(zip(places, along), key=lambda pair: pair[0])], []
    if arrow_angle is not None:
        return along, []
    return hands, [errors.warning(
        "SW302", f"the {hands[0].side.value} hand is written {len(hands)} times with nothing to "
        "order them: read in writing order", hands[1].symbol.span,
        "give the sign a temporal prefix (A...) listing the handshapes in order", entry)]


def prefix_positions(sign: Sign, indices: list[int]) -> list[int] | None:
    """Where each of the symbols ``indices`` (in the order given) stands in the temporal
    prefix: the k-th symbol of a key takes that key's k-th place.  None when the prefix does
    not list them all."""
    prefix = sign.sequence_keys
    keys = sign.symbol_keys
    seen: dict[str, int] = {}
    found = []
    for index in indices:
        key = keys[index]
        places = [i for i, k in enumerate(prefix) if k == key]
        k = seen.get(key, 0)
        if k >= len(places):
            return None
        found.append(places[k])
        seen[key] = k + 1
    return found


def between_moves(sign: Sign, shapes: list[HandSymbol], moves: list[int]) -> list[int]:
    """For each middle shape of a hand written three or more times (``shapes`` in time order,
    the first and the last left out of the answer), how many of its movements (``moves``,
    symbol indices in the order they are made) come before it: as the temporal prefix places
    them (it lists beginning handshapes, then movements, then the next handshapes); without a
    prefix listing them all, every movement comes first."""
    middle = shapes[1:-1]
    places = prefix_positions(sign, [h.index for h in shapes] + list(moves))
    if places is None:
        return [len(moves)] * len(middle)
    shape_places, move_places = places[1:len(shapes) - 1], places[len(shapes):]
    done, out = 0, []
    for place in shape_places:  # time order: a later shape never comes before an earlier one
        done = max(done, sum(1 for m in move_places if m < place))
        out.append(done)
    return out


def _points_outward(symbol: Symbol) -> bool:
    """Fingers written straight out from the symbol's own half: rotation 6 of a right-hand
    symbol (to the signer's right), e of a left-hand one."""
    return symbol.rotation == (6 if symbol.rotation < 8 else 14)


def _apart(a: HandSymbol, b: HandSymbol) -> bool:
    (ax, _), (bx, _) = a.symbol.centre, b.symbol.centre
    return abs(ax - bx) * 2 >= a.symbol.size[0] + b.symbol.size[0]


def _prefix_moves_between(sign: Sign, hands: list[HandSymbol]) -> bool:
    """The temporal prefix lists a movement or contact between the two hand symbols (a copy
    of one shape takes that key's places in turn: ARIZONA's A, touch, down, arc, A)."""
    prefix = sign.sequence_keys
    where = prefix_positions(sign, [h.index for h in hands])
    if where is None or len(where) != 2:
        return False
    low, high = sorted(where)
    return any(key[:2] == "S2" and "S205" <= key[:4] <= "S2f6" for key in prefix[low:high])
