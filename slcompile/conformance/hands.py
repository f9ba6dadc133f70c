"""Rules 1-4, the hand symbols judged at the holds that list them: :func:`rule_palm` (palm
facing), :func:`rule_fingers` (finger direction), :func:`rule_handshape` (finger curls, with
:data:`CURL_LIMITS` and :func:`finger_curls`) and :func:`rule_location` (beside, above or below
the head circle), with the loop they share (``_judge_hands``: where a hand symbol is judged and
by which hand) and the written directions of a hand symbol (:func:`finger_direction`,
:func:`side_view_axis`, :func:`hand_side`).
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Iterable

import numpy as np

from slcompile.conformance.tally import RuleResult
from slcompile.conformance.view import SignView, _angle, _unit, _vec, written_direction
from slcompile.ir.sign import Symbol
from slcompile.lexicon.handshapes import FINGERS, load_handshapes
from slcompile.lexicon.variants import standard_direction

COS45 = math.cos(math.radians(45))
HEAD_CIRCLE = "S2ff"
FACE_SYMBOLS = ("S300", "S36c")
"""The first and last bases of the face symbols (ISWA 2010 group 04, after the head circle
itself): those drawn in the head's box (``HEAD_BOX``) draw the head circle with their feature."""
HEAD_BOX = (36, 35)
_PALM_FACING = {0: ((0.0, 0.0, -1.0), "toward the signer (-Z)"),
                2: ((0.0, 0.0, 1.0), "away (+Z)"),
                3: ((0.0, 1.0, 0.0), "up (+Y)"),
                5: ((0.0, -1.0, 0.0), "down (-Y)")}


def hand_side(symbol: Symbol) -> str:
    """The hand a hand symbol shows when no segment says: rotations 0-7 right, 8-f left."""
    return "right" if symbol.rotation < 8 else "left"


def _hand_instances(view: SignView, index: int, symbol: Symbol) -> list[tuple[int, str]] | None:
    """(grid column, side) where a hand symbol is judged: the midpoint of every hold segment
    listing it; else the start of the first move segment listing it; else the midpoint of any
    segment listing it.  None when no segment lists it."""
    listing = view.listing(index)
    if not listing:
        return None
    fallback = [hand_side(symbol)]
    holds = [s for s in listing if s.kind == "hold"]
    moves = [s for s in listing if s.kind == "move"]
    if holds:
        picked = [((s.t0 + s.t1) / 2, s) for s in holds]
    elif moves:
        picked = [(moves[0].t0, moves[0])]
    else:
        picked = [((s.t0 + s.t1) / 2, s) for s in listing]
    out = []
    for t, s in picked:
        col = int(view.at(t)[0])
        out.extend((col, side) for side in view.sides(s, index, fallback)
                   if side in view.body.hand and "middle1" in view.body.hand[side])
    return out


def _hand_symbols(view: SignView) -> Iterable[tuple[int, Symbol]]:
    return ((i, s) for i, s in enumerate(view.symbols) if s.kind == "hand")


def _judge_hands(view: SignView, result: RuleResult, expected: Callable[[Symbol], str | None],
                 check: Callable[[Symbol, str, np.ndarray], tuple[bool, str]]) -> None:
    """The shared loop of rules 1-4: for each hand symbol that ``expected`` says is judged, run
    ``check`` at each of its instances; it passes when every instance passes."""
    for index, symbol in _hand_symbols(view):
        want = expected(symbol)
        if want is None:
            continue
        instances = _hand_instances(view, index, symbol)
        if instances is None:
            result.unrealised(view.name, index, symbol.key, want)
            continue
        if not instances:
            result.skip("no hand nodes")
            continue
        ok_all, worst = True, ""
        for col, side in instances:
            ok, measured = check(symbol, side, np.array([col]))
            if not ok and ok_all:
                ok_all, worst = False, f"{side}: {measured}"
        result.record(ok_all, view.name, index, symbol.key, worst, want)


def finger_direction(symbol: Symbol) -> np.ndarray:
    """The written finger direction of a hand symbol (wall plane for fills 0-2, floor 3-5)."""
    angle = standard_direction(symbol.key[5]).angle
    return written_direction(angle, "floor" if symbol.fill >= 3 else "wall")


def side_view_axis(symbol: Symbol) -> np.ndarray:
    """Where a side-view palm (fills 1 and 4) faces, up to its sign: across the written finger
    direction, in the plane of the writing (the wall for fill 1: Z x fingers, so fingers up ->
    +-X; the floor for fill 4: Y x fingers, so fingers away -> +-X)."""
    view_axis = np.array([0.0, 1.0, 0.0] if symbol.fill >= 3 else [0.0, 0.0, 1.0])
    return _unit(np.cross(view_axis, finger_direction(symbol)))


def rule_palm(view: SignView, result: RuleResult) -> None:
    """Rule 1: the palm normal within 45 degrees of the fill's facing (0 toward the signer,
    2 away, 3 up, 5 down); fills 1 and 4 (side views): sideways, |normal . axis| >= cos 45
    with the axis of :func:`side_view_axis` (X for fingers written up or away; turned with
    the written finger direction, so that a side view with the fingers across the page has
    the palm up or down)."""
    def expected(symbol: Symbol) -> str:
        if symbol.fill in _PALM_FACING:
            return f"palm {_PALM_FACING[symbol.fill][1]} within 45°"
        return f"palm sideways (|n·{_vec(side_view_axis(symbol))}| >= cos 45°)"

    def check(symbol: Symbol, side: str, cols: np.ndarray) -> tuple[bool, str]:
        palm = view.hand_axes(side, cols)[1][0]
        if symbol.fill in _PALM_FACING:
            angle = float(_angle(palm, np.array(_PALM_FACING[symbol.fill][0])))
            return angle <= 45.0, f"palm {_vec(palm)}, {angle:.0f}° off"
        along = abs(float(palm @ side_view_axis(symbol)))
        return along >= COS45 - 1e-9, f"palm {_vec(palm)}, |n·axis| = {along:.2f}"

    _judge_hands(view, result, expected, check)


def rule_fingers(view: SignView, result: RuleResult) -> None:
    """Rule 2: wrist -> knuckle (middle1) within 45 degrees of the written direction."""
    def expected(symbol: Symbol) -> str:
        return f"fingers {_vec(finger_direction(symbol))} within 45°"

    def check(symbol: Symbol, side: str, cols: np.ndarray) -> tuple[bool, str]:
        finger = view.hand_axes(side, cols)[0][0]
        angle = float(_angle(finger, finger_direction(symbol)))
        return angle <= 45.0, f"fingers {_vec(finger)}, {angle:.0f}° off"

    _judge_hands(view, result, expected, check)


CURL_LIMITS = {"extended": (None, 35.0), "closed": (70.0, None), "hooked": (30.0, None)}
"""Curl (degrees) each written finger state allows: (at least, at most)."""


@functools.cache
def _finger_states(base: str) -> dict[str, str]:
    """index..pinky -> "extended" (mcp, pip, dip all <= 20), "closed" (mcp + pip + dip >= 150,
    closing at the knuckle: mcp >= 45) or "hooked" (the same sum, the knuckle straighter: a
    claw or hook, whose tip comes back less far: 40 to 84 degrees of curl in the lexicon's own
    poses, where closed fingers have 81 to 135); other fingers are not judged."""
    shape = load_handshapes().get(base)
    if shape is None:
        return {}
    states = {}
    for name in FINGERS:
        f = shape.finger(name)
        if max(f.mcp, f.pip, f.dip) <= 20:
            states[name] = "extended"
        elif f.mcp + f.pip + f.dip >= 150:
            states[name] = "closed" if f.mcp >= 45 else "hooked"
    return states


def _curl_text(state: str) -> str:
    low, high = CURL_LIMITS[state]
    return f"<= {high:.0f}°" if high is not None else f">= {low:.0f}°"


def finger_curls(view: SignView, side: str, cols: np.ndarray) -> dict[str, np.ndarray]:
    """Finger -> curl (k,) in degrees: the angle between (tip - knuckle) and (knuckle - wrist),
    for index..pinky (fingers whose nodes the file lacks are left out)."""
    h = view.body.hand[side]
    wrist = view.point(h["wrist"], cols)
    curls = {}
    for finger in FINGERS:
        knuckle_node, tip_node = h.get(f"{finger}1"), h.get(f"{finger}_tip")
        if knuckle_node is not None and tip_node is not None:
            knuckle, tip = view.point(knuckle_node, cols), view.point(tip_node, cols)
            curls[finger] = _angle(_unit(tip - knuckle), _unit(knuckle - wrist))
    return curls


def rule_handshape(view: SignView, result: RuleResult) -> None:
    """Rule 3: each finger's curl, the angle between (tip - knuckle) and (knuckle - wrist):
    written extended -> <= 35 degrees, closed -> >= 70, hooked -> >= 30 (see
    :func:`_finger_states`); other fingers not judged.  A symbol passes when all its judged
    fingers pass."""
    def expected(symbol: Symbol) -> str | None:
        states = _finger_states(symbol.base)
        if not states:
            return None
        return ", ".join(f"{f} {_curl_text(s)}" for f, s in states.items())

    def check(symbol: Symbol, side: str, cols: np.ndarray) -> tuple[bool, str]:
        curls = finger_curls(view, side, cols)
        bad = []
        for finger, state in _finger_states(symbol.base).items():
            if finger not in curls:
                bad.append(f"{finger} missing")
                continue
            curl = float(curls[finger][0])
            low, high = CURL_LIMITS[state]
            if (high is not None and curl > high) or (low is not None and curl < low):
                bad.append(f"{finger} {curl:.0f}°")
        return not bad, "curl " + ", ".join(bad)

    _judge_hands(view, result, expected, check)


def draws_head(symbol: Symbol) -> bool:
    """Whether ``symbol`` draws the head circle: the head (S2ff), or a face symbol drawn in the
    head's box (eyebrows, eyes, mouth...; not the head movements, whose arrows widen it)."""
    if symbol.base == HEAD_CIRCLE:
        return True
    return FACE_SYMBOLS[0] <= symbol.base <= FACE_SYMBOLS[1] and symbol.size == HEAD_BOX


def rule_location(view: SignView, result: RuleResult) -> None:
    """Rule 4: a hand written beside, above or below the head circle (S2ff, or a face symbol
    drawn with it: :func:`draws_head`) is on that side of the head: left of it on the page ->
    avatar +X of skullbase; right -> -X; above -> above skullbase; below the circle -> below
    the chin (``chin_bottom``, else skullbase y - 0.1).
    A sign that draws the head more than once (a compound written as a row of faces, a face
    drawn again as it changes) has each hand judged against the circle nearest it (centre to
    centre; ties: the first written)."""
    heads = [s for s in view.symbols if draws_head(s)]
    skull = view.body.spine.get("skullbase")
    if not heads or skull is None:
        return

    def directions(symbol: Symbol) -> list[str]:
        cx, cy = symbol.centre
        head = min(heads, key=lambda h: math.dist(h.centre, symbol.centre))
        hx, hy = head.x, head.y
        hw, hh = head.size
        out = []
        if cx < hx:
            out.append("+X")
        elif cx > hx + hw:
            out.append("-X")
        if cy < hy:
            out.append("above")
        elif cy > hy + hh:
            out.append("below")
        return out

    def expected(symbol: Symbol) -> str | None:
        found = directions(symbol)
        if not found:
            result.skip("over the head")
            return None
        return "hand " + ", ".join({"+X": "at +X of skullbase", "-X": "at -X of skullbase",
                                    "above": "above skullbase",
                                    "below": "below the chin"}[d] for d in found)

    def check(symbol: Symbol, side: str, cols: np.ndarray) -> tuple[bool, str]:
        hand = view.hand_point(side, cols)[0]
        skull_p = view.point(skull, cols)[0]
        chin = view.body.spine.get("chin_bottom")
        chin_y = view.point(chin, cols)[0][1] if chin is not None else skull_p[1] - 0.1
        bad = []
        for d in directions(symbol):
            if d == "+X" and not hand[0] > skull_p[0]:
                bad.append(f"x {hand[0] - skull_p[0]:+.3f} m from skullbase")
            elif d == "-X" and not hand[0] < skull_p[0]:
                bad.append(f"x {hand[0] - skull_p[0]:+.3f} m from skullbase")
            elif d == "above" and not hand[1] > skull_p[1]:
                bad.append(f"y {hand[1] - skull_p[1]:+.3f} m from skullbase")
            elif d == "below" and not hand[1] < chin_y:
                bad.append(f"y {hand[1] - chin_y:+.3f} m from the chin")
        return not bad, "; ".join(bad)

    _judge_hands(view, result, expected, check)
