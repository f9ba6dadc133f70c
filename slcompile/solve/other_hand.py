"""Touching the other hand: the hands whose touch is the other hand, solved last, when the
other hand's place is known (:func:`touch_other_hand`: the middle of its palm or the back of
its knuckles); the holds first, then the strokes with their hold's elbow choice and touching
point, a stroke that travels carrying the hand's centre from where its hold was solved where
that goes the arrow's way better (:func:`_carried`).  The touches themselves are
:mod:`.touch`'s and :mod:`.turned`'s.
"""

from __future__ import annotations

import numpy as np

from slcompile.solve.arm import hand_axes
from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows, sample_orientations, stroke_anchors
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.stroke_path import (SINK_M, chained_runs, follow_again, off_way,
                                         roomier_turns, stroke_chain, stroke_hand_point,
                                         turns_in_place, unflipped_runs)
from slcompile.solve.touch import (OTHER_HAND_GAP_M, SKIN_OF_POINT, Touch, stroke_ends,
                                   sunk_into_torso, touch_again, touch_candidates,
                                   touch_named)
from slcompile.solve.turned import touch_turned


def touch_other_hand(keys: list[tuple[int, str]], side: str, samples, results,
                      chosen: dict[tuple[int, str], tuple[np.ndarray, np.ndarray]],
                      body: BodyModel) -> None:
    """Re-solve the samples of ``keys`` (one side) that touch the other hand: the touching
    point goes to the other hand's palm (or back) surface, as it is posed in the same phase.

    The holds first, each choosing its elbow and forearm; then the strokes, each with the
    candidate of the hold it starts from (``chosen``: per row of a key, its candidate from the
    first pass, -1 / NaN for none) and moved by as much as the re-solves moved that hold, the
    way :func:`solve_samples` treats strokes elsewhere: a stroke solved on its own would choose
    its candidate afresh and the wrist would jump partway.  All such holds of all signs are
    solved in one batch, and all such strokes in another."""
    other_side = "left" if side == "right" else "right"
    shoulder = np.asarray(body.skeleton[("r_" if side == "right" else "l_") + "shoulder"]
                          .center, float)
    other_palm_axis = hand_axes(body.skeleton, other_side)[1]
    picked: list[tuple[tuple[int, str], int]] = []
    posed: list[tuple[str, float]] = []  # the other hand's handshape and curl
    frames, wrists = [], []
    for key in keys:
        other_rows = samples.get((key[0], other_side), [])
        other = results.get((key[0], other_side))
        if other is None or not other_rows:
            continue
        for i, row in enumerate(samples[key]):
            if row.site != "other_hand":
                continue
            # the other hand as it is posed in this phase (its last sample up to it)
            j = posed_on(other_rows, row.phase)
            posed.append((other_rows[j].handshape, other_rows[j].curl))
            frames.append(other.hand[j])
            wrists.append(other.wrist[j])
            picked.append((key, i))
    if not picked:
        return
    frame, wrist = np.array(frames), np.array(wrists)
    at = [body.hand(shape, other_side, curl).points for shape, curl in posed]
    # the middle of the palm, halfway between the wrist and the middle knuckle (the hand
    # point "palm" lies 5/8 of the way, halfway along the metacarpal from its carpal joint,
    # and a touch there lands a centimetre off the middle, toward the fingers)
    prefix = "r_" if other_side == "right" else "l_"
    carpal = (np.asarray(body.skeleton[prefix + "middle0"].center, float)
              - np.asarray(body.skeleton[prefix + "wrist"].center, float))
    palm_point = wrist + np.einsum("nij,nj->ni", frame,
                                   np.array([p["palm"] for p in at]) - 0.5 * carpal)
    back_point = wrist + np.einsum("nij,nj->ni", frame,
                                   np.array([p["fingers_back"] for p in at]))
    normal = frame @ other_palm_axis
    toward_toucher = np.einsum("ni,ni->n", normal, shoulder - palm_point) > 0
    surface = np.where(toward_toucher[:, None], palm_point, back_point)
    direction = np.where(toward_toucher[:, None], normal, -normal)
    rows = [samples[key][i] for key, i in picked]
    places = surface + np.array([r.offset for r in rows])
    hands = sample_orientations(body, side, rows)
    touch = touch_candidates(body, side, rows)
    points, skin = touch.pick(hands, direction)
    targets = places + (OTHER_HAND_GAP_M + skin)[:, None] * direction - np.einsum(
        "nij,nj->ni", hands, points)
    ends = {key: stroke_ends(samples[key]) for key in {key for key, _ in picked}}
    stroke = np.array([r.stroke or ends[key][i] for r, (key, i) in zip(rows, picked)])
    hold = np.flatnonzero(~stroke)
    everywhere = np.ones(len(rows), bool)
    touched = ArmRows.of(solve_arms(body.skeleton, side, targets[hold], hands[hold]), side)
    used = touch_again(body, side, touched, targets[hold], hands[hold], touch.rows(hold),
                        places[hold], direction[hold], everywhere[hold], OTHER_HAND_GAP_M)
    used, switched = touch_named(body, side, touched, used, hands[hold], touch.rows(hold),
                                  places[hold], direction[hold], everywhere[hold],
                                  OTHER_HAND_GAP_M)
    along = np.flatnonzero(stroke)
    anchors = {key: stroke_anchors([[r._replace(stroke=True) if end else r
                               for r, end in zip(samples[key], ends[key])]])
               for key in {picked[n][0] for n in along}}
    # a touch no stroke starts from may turn the hand a little to reach the other hand (the
    # strokes from one turned go the wrong way more often, measured)
    starts = {(key, int(a)) for key, found in anchors.items() for a in found if a >= 0}
    alone = np.array([picked[n] not in starts for n in hold], bool)
    used, _ = touch_turned(body, side, touched, used, hands[hold], touch.rows(hold),
                           places[hold], direction[hold], alone, OTHER_HAND_GAP_M)
    _store(results, [picked[n] for n in hold], touched)
    if not len(along):
        return
    # a stroke's anchor: a hold re-solved above (its new candidate, its touching point and
    # how far the re-solves moved it), or one of the first pass (its candidate)
    position = {picked[n]: k for k, n in enumerate(hold)}
    swivel, pronation = np.full(len(along), -1), np.full(len(along), np.nan)
    anchor_at = np.full(len(along), -1)
    for k, n in enumerate(along):
        key, i = picked[n]
        anchor = anchors[key][i]
        if anchor < 0:
            continue
        again = position.get((key, anchor))
        if again is None:
            swivel[k], pronation[k] = chosen[key][0][anchor], chosen[key][1][anchor]
        else:
            swivel[k], pronation[k] = touched.swivel[again], touched.pronation[again]
            anchor_at[k] = again
    # the point each hold touches with as the arm turned it, and the hold's move measured
    # from the target that point asks for with the hand as written
    final = Touch(touch.candidates[hold], touch.named[hold], touch.chooses[hold] & ~switched)
    touching = final.which(touched.hand, direction[hold])
    points = final.candidates[np.arange(len(hold)), touching]
    moved = used - (places[hold] + (OTHER_HAND_GAP_M + SKIN_OF_POINT[touching])[:, None]
                    * direction[hold] - np.einsum("nij,nj->ni", hands[hold], points))
    # a stroke touches with the point its hold touches with: chosen afresh at each sample,
    # the point would change as the hand turns and the wrist jump by the difference
    on_hold = anchor_at >= 0
    # a turn in place the arm's limits stop may go another way (as elsewhere: .reach)
    anchored = np.full(len(rows), -1)
    anchored[along[on_hold]] = hold[anchor_at[on_hold]]
    hands = roomier_turns(body, side, rows, hands, (anchored >= 0) & turns_in_place(rows),
                          anchored, touched, hold)
    held_point = touching[np.maximum(anchor_at, 0)]
    touch = Touch(touch.candidates[along],
                   np.where(on_hold, held_point, touch.named[along]),
                   touch.chooses[along] & ~on_hold)
    points, skin = touch.pick(hands[along], direction[along])
    aimed = places[along] + (OTHER_HAND_GAP_M + skin)[:, None] * direction[along] - np.einsum(
        "nij,nj->ni", hands[along], points)
    aimed += np.where(on_hold[:, None], moved[np.maximum(anchor_at, 0)], 0.0)
    # a stroke that travels carries the hand's centre the arrow's way from where its hold was
    # solved, as on the body (.stroke_path.stroke_chain)
    travelling = np.array([rows[n].travels for n in along], bool)
    carried, chain, wanted, pivots = _carried(body, side, picked, along, hold, anchored,
                                              touching, hands, places, direction, points,
                                              skin, travelling, touched)
    plain = aimed.copy()
    aimed[carried] = chain
    stroked = ArmRows.of(solve_arms(body.skeleton, side, aimed, hands[along], swivel=swivel,
                                 pronation=pronation), side)
    if carried.any():
        # the samples the arm's limits keep off the way solved again with the wrist moved by
        # the miss, and those it flips over with the hand kept as it was (as on the body); a
        # run keeps its centre carried only where that goes the arrow's way, and out of the
        # torso, better than the hand placed by its touching point
        at = np.flatnonzero(carried)
        follow_again(body, side, stroked, at, aimed[at], hands[along[at]], pivots, wanted,
                     swivel[at], pronation[at])
        reached_hand = np.zeros((len(rows), 3, 3))
        reached_hand[hold] = touched.hand
        moving_rows = np.zeros(len(rows), bool)
        moving_rows[along] = travelling
        unflipped_runs(body, side, stroked, at, along[at], anchored, reached_hand, moving_rows,
                       pivots, wanted, swivel[at], pronation[at])
        flat = ArmRows.of(solve_arms(body.skeleton, side, plain[at], hands[along[at]],
                                     swivel=swivel[at], pronation=pronation[at]), side)
        runs, moving = anchored[along[at]], travelling[at]
        worse = _run_badness(body, stroked, at, touch.candidates[at], pivots, wanted, moving,
                             runs) >= _run_badness(body, flat, np.arange(len(at)),
                                                   touch.candidates[at], pivots, wanted,
                                                   moving, runs)
        stroked.put(at[worse], ArmRows(*(getattr(flat, f)[worse] for f in ARM_ROW_FIELDS)))
        aimed[at[worse]] = plain[at[worse]]
        carried[at[worse]] = False
    # a stroke along the other hand's surface stays on it (each keeps its candidate)
    contact = np.array([rows[n].contact for n in along]) & ~carried
    touch_again(body, side, stroked, aimed, hands[along], touch, places[along],
                 direction[along], contact, OTHER_HAND_GAP_M)
    _store(results, [picked[n] for n in along], stroked)


def posed_on(other_rows: list, phase: int) -> int:
    """The other hand's sample a touch of it in ``phase`` is posed on: its last sample up to
    that phase (its first if none is)."""
    return max((k for k, row in enumerate(other_rows) if row.phase <= phase), default=0)


def _carried(body: BodyModel, side: str, picked: list[tuple[tuple[int, str], int]],
             along: np.ndarray, hold: np.ndarray, anchored: np.ndarray, touching: np.ndarray,
             hands: np.ndarray, places: np.ndarray, direction: np.ndarray,
             points: np.ndarray, skin: np.ndarray, travelling: np.ndarray, touched: ArmRows
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per stroke row (``along``), whether it may be carried by its hand's centre; for those
    rows, their wrist targets chained from their hold as solved, where their pivots then are
    and the pivots (wrist frame: the hand's centre, or the touching point for a turn in place)
    (:func:`.stroke_path.stroke_chain`): whole runs of samples that follow their hold on the
    other hand directly, with at least one that travels (``travelling``).  Placed by its
    touching point, a stroke that turns the hand as it goes swings its centre about that
    point (TWO O'CLOCK: the index tip on the back of the hand goes up 6 cm while the hand
    turns from fingers down to fingers up, and the knuckles went 22 cm down)."""
    count = len(picked)
    stroke = np.zeros(count, bool)
    stroke[along] = True
    follows = np.array([n > 0 and picked[n - 1][0] == picked[n][0]
                        and picked[n - 1][1] == picked[n][1] - 1 for n in range(count)], bool)
    chained = chained_runs(anchored, stroke, follows)
    moving = np.zeros(count, bool)
    moving[along] = travelling
    runs = np.zeros(count, bool)
    np.logical_or.at(runs, np.maximum(anchored, 0), chained & moving)
    chained &= runs[np.maximum(anchored, 0)]
    carried = chained[along]
    if not carried.any():
        return carried, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
    # where each row's touching point is asked to be, and the point a stroke row pivots about
    touch_places = np.zeros((count, 3))
    touch_places[hold] = places[hold] + (OTHER_HAND_GAP_M + SKIN_OF_POINT[touching])[:, None] \
        * direction[hold]
    touch_places[along] = places[along] + (OTHER_HAND_GAP_M + skin)[:, None] * direction[along]
    pivots = np.zeros((count, 3))
    pivots[along] = np.where(travelling[:, None], stroke_hand_point(body, side), points)
    reached_wrist, reached_hand = np.zeros((count, 3)), np.zeros((count, 3, 3))
    reached_wrist[hold], reached_hand[hold] = touched.wrist, touched.hand
    _, targets, wanted = stroke_chain(hands, touch_places, pivots, moving, anchored, chained,
                                      reached_wrist, reached_hand)
    return carried, targets, wanted, pivots[along][carried]


def _run_badness(body: BodyModel, solved: ArmRows, rows: np.ndarray, candidates: np.ndarray,
                 pivots: np.ndarray, wanted: np.ndarray, moving: np.ndarray, runs: np.ndarray
                 ) -> np.ndarray:
    """Per row of ``rows`` of ``solved`` (whole runs, ``runs`` their holds), how badly its run
    goes: how far its hand's centre goes off its way (:func:`.stroke_path.off_way`), or how
    deep its hand sinks into the torso in ``SINK_M`` (the torso's push comes before the other
    hand's touches are solved; after them only a whole sign moves out, and only where it can:
    :mod:`.pair_clearance`), whichever is worse."""
    sink = sunk_into_torso(body, solved.wrist[rows], solved.hand[rows], candidates) / SINK_M
    _, run = np.unique(runs, return_inverse=True)
    deepest = np.zeros(run.max() + 1)
    np.maximum.at(deepest, run, sink)
    return np.maximum(off_way(_centres(solved, rows, pivots), wanted, moving, runs),
                      deepest[run])


def _centres(solved: ArmRows, rows: np.ndarray, pivots: np.ndarray) -> np.ndarray:
    """Where the pivots (wrist frame, one per row of ``rows``) of rows ``rows`` of ``solved``
    are."""
    return solved.wrist[rows] + np.einsum("nij,nj->ni", solved.hand[rows], pivots)


def _store(results, where: list[tuple[tuple[int, str], int]], solved: ArmRows) -> None:
    """Row ``n`` of ``solved`` written into ``results`` at ``where[n]`` (key, sample)."""
    for n, (key, i) in enumerate(where):
        out = results[key]
        out.arm[i], out.clamped[i] = solved.arm[n], solved.clamped[n]
        out.wrist[i], out.hand[i] = solved.wrist[n], solved.hand[n]
