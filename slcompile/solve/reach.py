"""Reaching: every hand sample of a batch of plans solved into arm rotations.

:func:`solve_samples` takes the samples of many signs (:mod:`.samples`) and solves all samples
of each arm in one batched call (:mod:`.arms`): holds first, each with the elbow and forearm
it finds best (a hold written below the face whose hand the arm turned off what is written
solved again with its point where the writing puts it, below the chin, for the hand as
turned); then the touching samples once more, their wrist target moved by what the
touching point still misses (with the other point, then with the hand turned a little, where
that still misses; a hand written beside the head touching the side of a middle face site
slid along the face toward its side where its knuckle still crossed the middle of the face);
then the samples along strokes, keeping the candidate and pronation of the
hold they start from so the forearm turns smoothly, and going on from where the hold was
solved, the hand's centre along the path (:mod:`.stroke_path`); the hands that would sink into
the torso moved out of it along the body's normal; last the hands that touch the other hand,
whose place is known only then (there too the holds first, then the strokes with their hold's
candidate and touching point), and a sign whose hand on the other hand then sinks into the
chest moved out of it whole (:mod:`.pair_clearance`).  A stroke that changes the handshape is
placed by its hold's hand points.
Touching (which point, skin on skin, the re-solves) is :mod:`.touch`'s.  Joint limits are
applied inside the arm solver only.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from slcompile.lexicon.settings import load_reading_settings
from slcompile.solve.arm import hand_axes
from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows, sample_orientations, stroke_anchors
from slcompile.solve.arms import ARM_JOINTS, READ_LIMIT, solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.other_hand import touch_other_hand
from slcompile.solve.pair_clearance import keep_pairs_out_of_torso
from slcompile.solve.quaternions import matrix_angles
from slcompile.solve.samples import Sample
from slcompile.solve.stroke_path import (
    chained_runs,
    follow_again,
    roomier_turns,
    steadier_runs,
    stroke_chain,
    stroke_hand_point,
    turns_in_place,
    unflipped_runs,
)
from slcompile.solve.touch import (
    BESIDE_SITES,
    CONTACT_GAP_M,
    TORSO_COLUMNS,
    TORSO_MARGINS_M,
    Touch,
    aim,
    hand_point_table,
    stroke_points,
    touch_again,
    touch_candidates,
    touch_beside,
    touch_named,
)
from slcompile.solve.turned import touch_turned

SIDES = ("right", "left")


@dataclass(frozen=True, eq=False)
class Solved:
    """Per (plan, side): arm rotations (S, 4, 4) in ARM_JOINTS order, clamp counts (S,),
    wrist positions and hand orientations."""

    arm: np.ndarray
    clamped: np.ndarray
    wrist: np.ndarray
    hand: np.ndarray


def solve_samples(samples: dict[tuple[int, str], list[Sample]], body: BodyModel
                   ) -> dict[tuple[int, str], Solved]:
    results: dict[tuple[int, str], Solved] = {}
    deferred: list[tuple[int, str]] = []
    chosen: dict[tuple[int, str], tuple[np.ndarray, np.ndarray]] = {}
    body.prepare_hands(dict.fromkeys((r.handshape, side, r.curl)
                                     for (_, side), rows in samples.items() for r in rows))
    for side in SIDES:
        keys = [k for k in samples if k[1] == side and samples[k]]
        rows = [r for k in keys for r in samples[k]]
        if not rows:
            continue
        hands = sample_orientations(body, side, rows)
        other = np.array([r.site == "other_hand" for r in rows])
        site_names = [r.site if r.site != "other_hand" else None for r in rows]
        normals, at_sites = _per_site(
            site_names, lambda name: (0.0, 0.0, 1.0) if name is None else body.outward(name),
            lambda name: body.site(name or "neutral"))
        touch = touch_candidates(body, side, rows)
        torso_points = touch.candidates[:, TORSO_COLUMNS]   # the hand's points kept out of it
        points, skin = touch.pick(hands, normals)
        reach = np.einsum("nij,nj->ni", hands, points)
        contact = np.array([r.contact for r in rows])
        places = at_sites + np.array([r.offset for r in rows])
        # a touch puts the skin of the touching point just outside the site
        sites = places + np.where(contact, CONTACT_GAP_M + skin, 0.0)[:, None] * normals
        targets = sites - reach
        stroke = np.array([r.stroke for r in rows])
        hold = ~stroke
        anchors = stroke_anchors([samples[k] for k in keys])
        held = ArmRows.of(solve_arms(body.skeleton, side, targets[hold], hands[hold]), side)
        # a hold that is not a touch may give a little on its place for its orientation; the
        # strokes from it move with it
        free = (~contact & ~other)[hold]
        shift = np.zeros_like(targets)
        shift[np.flatnonzero(hold)[free]] = _leeway(body, side, targets[hold][free],
                                                    hands[hold][free], held, free,
                                                    places[hold][free])
        shift[stroke] = np.where((anchors[stroke] >= 0)[:, None],
                                 shift[np.maximum(anchors[stroke], 0)], 0.0)
        targets = targets + shift
        # a hold written below the face whose hand the arm turned off what is written keeps
        # its point where the writing puts it (below the chin), with the hand as turned
        below = _turned_below_face(body, side, at_sites, places + shift, held, hands,
                                   np.flatnonzero(hold), free)
        targets[hold] = touch_again(body, side, held, targets[hold], hands[hold],
                                    touch.rows(hold), places[hold] + shift[hold],
                                    normals[hold], below, 0.0)
        # the touches re-solved where they miss; the torso's push below starts from there,
        # and the strokes from a touch move with it
        targets[hold] = touch_again(body, side, held, targets[hold], hands[hold],
                                     touch.rows(hold), places[hold], normals[hold],
                                     contact[hold], CONTACT_GAP_M)
        targets[hold], switched = touch_named(body, side, held, targets[hold], hands[hold],
                                               touch.rows(hold), places[hold], normals[hold],
                                               contact[hold], CONTACT_GAP_M)
        targets[hold], turns = touch_turned(body, side, held, targets[hold], hands[hold],
                                            touch.rows(hold), places[hold], normals[hold],
                                            contact[hold], CONTACT_GAP_M)
        # a hand written beside the head touching the middle of the face keeps its knuckle
        # on that side of it
        beside = np.array([BESIDE_SITES.get(n, 0.0) for n in site_names]) * contact
        targets[hold] = touch_beside(body, side, held, targets[hold], turns @ hands[hold],
                                     replace(touch.rows(hold),
                                             chooses=touch.chooses[hold] & ~switched),
                                     places[hold], normals[hold], beside[hold], CONTACT_GAP_M)
        # a turn in place the arm's limits stop may go the other way round
        hands = roomier_turns(body, side, rows, hands, stroke & ~other & turns_in_place(rows)
                              & (anchors >= 0) & ~other[np.maximum(anchors, 0)], anchors, held,
                              np.flatnonzero(hold))
        anchored = np.maximum(anchors[stroke], 0)
        has = anchors[stroke] >= 0
        # how far the re-solves moved each hold from the target its touching point (as the arm
        # turned the hand, or the named one it fell back to) asks for: the strokes from it
        # move with it; each stroke sample touches with the point that meets the surface
        # first (keeping the hold's instead only pushes more strokes into the torso, measured)
        touching = touch.which(hands, normals)
        ends = replace(touch.rows(hold), chooses=touch.chooses[hold] & ~switched)
        touching[hold] = ends.which(held.hand, normals[hold])
        moved = np.zeros_like(targets)
        moved[hold] = targets[hold] - shift[hold] - aim(
            touch.candidates[hold], touching[hold], hands[hold], places[hold], normals[hold],
            contact[hold], CONTACT_GAP_M)
        targets[stroke] = shift[stroke] + np.where(has[:, None], moved[anchored], 0.0) + aim(
            stroke_points(touch.candidates, stroke, anchors, rows), touching[stroke],
            hands[stroke], places[stroke], normals[stroke], contact[stroke], CONTACT_GAP_M)
        # strokes from a hold on the body go on from where the hold was solved, each sample
        # from the one before: a travelling stroke's hand centre along its path, a turn in
        # place about the point the hand is placed by
        pivots = np.zeros_like(targets)
        pivots[stroke] = stroke_points(touch.candidates, stroke, anchors, rows)[
            np.arange(int(stroke.sum())), touching[stroke]]
        travels = np.array([r.travels for r in rows])
        pivots[travels] = stroke_hand_point(body, side)
        chained = chained_runs(anchors, stroke, ~other & ~other[np.maximum(anchors, 0)])
        reached_wrist, reached_hand = np.zeros_like(targets), np.zeros_like(hands)
        reached_wrist[hold], reached_hand[hold] = held.wrist, held.hand
        plain = targets.copy()
        followed, targets[chained], wanted = stroke_chain(
            hands, places, pivots, travels, anchors, chained, reached_wrist, reached_hand)
        swivel = np.full(len(rows), -1)
        swivel[hold] = held.swivel
        pronation = np.full(len(rows), np.nan)
        pronation[hold] = held.pronation
        along = ArmRows.of(solve_arms(body.skeleton, side, targets[stroke], hands[stroke],
                                   swivel=np.where(has, swivel[anchored], -1),
                                   pronation=np.where(has, pronation[anchored], np.nan)), side)
        follow_again(body, side, along, np.flatnonzero(chained[stroke]), targets[followed],
                     hands[followed], pivots[followed], wanted,
                     swivel[anchors[followed]], pronation[anchors[followed]])
        unflipped_runs(body, side, along, np.flatnonzero(chained[stroke]), followed, anchors,
                       reached_hand, travels, pivots[followed], wanted,
                       swivel[anchors[followed]], pronation[anchors[followed]])
        arms = np.zeros((len(rows), 4, 4))
        arms[hold] = held.arm
        steadier_runs(body, side, torso_points, travels, along, arms, stroke, chained, anchors,
                      plain, hands, swivel[anchors[followed]], pronation[anchors[followed]],
                      pivots[followed], wanted)
        batch = [np.zeros((len(rows), 4, 4)), np.zeros(len(rows), int),
                 np.zeros((len(rows), 3)), np.zeros((len(rows), 3, 3))]
        for part, (at_hold, at_stroke) in enumerate(zip(held.parts(), along.parts())):
            batch[part][hold], batch[part][stroke] = at_hold, at_stroke
        _keep_out_of_torso(body, side, torso_points, targets, hands, batch)
        # each row's candidate: a hold's own, a stroke's that of the hold it starts from
        swivel[stroke] = np.where(has, swivel[anchored], -1)
        pronation[stroke] = np.where(has, pronation[anchored], np.nan)
        start = 0
        for key in keys:
            n = len(samples[key])
            results[key] = Solved(batch[0][start:start + n], batch[1][start:start + n],
                                   batch[2][start:start + n], batch[3][start:start + n])
            if other[start:start + n].any():
                deferred.append(key)
                chosen[key] = (swivel[start:start + n], pronation[start:start + n])
            start += n
    for side in SIDES:
        touch_other_hand([k for k in deferred if k[1] == side], side, samples, results,
                          chosen, body)
    keep_pairs_out_of_torso(deferred, samples, results, body)
    return results


def _turned_below_face(body: BodyModel, side: str, sites: np.ndarray,
                       places: np.ndarray, held: ArmRows, hands: np.ndarray,
                       hold_rows: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Per solved hold (``held``, rows ``hold_rows``), whether it is a free hold (``free``)
    at a site (``sites``, per row) at or above the chin placed below it (``places``: a hand
    written below the head circle, :mod:`slcompile.analyse.placement`) whose finger direction
    the arm turned past ``READ_LIMIT`` of what is written."""
    chin_y = body.memo(("chin_y",), lambda: float(body.skeleton["chin_bottom"].center[1]))
    site_y = sites[hold_rows, 1]
    finger, _ = hand_axes(body.skeleton, side)
    cos = np.einsum("nij,j,nik,k->n", held.hand, finger, hands[hold_rows], finger)
    return free & (site_y >= chin_y - 1e-6) & (places[hold_rows, 1] < chin_y) & (
        cos < np.cos(READ_LIMIT))


def _per_site(names: list[str | None], *values) -> list[np.ndarray]:
    """For each of ``values``, ``value(name)`` (3,) per row, computed once per distinct
    name."""
    found: dict[str | None, int] = {}
    which = np.fromiter((found.setdefault(n, len(found)) for n in names), int, len(names))
    return [np.array([value(n) for n in found], float).reshape(len(found), 3)[which]
            for value in values]


LEEWAY_M = 0.08
TORSO_ROUNDS = 3
"""Passes of pushing sinking hands out of the torso: a re-solved arm can turn the hand back
into it (measured on the 129 dev signs whose torso check changed with the arm solver's wider
search: 59 in the torso after one pass, 35 after two, 28 after three)."""


LEEWAY_COST = 3.0
"""Radians of hand-orientation error a metre of moving a hold is worth: a hold moves
``LEEWAY_M`` only to turn the hand about 14 degrees nearer to what is written."""


def _leeway(body: BodyModel, side: str, targets: np.ndarray, hands: np.ndarray,
            held: ArmRows, free: np.ndarray, places: np.ndarray) -> np.ndarray:
    """Per free hold (the rows ``free`` of the solved holds ``held``), the small move of its
    wrist target (out, in, down, up, forward, or none) that lets the arm turn the hand nearest
    to the written orientation within the joint limits (:func:`_leeway_error`: the palm and
    fingers read as written first), against ``LEEWAY_COST`` per metre moved, among the moves
    that keep the hand's place (``places``, the hold's rows) on its side of the head
    (:func:`_keeps_side`).  The moved holds' solutions are put into ``held``; returns the
    moves."""
    chosen = np.zeros_like(targets)
    if not len(targets):
        return chosen
    out = -1.0 if side == "right" else 1.0  # the arm's outward side: -X for the right
    d = LEEWAY_M
    moves = np.array([(0, 0, 0), (out * d, 0, 0), (-out * d, 0, 0), (0, -d, 0), (0, d, 0),
                      (0, 0, d), (out * d, 0, d), (out * d, -d, 0)], float)
    cost = LEEWAY_COST * np.linalg.norm(moves, axis=-1)
    # a hold turned within the cheapest move's cost of what is written stays where it is
    free_rows = np.flatnonzero(free)
    axes = hand_axes(body.skeleton, side)
    error = _leeway_error(held.hand[free_rows], hands, axes)
    rows = np.flatnonzero(error > cost[1:].min())
    if not len(rows):
        return chosen
    # a move can win only where its cost is below the best error + cost found so far: the
    # moves along one axis first, the dearer diagonal ones only where that still holds
    totals = np.full((len(moves), len(rows)), np.inf)
    totals[0] = error[rows]
    keeps = _keeps_side(body, places[rows], moves)
    tried: list[tuple[np.ndarray, np.ndarray, ArmRows]] = []
    for group in ((1, 2, 3, 4, 5), (6, 7)):
        best_yet = totals.min(axis=0)
        which = [np.flatnonzero((cost[m] < best_yet) & keeps[m]) for m in group]
        move = np.repeat(group, [len(w) for w in which])
        which = np.concatenate(which)
        if not len(which):
            continue
        arm = ArmRows.of(solve_arms(body.skeleton, side, targets[rows[which]] + moves[move],
                                 hands[rows[which]]), side)
        totals[move, which] = _leeway_error(arm.hand, hands[rows[which]], axes) + cost[move]
        tried.append((move, which, arm))
    best = np.argmin(totals, axis=0)
    chosen[rows] = moves[best]
    for move, which, arm in tried:
        won = best[which] == move
        held.put(free_rows[rows[which[won]]],
                 ArmRows(*(getattr(arm, f)[won] for f in ARM_ROW_FIELDS)))
    return chosen


KEEP_SIDE_SHARE = 0.5
"""How near the middle of the face a leeway move may bring the place of a hold beside the face
that is at least this far to one side of it, as a share of the ``clear_of_head_m`` that the
reading keeps a hand written beside the head circle from the middle of the face
(lexicon/reading-settings.tsv).  A hold below the chin is kept as far below it as the reading
puts a hand written below the head circle: ``clear_of_head_m``."""


def _keeps_side(body: BodyModel, places: np.ndarray, moves: np.ndarray) -> np.ndarray:
    """(moves, rows): whether each leeway move leaves each hold's place on its side of the
    head, the side a reader sees (a hand written beside or below the head circle is beside the
    face or below the chin, :mod:`slcompile.analyse.placement`): a place above the chin and at
    least ``KEEP_SIDE_SHARE`` of the reading's ``clear_of_head_m`` from the middle of the
    face (the skull base's x) stays that far on its side; a place below the chin stays
    ``clear_of_head_m`` below it (or as far as it was, if nearer).  A move of ``LEEWAY_M`` is as far as the reading keeps such a hand from the head,
    so without this a hand written beside the face was moved in front of it, its middle
    knuckle on the middle line (INFORM, TELESCOPE), and one written under the chin up to it
    (SLEEP, LEARN).  Places nearer the middle of the face move as they would, and so do places
    above the head (kept above the skull base too, the finger rule measured 17 passes worse on
    the dev dictionary for no location pass); below the chin the hands cross the body's middle
    freely.  Keeping holds below the chin costs some finger directions that a raised wrist
    would have turned nearer (14 on the dev dictionary, for 6 locations)."""
    clear = load_reading_settings().clear_of_head_m
    keep_side, keep_below = KEEP_SIDE_SHARE * clear, clear
    skull_x = body.memo(("skull_x",), lambda: float(body.skeleton["skullbase"].center[0]))
    chin_y = body.memo(("chin_y",), lambda: float(body.skeleton["chin_bottom"].center[1]))
    x = places[:, 0] - skull_x
    side = np.where(x < 0, -1.0, 1.0)
    beside = (places[:, 1] > chin_y) & (np.abs(x) >= keep_side)
    moved_x = places[None, :, 0] + moves[:, None, 0] - skull_x
    keeps = ~beside | (side * moved_x >= keep_side)
    below = chin_y - places[:, 1]
    moved_below = below[None] - moves[:, None, 1]
    return keeps & ((below <= 0) | (moved_below >= np.minimum(below, keep_below) - 1e-9))


READ_PENALTY = (2.0, 1.0)
"""Radians of error a hold's finger direction, and its palm normal, past the arm solver's
``READ_LIMIT`` (what a reader still takes as written) adds in :func:`_leeway`: any of its moves
(``LEEWAY_COST`` x at most 11 cm) is worth it that brings one back within reading (the whole
turn's error alone may favour a hand nearer overall but read wrongly), and one that reads the
fingers beats one that reads the palm.  The fingers count double, as in the arm solver's score
(measured on 1,500 dev signs with the arm solver's ``UNREAD_COST``, in a trial with more twist
branches: 13 more finger directions read than with the former (0.5, 0.5) past 42 degrees, one
more palm)."""


def _leeway_error(reached: np.ndarray, wanted: np.ndarray,
                  axes: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The turn error (:func:`.quaternions.matrix_angles`) of the hands ``reached`` (..., n, 3, 3)
    with ``READ_PENALTY`` for each of the finger direction and palm normal (``axes``, rest, in
    that order) off by more than ``READ_LIMIT``."""
    error = matrix_angles(reached, wanted)
    for axis, penalty in zip(axes, READ_PENALTY):
        cos = np.einsum("...nij,j,nik,k->...n", reached, axis, wanted, axis)
        error = error + penalty * (cos < np.cos(READ_LIMIT))
    return error


def _keep_out_of_torso(body: BodyModel, side: str, offsets: np.ndarray, targets: np.ndarray,
                       hands: np.ndarray, batch: list[np.ndarray]) -> None:
    """Re-solve the rows whose hand would sink into the torso (its points ``offsets``, wrist
    frame, (N, K, 3)), with the wrist moved out of it along the body's normal (the hand then
    rests against the body, as a real one would), up to ``TORSO_ROUNDS`` times: a re-solve may
    turn the hand and sink another of its points (only the rows re-solved are looked at
    again: the others have not moved)."""
    moved = targets.copy()
    rows = np.arange(len(targets))
    prefix = "r_" if side == "right" else "l_"
    for _ in range(TORSO_ROUNDS):
        points = batch[2][rows, None] + np.einsum("nij,nkj->nki", batch[3][rows], offsets[rows])
        depth = body.torso_exit(points, TORSO_MARGINS_M)
        push = depth.max(axis=-1)
        sinking = push > 0
        if not sinking.any():
            return
        deepest = points[np.arange(len(points)), depth.argmax(axis=-1)][sinking]
        out = body.torso_normal(deepest)
        rows = rows[sinking]
        # out along the body's surface normal, far enough that the forward depth is covered
        moved[rows] += out * (push[sinking] / np.maximum(out[:, 2], 0.35))[:, None]
        again = solve_arms(body.skeleton, side, moved[rows], hands[rows])
        batch[0][rows] = np.stack([again.rotations[prefix + j] for j in ARM_JOINTS], 1)
        batch[1][rows] += again.clamped
        batch[2][rows], batch[3][rows] = again.wrist, again.hand
