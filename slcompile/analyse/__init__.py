"""Stage 2, analyse: :class:`~slcompile.ir.sign.Sign` -> :class:`~slcompile.ir.phonology.Reading`.

One pure function, :func:`analyse`, reads a sign box into per-articulator timelines.  The rules
live in the modules beside this one (``hands``, ``placement``, ``movement``) and are documented
with their sources in ``lexicon/README-reading.md``; what each symbol means comes from the
lexicon (``slcompile.lexicon``).
"""

from __future__ import annotations

import math
from dataclasses import replace

from slcompile import errors
from slcompile.analyse import hands as hand_rules
from slcompile.analyse import movement as move_rules
from slcompile.analyse.placement import (at_named_site, locate, reference_frame,
                                          written_point)
from slcompile.errors import Diagnostic
from slcompile.ir.phonology import (Articulator, Contact, Dynamics, NonManual, Reading,
                                    Segment, Side)
from slcompile.ir.sign import Sign
from slcompile.lexicon.settings import ReadingSettings, load_reading_settings
from slcompile.lexicon.sites import load_sites
from slcompile.lexicon.templates import Templates, load_templates

LANE_SHIFT = {"L": -1, "R": 1, "M": 0, "B": 0}


def analyse(sign: Sign, *, left_handed: bool = False, entry: int | None = None,
            templates: Templates | None = None, settings: ReadingSettings | None = None
            ) -> Reading:
    """Read one sign.  ``left_handed`` mirrors the signer (the left hand leads); ``templates``
    and ``settings`` default to the packaged lexicon's."""
    templates = templates or load_templates()
    settings = settings or load_reading_settings()
    sites = load_sites()
    symbols = sign.symbols
    found: list[Diagnostic] = []
    realised: set[int] = set()
    frame = reference_frame(symbols, settings)

    dynamics = _dynamics(symbols, templates, realised)
    by_side, problems = hand_rules.assign_hands(sign, symbols, left_handed, entry,
                                                _arrow_hands(symbols, templates, left_handed))
    found += problems

    moves, contacts, limbs, problems = move_rules.attach(symbols, templates, by_side, settings,
                                                         entry, left_handed)
    found += problems

    timelines: list[tuple[Articulator, tuple[Segment, ...]]] = []
    for side in (Side.RIGHT, Side.LEFT):
        if not by_side[side]:
            continue
        arrow = next((m for m in moves[side] if m.template.category == "path"), None)
        ordered, problems = hand_rules.order_hand(
            sign, by_side[side], hand_rules.page_angle(arrow.symbol.rotation) if arrow else None,
            entry)
        found += problems
        segments = _hand_timeline(sign, side, ordered, moves[side], contacts[side], by_side,
                                  frame, sites, settings, dynamics, left_handed, entry, found)
        if limbs[side]:  # the drawn arm carries this hand: kept with its first hold
            segments = (replace(segments[0], symbols=segments[0].symbols + tuple(limbs[side])),
                        *segments[1:])
            realised.update(limbs[side])
        realised.update(h.index for h in ordered)
        realised.update(m.index for m in moves[side] + contacts[side])
        timelines.append((side.articulator, segments))

    for articulator, segments in _nonmanual_timelines(symbols, templates, realised):
        timelines.append((articulator, segments))

    unrealised = tuple(i for i in range(len(symbols)) if i not in realised)
    warned = {d.span.start for d in found if d.span is not None}
    for index in unrealised:
        symbol = symbols[index]
        if symbol.span.start in warned:  # already reported with its reason
            continue
        found.append(errors.warning(
            "SW307", f"{symbol.key} ({symbol.info.iswa_name}) is not realised in the animation",
            symbol.span, "the lexicon has no reading for this symbol here", entry))
    refinements = tuple((key, *found_refinement) for key in sign.sequence_keys
                        if (found_refinement := templates.refinement(key)) is not None)
    timelines = _refine(timelines, refinements, sites, symbols, frame, settings, left_handed)
    return Reading(timelines=tuple(timelines), dynamics=dynamics,
                   lane_shift=LANE_SHIFT[sign.box], refinements=refinements,
                   unrealised=unrealised, diagnostics=tuple(found), left_handed=left_handed)


def _refine(timelines, refinements, sites, symbols, frame, settings, left_handed):
    """A detailed-location symbol that names a body site puts the first hand written there
    (on the side of the head it is written on: :func:`placement.at_named_site`)."""
    named = [_site_name(token) for _, _, tokens in refinements for token in tokens]
    site = next((name for name in named if name in sites), None)
    if site is None or not timelines or timelines[0][0] not in (Articulator.RIGHT_HAND,
                                                                 Articulator.LEFT_HAND):
        return timelines
    articulator, segments = timelines[0]
    first = segments[0]
    location = first.location and at_named_site(first.location, site,
                                                symbols[first.symbols[0]], frame, sites,
                                                settings, mirror=left_handed)
    return [(articulator, (replace(first, location=location), *segments[1:])), *timelines[1:]]


def _site_name(token: str) -> str:
    for word, prefix in (("left_", "l_"), ("right_", "r_")):
        if token.startswith(word):
            return prefix + token[len(word):]
    return token


def _arrow_hands(symbols, templates: Templates, left_handed: bool) -> frozenset[Side]:
    """The hands the arrowheads of the sign name (right, left or both)."""
    sides: set[Side] = set()
    for symbol in symbols:
        template = templates.movement(symbol.base) if symbol.kind == "movement" else None
        hand = template.hand(symbol.key[4]) if template and template.category == "path" else None
        if hand in ("right", "left"):
            sides.add(Side(hand) if not left_handed else Side(hand).other)
        elif hand == "both":
            sides.update((Side.RIGHT, Side.LEFT))
    return frozenset(sides)


def _dynamics(symbols, templates: Templates, realised: set[int]) -> Dynamics:
    marks: dict[str, bool] = {}
    indices = []
    for index, symbol in enumerate(symbols):
        found = templates.dynamic(symbol.base) if symbol.kind == "dynamic" else ()
        if found:
            marks.update(dict.fromkeys(found, True))
            indices.append(index)
            realised.add(index)
    return Dynamics(**marks, symbols=tuple(indices))


def _hand_timeline(sign, side, ordered, moves, contacts, by_side, frame, sites, settings,
                   dynamics, left_handed, entry, found) -> tuple[Segment, ...]:
    def configure(hand):
        return hand_rules.configuration(hand.index, hand.symbol, side, settings.side_view_palm)

    def place(hand):
        return locate(written_point(hand.symbol, frame), frame, sites, settings,
                      mirror=left_handed, side=side.value)

    def contact_of(attached):
        return _contact(attached, by_side, side, frame, sites, settings)

    start = ordered[0]
    config = configure(start)
    location = place(start)
    _check_reach(side, location, sites, settings, start.symbol, entry, found)
    contact_at_start = [c for c in contacts if not moves or _nearer_start(c, start, moves)]
    contact_at_end = [c for c in contacts if c not in contact_at_start]
    first_contact = contact_of(contact_at_start)
    segments = [Segment(kind="hold", step=0, hand=config,
                        location=_at_contact(location, first_contact, sites),
                        contact=first_contact,
                        symbols=(start.index,) + tuple(c.index for c in contact_at_start))]
    step = 1
    end = ordered[-1] if len(ordered) > 1 else None
    # a hand written three or more times: each middle shape is held in a step of its own,
    # between the movements the temporal prefix puts before and after it; against the head
    # circle, where it is written (a shape written below the circle is below the chin), in
    # open space where the hand is (shapes drawn apart only to be legible)
    middles = ordered[1:-1]
    moves_before = hand_rules.between_moves(sign, ordered, [m.index for m in moves]) \
        if middles else []
    for done in range(len(moves) + 1):
        for middle, before in zip(middles, moves_before):
            if before == done:
                segments.append(Segment(kind="hold", step=step, symbols=(middle.index,),
                                        hand=configure(middle),
                                        location=place(middle) if frame.kind == "head"
                                        else None))
                step += 1
        if done == len(moves):
            break
        attached = moves[done]
        movement = move_rules.movement_of(attached.index, attached.symbol, attached.template,
                                          attached.sides, dynamics.alternating)
        segments.append(Segment(kind="move", step=step, movement=movement,
                                symbols=(attached.index,)))
        step += 1
    if end is not None or contact_at_end or moves:
        end_config = configure(end) if end is not None else config
        end_location = place(end) if end is not None else None
        symbols = ((end.index,) if end else ()) + tuple(c.index for c in contact_at_end)
        last_contact = contact_of(contact_at_end)
        if last_contact is not None:
            end_location = _at_contact(end_location or location, last_contact, sites)
        segments.append(Segment(kind="hold", step=step, hand=end_config, location=end_location,
                                contact=last_contact, symbols=symbols))
    return tuple(segments)


def _nearer_start(contact, start, moves) -> bool:
    first = moves[0].symbol
    if moves[0].template.category != "path":
        return True
    to_start = math.dist(contact.symbol.centre, start.symbol.centre)
    to_end = math.dist(contact.symbol.centre, move_rules.arrow_end(first))
    return to_start <= to_end


def _contact(attached, by_side, side, frame, sites, settings) -> Contact | None:
    """The contact of a hold: its kind from the lexicon, its site from where the star is
    written (the other hand when that is as near as the touching hand, or no head is written;
    with neither head, trunk nor other hand written, the chest, where such signs touch)."""
    if not attached:
        return None
    first = attached[0]
    other = by_side[side.other]
    site = settings.neutral_contact_site if frame.kind == "neutral" else \
        locate(first.symbol.centre, frame, sites, settings).site
    if other:
        to_other = min(math.dist(first.symbol.centre, h.symbol.centre) for h in other)
        to_own = min(math.dist(first.symbol.centre, h.symbol.centre) for h in by_side[side])
        if frame.kind != "head" or to_other <= to_own + 10:
            site = "other_hand"
    return Contact(kind=first.template.contact, repeated=first.template.multiple, site=site,
                   symbols=tuple(a.index for a in attached))


def _at_contact(location, contact: Contact | None, sites):
    """A hand that touches a body site is at that site."""
    if contact is None or contact.site not in sites or location is None:
        return location
    return replace(location, site=contact.site, target=sites[contact.site].position,
                   near_site=True)


def _check_reach(side, location, sites, settings, symbol, entry, found) -> None:
    shoulder = sites["r_shoulder" if side is Side.RIGHT else "l_shoulder"].position
    if math.dist(shoulder, location.target) > settings.reach_m or \
            location.distance > settings.far_from_body_units:
        found.append(errors.warning(
            "SW305", f"the {side.value} hand is written out of reach of the body", symbol.span,
            "hands are written near the head and trunk symbols they relate to", entry))


def _nonmanual_timelines(symbols, templates: Templates, realised: set[int]):
    by_articulator: dict[Articulator, list[Segment]] = {}
    for index, symbol in enumerate(symbols):
        if symbol.kind not in ("head", "trunk"):
            continue
        template = templates.nonmanual(symbol.base)
        if template is None:
            continue
        realised.add(index)
        if template.articulator is None:  # the head circle alone: a reference, not a motion
            continue
        segments = by_articulator.setdefault(template.articulator, [])
        segments.append(Segment(
            kind="move" if template.moving else "hold", step=len(segments),
            nonmanual=NonManual(key=symbol.key, action=template.action, symbols=(index,)),
            symbols=(index,)))
    return [(a, tuple(s)) for a, s in by_articulator.items()]
