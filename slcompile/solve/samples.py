"""From a plan to hand samples: every moment at which a hand's pose is solved.

Each hand of each phase gives samples at fractions of the phase (one for a hold; for a stroke,
``passes x keys per pass``, eased by the minimum-jerk profile within each pass, except a shake in
place, which keeps one pace and has a key on each of its extremes).  A sample says where the
hand point should be (a site, an offset), how the hand is turned (palm normal, finger
direction, an extra turn) and shaped (handshape, curl).  Alternating strokes of two hands are
offset by half a pass.  A run of strokes goes on from where the hold before it put the hand
(its point, and as a touch when it touched: :func:`stroke_start`), and a hand placed on the
other hand keeps its own way through space while both stroke (:func:`_other_hand_drifts`).
A twist or a shake turns the hand about the forearm's own axis (:func:`twist_axis`).
"""

from __future__ import annotations

import functools
from dataclasses import replace
from typing import NamedTuple, Sequence

import numpy as np

from slcompile.ir.plan import HandKey, HandPhase, Phase, Plan, Stroke, Vec3
from slcompile.solve.timing import minimum_jerk_at

STRAIGHT_KEYS = 4
CURVED_KEYS = 8
CLOSED_KEYS = 12
TWIST_ALONG = 0.7
"""A rotation arrow's line within 45 degrees of the fingers is the forearm's axis as it is
(:func:`twist_axis`)."""


class Sample(NamedTuple):
    """One pose of one hand to solve (a named tuple: the dev dictionary makes over 150,000,
    which a frozen dataclass took three times as long to build)."""

    phase: int
    fraction: float
    site: str
    offset: tuple[float, float, float]
    point: str
    palm_start: tuple[float, float, float]
    finger_start: tuple[float, float, float]
    palm: tuple[float, float, float]
    finger: tuple[float, float, float]
    blend: float
    """How far the hand has turned from its start orientation to ``palm``/``finger``."""
    handshape: str
    curl: float
    turn_axis: tuple[float, float, float]
    turn: float
    turn_toward: bool
    contact: bool
    stroke: bool = False
    """True for a sample along a stroke (it keeps the elbow of the stroke's start)."""
    travels: bool = False
    """True for a sample along a stroke whose path moves the hand (not only turns or shapes
    it in place): the hand's centre follows the path (:func:`.stroke_path.stroke_chain`)."""


@functools.lru_cache(maxsize=4096)
def keys_per_pass(stroke: Stroke) -> int:
    """Keys one pass of a stroke needs: few for a straight path, more for a curve or a
    loop."""
    if stroke.kind in ("finger", "keyframed") and len(stroke.path) <= 8:
        return max(2, len(stroke.path) - 1)
    path = np.asarray(stroke.path)
    if stroke.closed and np.ptp(path, axis=0).max() > 1e-6:
        return CLOSED_KEYS
    chord = path[-1] - path[0]
    length = np.linalg.norm(chord)
    if length < 1e-9:
        return STRAIGHT_KEYS if not stroke.turn else max(CURVED_KEYS, turn_keys(stroke.turn))
    off = np.linalg.norm(np.cross(path - path[0], chord / length), axis=-1).max()
    return STRAIGHT_KEYS if off < 0.05 * length else CURVED_KEYS


def turn_keys(turn: tuple[float, ...]) -> int:
    """Keys a turn in place needs to reach each of its extremes (a shake turns back and forth
    several times in one pass): one at every extreme and one between each two."""
    return 2 * turn_extremes(turn)


@functools.lru_cache(maxsize=1024)
def turn_extremes(turn: tuple[float, ...]) -> int:
    """How many times a turn profile changes its sense (its inner extremes)."""
    steps = np.sign(np.diff(np.asarray(turn, float)))
    steps = steps[steps != 0]
    return int(np.count_nonzero(steps[1:] != steps[:-1]))


@functools.lru_cache(maxsize=4096)
def steady(stroke: Stroke) -> bool:
    """A stroke that only turns the hand back and forth in place (a shake): it keeps one
    pace through its pass, since the minimum-jerk easing of a reach would crowd its
    swings into the middle of the pass and leave the first and last ones barely moving."""
    return (bool(stroke.turn) and turn_extremes(stroke.turn) >= 2
            and not np.any(np.asarray(stroke.path, float)))


def phase_keys(phase: Phase) -> int:
    """How many samples the phase's strokes need (the same for every hand of the phase)."""
    counts = [keys_per_pass(h.stroke) * h.stroke.repetition for _, h in phase.hands
              if h.stroke is not None]
    return max(counts, default=1)


def plan_samples(plan: Plan, side: str) -> list[Sample]:
    """The samples of one hand over the whole plan, in time order."""
    found: list[Sample] = []
    previous: HandKey | None = None
    held: HandKey | None = None
    drifts = _other_hand_drifts(plan, side)
    for index, phase in enumerate(plan.phases):
        hand = phase.hand(side)
        if hand is None:
            continue
        drift = drifts[index]
        if hand.stroke is None:
            key = _shifted(hand.key, drift)
            found.append(_at_key(index, 1.0, key, key, 1.0, hand.symbols))
            held = hand.key
        else:
            start = _shifted(stroke_start(previous or hand.key, held), drift)
            count = phase_keys(phase)
            found.extend(_on_stroke(index, count, hand, start, _lag(plan, phase, side)))
        previous = hand.key
    return found


def _other_hand_drifts(plan: Plan, side: str) -> list[tuple[float, float, float]]:
    """Per phase, how far the other hand has moved on strokes of its own made together with
    this hand's strokes while this hand is placed on it (``site`` ``other_hand``), summed since
    it was last placed anywhere else.

    A place on the other hand is solved against the other hand as it is posed at the end of the
    phase (:mod:`.reach`), and the plan's offsets there count this hand's own strokes only; when
    both hands stroke at once (two hands moving apart, say) each arrow is its own hand's way
    through space, so the other hand's travel is taken off, or the two travels would cancel.
    A hand with no stroke of its own while the other strokes keeps its place on it (carried),
    and a touch is placed where it is written (the sum starts again after it).

    Vectors are tuples of floats here (a sign has a few phases: numpy would cost more per call
    than the arithmetic)."""
    other = "left" if side == "right" else "right"
    total = _NOWHERE
    found: list[tuple[float, float, float]] = []
    before: HandKey | None = None   # this hand's key at the end of the previous phase
    other_before: HandKey | None = None
    other_end: tuple[str, Vec3] | None = None   # where the other hand's last sample is
    for phase in plan.phases:
        hand, moved = phase.hand(side), phase.hand(other)
        drift = total
        end = None if moved is None else _sampled_end(other_before, moved)
        if hand is not None:
            site = (before or hand.key).site if hand.stroke is not None else hand.key.site
            if site != "other_hand" or (hand.stroke is None and hand.key.contact is not None):
                total = drift = _NOWHERE   # placed anew: a touch is placed where it is
            elif hand.stroke is not None and moved is not None and moved.stroke is not None:
                assert end is not None
                total = drift = _plus(total, _travel(other_end, end, moved.stroke))
            if hand.key.contact is not None:
                total = _NOWHERE
            before = hand.key
        if moved is not None:
            other_before, other_end = moved.key, end
        found.append(drift)
    return found


_NOWHERE = (0.0, 0.0, 0.0)


def _floats(v) -> Vec3:
    return float(v[0]), float(v[1]), float(v[2])


def _plus(a: Vec3, b: Vec3) -> Vec3:
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def _sampled_end(before: HandKey | None, hand: HandPhase) -> tuple[str, Vec3]:
    """Where a hand's last sample of a phase is (site, offset): its key for a hold, the end of
    its stroke from where the stroke starts (:func:`plan_samples`) for a stroke."""
    if hand.stroke is None:
        return hand.key.site, _floats(hand.key.offset)
    start = before or hand.key
    return start.site, _plus(_floats(start.offset), _stroke_end(hand.stroke))


def _travel(before: tuple[str, Vec3] | None, end: tuple[str, Vec3], stroke: Stroke) -> Vec3:
    """How far a hand's stroke moves it in space, as it is sampled: from its last sample of
    the phase before (``before``) to its last of this one (``end``), both (site, offset), or
    the stroke's own end where the two are not on one site.  The sampled end, not the change
    of the hand's key: a stroke starts from the key before it, and a key that does not count
    the stroke's travel (hands that keep meeting at one place as they move apart again and
    again, TO BOAST) brings the hand back before its next stroke."""
    if before is not None and before[0] == end[0] != "other_hand":
        (ax, ay, az), (bx, by, bz) = end[1], before[1]
        return ax - bx, ay - by, az - bz
    return _stroke_end(stroke)


def _stroke_end(stroke: Stroke) -> Vec3:
    """Where a stroke's last sample is from where it starts (an even count of back-and-forth
    passes ends where it began)."""
    return _floats(stroke.path[-1]) if stroke.closed or stroke.repetition % 2 else _NOWHERE


def _shifted(key: HandKey, drift: tuple[float, float, float]) -> HandKey:
    """The key with its place on the other hand moved by ``-drift``."""
    if key.site != "other_hand" or not any(drift):
        return key
    return replace(key, offset=tuple(float(o - d) for o, d in zip(key.offset, drift)))


def stroke_start(previous: HandKey, held: HandKey | None) -> HandKey:
    """Where a stroke starts from: the previous phase's key, placed the way the hold that
    began the run of strokes was (its hand point, and as a touch when it touches).

    A stroke's path is the offset of one hand point from where the hand was; a touch places
    the hand by its touching point, just outside the surface, and the key that ends a stroke
    names the palm, so taking the previous key's point as it stands would make the hand jump
    at every stroke (up to the length of the hand) before it moves the way the arrow points.
    """
    if held is None or held.site != previous.site:
        return previous
    if previous.point == held.point and previous.contact == held.contact:
        return previous
    return HandKey(site=previous.site, offset=previous.offset, palm=previous.palm,
                   finger=previous.finger, handshape=previous.handshape, point=held.point,
                   contact=held.contact)


def _lag(plan: Plan, phase: Phase, side: str) -> float:
    """-1 for the leading hand, +1 for the lagging one of alternating two-handed strokes."""
    strokes = [h.stroke for _, h in phase.hands if h.stroke is not None]
    if len(strokes) < 2 or not all(s.alternating for s in strokes):
        return 0.0
    return 1.0 if side == plan.hands[-1] else -1.0


def _at_key(phase: int, fraction: float, key: HandKey, start: HandKey, blend: float,
            symbols) -> Sample:
    return Sample(phase=phase, fraction=fraction, site=key.site, offset=key.offset,
                  point=key.point, palm_start=start.palm, finger_start=start.finger,
                  palm=key.palm, finger=key.finger, blend=blend, handshape=key.handshape,
                  curl=0.0, turn_axis=(0.0, 0.0, 0.0), turn=0.0, turn_toward=False,
                  contact=key.contact is not None)


def _on_stroke(phase: int, count: int, hand: HandPhase, start: HandKey, lag: float
               ) -> list[Sample]:
    """The ``count`` samples of a stroke, at fractions 1/count .. 1 of its phase (in plain
    floats: a stroke has a few samples, for which numpy's calls cost more than the sums)."""
    stroke = hand.stroke
    assert stroke is not None
    passes = stroke.repetition
    fractions = [k / count for k in range(1, count + 1)]
    if lag:  # alternating: the two hands half a pass apart, both ending with the phase
        stretch, behind = 1.0 + 0.5 / passes, (0.5 / passes if lag > 0 else 0.0)
        used = [min(max(f * stretch - behind, 0.0), 1.0) for f in fractions]
    else:
        used = fractions
    positions = [u * passes for u in used]
    eased = not steady(stroke)
    ways = []  # how far along the path each sample is, back and forth pass by pass
    for position in positions:
        done = min(int(position), passes - 1)
        within = position - done
        if eased:
            within = minimum_jerk_at(within)
        ways.append(within if stroke.closed or done % 2 == 0 else 1.0 - within)
    offsets = [tuple(o + v for o, v in zip(start.offset, point))
               for point in _along(stroke.path, ways)]
    curls = [c for (c,) in _along([(c,) for c in stroke.fingers], ways)] if stroke.fingers \
        else [0.0] * count
    turns = [t for (t,) in _along([(t,) for t in stroke.turn], ways)] if stroke.turn \
        else [0.0] * count
    blends = [min(1.0, p) for p in positions] if passes == 1 else used
    key = hand.key
    travels = any(max(along) - min(along) > 1e-6 for along in zip(*stroke.path))
    axis = twist_axis(stroke, start.finger)
    return [Sample(phase=phase, fraction=f, site=start.site, offset=offset,
                   point=start.point, palm_start=start.palm, finger_start=start.finger,
                   palm=key.palm, finger=key.finger, blend=blend,
                   handshape=key.handshape if u >= 0.5 else start.handshape, curl=curl,
                   turn_axis=axis, turn=turn, turn_toward=stroke.turn_toward,
                   contact=start.contact is not None, stroke=True, travels=travels)
            for f, u, offset, curl, turn, blend in zip(fractions, used, offsets, curls, turns,
                                                        blends)]


def twist_axis(stroke: Stroke, finger: tuple[float, float, float]
               ) -> tuple[float, float, float]:
    """The axis a stroke turns the hand about: for a twist or a shake (a rotation arrow: its
    line is drawn along the forearm and its arc is the forearm's turn, Lessons in
    SignWriting) the forearm's own axis.  Where the line runs along the hand's ``finger``
    direction as the stroke starts (within 45 degrees) it is that axis as drawn; where the
    hand is written across it (fingers up, a floor-plane rotation) the forearm runs along
    the fingers, and the hand turns about them the same way as about the line: turned about
    the line itself it would have to swing sideways at the wrist, which the wrist's limits
    all but forbid (the hand barely turns).  A flex keeps the arrow's direction (the fingers
    bend toward it)."""
    drawn = np.asarray(stroke.turn_axis, float)
    along = np.asarray(finger, float)
    if stroke.turn_toward or not stroke.turn or not drawn.any() or not along.any():
        return stroke.turn_axis
    along = along / np.linalg.norm(along)
    agree = float(drawn @ along) / float(np.linalg.norm(drawn))
    if abs(agree) >= TWIST_ALONG:
        return stroke.turn_axis
    sense = -1.0 if agree < 0.0 else 1.0
    return tuple(float(x) for x in sense * along)


def _along(values: Sequence[Sequence[float]], ways: list[float]) -> list[tuple[float, ...]]:
    """Linear interpolation of sampled values (n points of d) at parameters ``ways`` in
    [0, 1]: a point each."""
    if len(values) == 1:
        return [tuple(float(v) for v in values[0])] * len(ways)
    last = len(values) - 2
    out = []
    for way in ways:
        x = way * (last + 1)
        i = min(int(x), last)
        t = x - i
        out.append(tuple(a * (1 - t) + b * t for a, b in zip(values[i], values[i + 1])))
    return out
