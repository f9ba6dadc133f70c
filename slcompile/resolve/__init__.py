"""Stage 3, resolve: a sign and its reading -> a :class:`~slcompile.ir.plan.Plan`.

A sign found in the whole-sign keyframe lexicon (``lexicon/signs/``, by FSW or gloss) takes its
hand-made plan; every other sign is composed from its phonemes here: one phase per step of the
reading, each hand keyed at every phase (holding still where it has nothing to do), strokes
from the movement symbols (:mod:`.paths`), contacts as the hand point that touches the site,
face, head and torso poses from the non-manual lexicon, speed and tension from the dynamics.
"""

from __future__ import annotations

from dataclasses import replace

from slcompile.analyse.placement import side_of_touch
from slcompile.ir.phonology import (Articulator, Contact, HandConfiguration, Reading, Segment,
                                    Side)
from slcompile.ir.plan import FacePose, HandKey, HandPhase, Phase, Plan, Stroke
from slcompile.ir.sign import Sign, Symbol
from slcompile.syntax.fsw import compose_sign
from slcompile.lexicon.handshapes import load_handshapes
from slcompile.lexicon.nonmanual import Dynamic, NonManualPose, load_nonmanual
from slcompile.lexicon.sites import load_sites
from slcompile.resolve.keyframes import SignKeyframes, load_keyframes
from slcompile.resolve.paths import stroke_of

FACE_ARTICULATORS = (Articulator.HEAD, Articulator.BROWS, Articulator.EYES, Articulator.CHEEKS,
                     Articulator.MOUTH, Articulator.TONGUE_JAW, Articulator.TORSO)
PULSING_ACTIONS = frozenset({"pulse", "oscillate", "circle"})
EXTENDED_DEGREES = 60.0
"""A finger whose mcp + pip + dip flexion is at most this counts as extended (contact point)."""
_HEAD_SITES = frozenset({"head_top", "forehead", "r_temple", "l_temple", "r_eye", "l_eye",
                         "nose", "r_cheek", "l_cheek", "mouth", "chin", "r_ear", "l_ear"})

__all__ = ["resolve", "SignKeyframes", "load_keyframes"]


def resolve(sign: Sign, reading: Reading, *, name: str, gloss: str | None = None,
            entry: str | int | None = None, keyframes: SignKeyframes | None = None) -> Plan:
    """The plan of one sign: from the keyframe lexicon when it has the sign, else composed."""
    keyframes = keyframes if keyframes is not None else load_keyframes()
    source = compose_sign(sign)
    found = keyframes.find(source, gloss)
    if found is not None:
        return replace(found, name=name, source=source, gloss=gloss, entry=entry,
                       phases=_written_symbols(found.phases, reading))
    return compose(sign, reading, name=name, gloss=gloss, entry=entry)


def _written_symbols(phases: tuple[Phase, ...], reading: Reading) -> tuple[Phase, ...]:
    """A keyframe plan's phases, each hand realising the symbols of the reading's step of the
    same number, where the hand's phases and the reading's steps that realise its symbols are
    as many (BYE's two phases for HELLO's hold and move); else it claims none of them."""
    out = [dict(phase.hands) for phase in phases]
    for side in {s for phase in phases for s, _ in phase.hands}:
        segments = reading.timeline(Side(side).articulator)
        steps = sorted({s.step for s in segments if s.symbols})
        mine = [i for i, phase in enumerate(phases) if phase.hand(side) is not None]
        if len(steps) != len(mine):
            continue
        for i, step in zip(mine, steps):
            symbols = tuple(sorted({k for s in segments if s.step == step for k in s.symbols}))
            out[i][side] = replace(out[i][side], symbols=symbols)
    return tuple(replace(phase, hands=tuple(hands.items())) for phase, hands in zip(phases, out))


def compose(sign: Sign, reading: Reading, *, name: str, gloss: str | None = None,
            entry: str | int | None = None) -> Plan:
    """The plan built from the reading's timelines."""
    steps = 1 + max((s.step for _, segments in reading.timelines for s in segments), default=0)
    keys = sign.symbol_keys
    # the symbols themselves (built at each access) only where a hand touches: _touched reads
    # where the hand is written
    touches = any(s.contact is not None for _, segments in reading.timelines for s in segments)
    written = sign.symbols if touches else ()
    per_side: dict[str, list[HandPhase]] = {}
    for side in (Side.RIGHT, Side.LEFT):
        segments = reading.timeline(side.articulator)
        if segments:
            per_side[side.value] = _hand_phases(keys, written, segments, steps,
                                                reading.left_handed)
    per_side = _contacts_between_hands(per_side)
    faces = _face_poses(reading, steps)
    phases = []
    for step in range(steps):
        hands = tuple((side, phases_[step]) for side, phases_ in per_side.items())
        moving = any(h.stroke is not None for _, h in hands) or any(
            f.pulses for f in faces.get(step, ()))
        phases.append(Phase(kind="move" if moving else "hold", hands=hands,
                            face=tuple(faces.get(step, ()))))
    speed, tense = _dynamics(keys, reading)
    return Plan(name=name, source=compose_sign(sign), phases=tuple(phases), gloss=gloss, entry=entry,
                speed=speed, tense=tense, hands=tuple(per_side))


# --- hands -----------------------------------------------------------------------------------

def _hand_phases(keys: tuple[str, ...], written: tuple[Symbol, ...],
                 segments: tuple[Segment, ...], steps: int,
                 left_handed: bool = False) -> list[HandPhase]:
    """One HandPhase per step: holds place the hand, moves carry it along a stroke, steps
    where the hand does nothing keep it where it is (``keys``: the sign's symbol keys;
    ``written``: its symbols, which a segment with a contact needs)."""
    sites = load_sites()
    by_step: dict[int, list[Segment]] = {}
    for segment in segments:
        by_step.setdefault(segment.step, []).append(segment)
    first = segments[0]
    assert first.hand is not None and first.location is not None
    config = first.hand
    site, offset = _site_offset(first.location.site, first.location.target, sites)
    key = _key(config, site, offset, _touched(written, first, left_handed))
    phases: list[HandPhase] = []
    for step in range(steps):
        here = by_step.get(step, [])
        moves = [s for s in here if s.kind == "move" and s.movement is not None]
        holds = [s for s in here if s.kind == "hold"]
        symbols = tuple(sorted({i for s in here for i in s.symbols}))
        if moves:
            upcoming = _next_config(segments, step) or config
            strokes = [stroke_of(m.movement, keys[m.movement.symbols[0]]) for m in moves]
            stroke = _combine(strokes)
            end = tuple(a + b for a, b in zip(key.offset, stroke.path[-1])) \
                if stroke.repetition % 2 == 1 or stroke.closed else key.offset
            config = upcoming
            key = _key(config, key.site, end, None)
            phases.append(HandPhase(key=key, stroke=stroke, symbols=symbols))
            continue
        for hold in holds:
            if hold.hand is not None:
                config = hold.hand
            if hold.location is not None:
                site, offset = _site_offset(hold.location.site, hold.location.target, sites)
            else:
                site, offset = key.site, key.offset
            key = _key(config, site, offset, _touched(written, hold, left_handed))
        phases.append(HandPhase(key=key, symbols=symbols))
    return phases


def _touched(symbols: tuple[Symbol, ...], segment: Segment,
             left_handed: bool = False) -> Contact | None:
    """The segment's contact, touching the side of a middle face site from the side of the
    head its hand is written on (:func:`slcompile.analyse.placement.side_of_touch`; the other
    side for a left-handed signer, whose sign is the mirror image) where the body has that
    site: the reading names the site written, the plan where the hand lands."""
    contact = segment.contact
    if contact is None:
        return None
    hands = [symbols[i] for i in segment.symbols if symbols[i].kind == "hand"]
    if not hands:
        return contact
    side_site = side_of_touch(symbols, hands[0], contact.site, mirror=left_handed)
    return replace(contact, site=side_site) if side_site in load_sites() else contact


def _combine(strokes: list[Stroke]) -> Stroke:
    """Two movement symbols for one hand in one step (a path with a finger motion, say) are
    done together: the first travelling path, with the others' turns and finger motions."""
    if len(strokes) == 1:
        return strokes[0]
    travelling = next((s for s in strokes if any(any(c) for c in s.path)), strokes[0])
    fingers = next((s.fingers for s in strokes if s.fingers), ())
    turn = next((s for s in strokes if s.turn), None)
    return replace(travelling, fingers=travelling.fingers or fingers,
                   turn=travelling.turn or (turn.turn if turn else ()),
                   turn_axis=travelling.turn_axis if travelling.turn else (
                       turn.turn_axis if turn else (0.0, 0.0, 0.0)),
                   turn_toward=travelling.turn_toward if travelling.turn else (
                       turn.turn_toward if turn else False))


def _next_config(segments: tuple[Segment, ...], step: int) -> HandConfiguration | None:
    later = [s for s in segments if s.step > step and s.kind == "hold" and s.hand is not None]
    return later[0].hand if later else None


def _site_offset(site: str, target, sites) -> tuple[str, tuple[float, float, float]]:
    if site not in sites:
        return "neutral", (0.0, 0.0, 0.0)
    if target is None:
        return site, (0.0, 0.0, 0.0)
    (x, y, z), (origin_x, origin_y, origin_z) = target, sites[site].position
    return site, (round(x - origin_x, 6), round(y - origin_y, 6), round(z - origin_z, 6))


def _key(config: HandConfiguration, site: str, offset, contact) -> HandKey:
    """The hand key of a configuration at a place; a contact puts the touching point of the
    hand on the contact's site (the analysis has already moved the hand there)."""
    point, kind = "palm", None
    if contact is not None:
        if contact.site == "other_hand" or contact.site in load_sites():
            site, offset = contact.site, (0.0, 0.0, 0.0)
        point = contact_point(config.handshape, contact.kind, contact.site)
        kind = contact.kind
    return HandKey(site=site, offset=tuple(offset), palm=config.palm_normal,
                   finger=config.finger_direction, handshape=config.handshape, point=point,
                   contact=kind)


def contact_point(handshape: str, kind: str, site: str) -> str:
    """Which point of the hand touches: the palm to grasp or to meet the other hand with a
    flat hand; the tip of a single extended finger (or of the thumb); the knuckles of a closed
    hand; the middle fingertip of a hand with several fingers out."""
    shape = load_handshapes()[handshape]
    fingers = {"index": shape.index, "middle": shape.middle, "ring": shape.ring,
               "pinky": shape.pinky}
    extended = [name for name, f in fingers.items() if f.mcp + f.pip + f.dip <= EXTENDED_DEGREES]
    if kind == "grasp":
        return "palm"
    if site == "other_hand" and len(extended) >= 3:
        return "palm"
    if len(extended) == 1:
        return extended[0] + "_tip"
    if not extended:
        thumb_out = shape.thumb.mcp + shape.thumb.ip <= 30 and shape.thumb.cmc_abd >= 30
        return "thumb_tip" if thumb_out else "knuckles"
    return "middle_tip" if site in _HEAD_SITES or site != "other_hand" else "palm"


def _contacts_between_hands(per_side: dict[str, list[HandPhase]]
                            ) -> dict[str, list[HandPhase]]:
    """When both hands would touch each other in the same phase, the non-dominant one (the
    second written) is the base and stays where it is written, for as long as it holds that
    touch.  A non-dominant hand that touches anew the dominant one, where that one only
    stays placed by it (since an earlier touch, through its strokes), keeps its touch: the
    dominant hand is solved first, the other then touches it where it is (RECTANGLE: the
    index fingers meet again at the end); making it the base dropped the contact written
    for it."""
    sides = list(per_side)
    if len(sides) < 2:
        # a contact with the other hand when there is none: touch the neutral space
        return {side: [replace(p, key=replace(p.key, site="neutral"))
                       if p.key.site == "other_hand" else p for p in phases]
                for side, phases in per_side.items()}
    first, second = per_side[sides[0]], per_side[sides[1]]
    fixed = []
    base = None   # the key of the base hand's touch while it holds it
    for a, b in zip(first, second):
        if b.key != base:
            base = None
        touches_anew = b.key.contact is not None and a.key.contact is None and base is None
        if a.key.site == "other_hand" and b.key.site == "other_hand" and not touches_anew:
            base = b.key
            b = replace(b, key=replace(b.key, site="neutral", point="palm", contact=None,
                                       offset=(0.0, 0.0, 0.0)))
        fixed.append(b)
    return {sides[0]: first, sides[1]: fixed}


# --- face, head, torso -----------------------------------------------------------------------

def _face_poses(reading: Reading, steps: int) -> dict[int, list[FacePose]]:
    lexicon = load_nonmanual()
    found: dict[int, list[FacePose]] = {}
    written = [articulator for articulator, _ in reading.timelines]
    for articulator in FACE_ARTICULATORS:
        if articulator not in written:  # most signs have hands alone
            continue
        for segment in reading.timeline(articulator):
            if segment.nonmanual is None:
                continue
            key = segment.nonmanual.key
            entry = lexicon.get(key[:4])
            if not isinstance(entry, NonManualPose):
                continue
            pose = entry.resolve(key[4], key[5])
            pulses = pose.count if entry.action.kind in PULSING_ACTIONS else 0
            found.setdefault(min(segment.step, steps - 1), []).append(FacePose(
                articulator=articulator.value, joints=tuple(sorted(pose.joints.items())),
                bones=tuple(sorted(pose.bones.items())), pulses=pulses,
                symbols=segment.symbols))
    return found


def _dynamics(keys: tuple[str, ...], reading: Reading) -> tuple[float, bool]:
    lexicon = load_nonmanual()
    speed, tense = 1.0, reading.dynamics.tense
    for index in reading.dynamics.symbols:
        key = keys[index]
        entry = lexicon.get(key[:4])
        if isinstance(entry, Dynamic):
            speed *= entry.speed_for(key[4])
            tense = tense or entry.tension >= 0.5
    return speed, tense
