"""A sign whose hand touches the other hand inside the torso, moved out of it whole.

Reaching keeps each hand out of the torso (``reach._keep_out_of_torso``) before the hands
whose touch is the other hand are placed (:func:`.other_hand.touch_other_hand` comes last,
when the other hand's place is known).  A hand placed on the inside of a hand held close to
the chest (a palm toward the signer, touched on that palm) then sinks into the chest.  A
signer holds such a pair further out: here every sample of both hands of the sign moves by
the same push, out along the torso's normal (:meth:`.BodyModel.torso_way_out`), the other
hand first and the touching hand then where it was on it, so that the hands keep their
touches and their strokes their ways.  A sign that also touches the body stays where it is,
and so does one whose arms cannot take the move with their hands as they were.
"""

from __future__ import annotations

import numpy as np

from slcompile.solve.arms import ARM_JOINTS, solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.other_hand import posed_on
from slcompile.solve.quaternions import matrix_angles
from slcompile.solve.touch import TORSO_COLUMNS, TORSO_MARGINS_M, hand_point_table

SIDES = ("right", "left")
PAIR_ROUNDS = 2
"""Passes of pushing: a re-solved arm may turn the hand and sink another of its points."""
KEPT_WRIST_M = 0.02
KEPT_HAND_RADIANS = np.radians(20.0)
"""A moved sign is kept only if every moved wrist reaches its place this nearly and each
touching hand stays this near and this little turned where it was on the other hand."""
KEPT_GAP_M = 0.01
"""... and if no touch opens by more than this: the nearest points of the two hands at most
this much further apart than before the move (a hand turned a little about its wrist keeps
its touch where the turn is about the touching point, and opens it where it is not: on the
dev dictionary, a bound on the turn alone let a touch open by 3 cm, to 5 cm, or refused one
turned 11 degrees that kept it; the moves kept open none by more than 0.9 cm)."""
KEPT_OWN_RADIANS = np.radians(20.0)
"""How far each moved hand may turn from the way it was (its palm and fingers as written)."""


def torso_pushes(body: BodyModel, side: str, rows: list, wrist: np.ndarray,
                 hand: np.ndarray, forward: bool = False) -> np.ndarray:
    """For solved rows (their wrists (N, 3) and hand orientations (N, 3, 3)), the move (N, 3)
    that takes every hand point kept out of the torso outside it (0 for rows outside): out
    along the torso's normal, or, ``forward``, straight forward (+Z)."""
    table, which = hand_point_table(body, side, rows)
    points = wrist[:, None] + np.einsum("nij,nkj->nki", hand, table[which][:, TORSO_COLUMNS])
    if forward:
        ahead = np.zeros((len(points), 3))
        ahead[:, 2] = body.torso_exit(points, TORSO_MARGINS_M).max(axis=-1)
        return ahead
    return body.torso_way_out(points, TORSO_MARGINS_M)


def _pushes(keys: list[tuple[int, str]], samples, results, body: BodyModel,
            forward: bool = False) -> list[tuple[tuple[int, str], np.ndarray]]:
    """Per key (in order) with a sample placed on the other hand, the :func:`torso_pushes` of
    those samples (``forward`` or not): worked out in one call per side."""
    found: dict[tuple[int, str], np.ndarray] = {}
    for side in SIDES:
        mine = [(key, [i for i, r in enumerate(samples[key]) if r.site == "other_hand"])
                for key in keys if key[1] == side]
        mine = [(key, placed) for key, placed in mine if placed]
        if not mine:
            continue
        rows = [samples[key][i] for key, placed in mine for i in placed]
        wrist = np.concatenate([results[key].wrist[placed] for key, placed in mine])
        hand = np.concatenate([results[key].hand[placed] for key, placed in mine])
        push = torso_pushes(body, side, rows, wrist, hand, forward)
        ends = np.cumsum([len(placed) for _, placed in mine])
        for (key, _), part in zip(mine, np.split(push, ends[:-1])):
            found[key] = part
    return [(key, found[key]) for key in keys if key in found]


def keep_pairs_out_of_torso(keys: list[tuple[int, str]], samples, results,
                            body: BodyModel) -> None:
    """Move out of the torso each sign of ``keys`` (hands that touch the other hand) whose
    touching hand sinks into it: both hands, every sample, by the largest push any of its
    touches needs, out along the torso's normal or, where the arms cannot take that move
    with the touches kept (a pair beside the chest pushed sideways, say), straight forward
    (``results`` are overwritten row by row)."""
    for _ in range(PAIR_ROUNDS):
        tried, done = _move_pairs(keys, samples, results, body, False)
        failed = tried - done
        if failed:
            done |= _move_pairs([key for key in keys if key[0] in failed], samples, results,
                                body, True)[1]
        if not done:
            return


def _move_pairs(keys: list[tuple[int, str]], samples, results, body: BodyModel,
                forward: bool) -> tuple[set[int], set[int]]:
    """One pass of :func:`keep_pairs_out_of_torso` over ``keys`` with the moves along the
    torso's normal or ``forward``: the plans whose hands sink (and that touch nothing but the
    other hand), and those of them moved."""
    moves: dict[int, np.ndarray] = {}
    for key, push in _pushes(keys, samples, results, body, forward):
        largest = push[np.argmax(np.einsum("ni,ni->n", push, push))]
        if largest.any() and (key[0] not in moves
                              or largest @ largest > moves[key[0]] @ moves[key[0]]):
            moves[key[0]] = largest
    moves = {plan: move for plan, move in moves.items()
             if not any(r.contact and r.site != "other_hand" for side in SIDES
                        for r in samples.get((plan, side), ()))}
    if not moves:
        return set(), set()
    # the other hand first; a hand touching it then goes where it was on it, so that
    # the touch holds however the other hand's arm turned it to take the move
    touching = {plan: [side for side in SIDES if any(
        r.site == "other_hand" for r in samples.get((plan, side), ()))] for plan in moves}
    first = [((plan, side), None) for plan in sorted(moves) for side in SIDES
             if samples.get((plan, side)) and (touching[plan] != [side])]
    moved = _moved(first, moves, samples, results, body)
    then = [((plan, side), moved[(plan, SIDES[1 - SIDES.index(side)])])
            for plan in sorted(moves) for side in touching[plan]
            if len(touching[plan]) == 1]
    moved.update(_moved(then, moves, samples, results, body))
    done = set()
    for plan in sorted(moves):
        mine = [key for key in moved if key[0] == plan]
        if all(moved[key][4] for key in mine) and _touches_kept(plan, samples, results,
                                                                 moved, body):
            for key in mine:
                out, (arm, wrist, hand, clamped, _) = results[key], moved[key]
                out.arm[:], out.wrist[:], out.hand[:] = arm, wrist, hand
                out.clamped[:] += clamped
            done.add(plan)
    return set(moves), done


def _touches_kept(plan: int, samples, results, moved, body: BodyModel) -> bool:
    """Whether every touch of the other hand in ``plan`` holds once moved: the touching hand's
    wrist within ``KEPT_WRIST_M`` and its turn within ``KEPT_HAND_RADIANS`` of where it was in
    the other hand's frame (the other hand as the touch is posed on it: its last sample up to
    the touch's phase), and the hands' nearest points at most ``KEPT_GAP_M`` further apart."""
    for side in SIDES:
        key, other = (plan, side), (plan, SIDES[1 - SIDES.index(side)])
        if key not in moved or other not in moved:
            continue
        touches = [(i, posed_on(samples[other], row.phase))
                   for i, row in enumerate(samples[key]) if row.site == "other_hand"]
        if not touches:
            continue
        mine, theirs = (np.array(rows) for rows in zip(*touches))
        before = _relative(results[key].wrist[mine], results[key].hand[mine],
                           results[other].wrist[theirs], results[other].hand[theirs])
        after = _relative(moved[key][1][mine], moved[key][2][mine], moved[other][1][theirs],
                          moved[other][2][theirs])
        if ((np.linalg.norm(after[0] - before[0], axis=-1) > KEPT_WRIST_M).any()
                or (matrix_angles(after[1], before[1]) > KEPT_HAND_RADIANS).any()):
            return False
        gap_before = _gap(body, key, other, mine, theirs, samples, results[key].wrist,
                          results[key].hand, results[other].wrist, results[other].hand)
        gap_after = _gap(body, key, other, mine, theirs, samples, *moved[key][1:3],
                         *moved[other][1:3])
        if (gap_after > gap_before + KEPT_GAP_M).any():
            return False
    return True


def _gap(body: BodyModel, key, other, mine: np.ndarray, theirs: np.ndarray, samples,
         wrist: np.ndarray, hand: np.ndarray, other_wrist: np.ndarray,
         other_hand: np.ndarray) -> np.ndarray:
    """Per touch (the rows ``mine`` of ``key`` on the rows ``theirs`` of ``other``), the
    distance between the nearest hand points of the two hands posed at those wrists."""
    points = []
    for k, rows, at, turned in ((key, mine, wrist, hand), (other, theirs, other_wrist,
                                                           other_hand)):
        table, which = hand_point_table(body, k[1], [samples[k][i] for i in rows])
        points.append(at[rows][:, None] + np.einsum("nij,nkj->nki", turned[rows],
                                                    table[which]))
    apart = np.linalg.norm(points[0][:, :, None] - points[1][:, None], axis=-1)
    return apart.min(axis=(1, 2))


def _relative(wrist, hand, other_wrist, other_hand) -> tuple[np.ndarray, np.ndarray]:
    """A hand's wrist and orientation in the frame of the other hand (one, or rows of each:
    (..., 3) and (..., 3, 3))."""
    turn = np.swapaxes(other_hand, -1, -2)
    return np.einsum("...ij,...j->...i", turn, wrist - other_wrist), turn @ hand


def _moved(hands: list, moves: dict[int, np.ndarray], samples, results, body: BodyModel
           ) -> dict[tuple[int, str], tuple]:
    """Per (sign, side) of ``hands``: every sample re-solved with its wrist moved by the
    sign's move and its hand kept, or, where the other hand's moved samples are given, each
    touch of it put where it was on the other hand; as (arm, wrist, hand, clamped, kept).
    The forearm takes the turn nearest the one it had; the first sample of each phase
    chooses its elbow and forearm candidate and the phase's other samples (a stroke's) keep
    it, as strokes do elsewhere, so that the way does not jump between candidates."""
    out = {}
    for side in SIDES:
        mine = [(key, given) for key, given in hands if key[1] == side]
        where = [(key, i) for key, _ in mine for i in range(len(samples[key]))]
        if not where:
            continue
        wanted = np.array([results[key].wrist[i] + moves[key[0]] for key, i in where])
        hand = np.array([results[key].hand[i] for key, i in where])
        n = 0
        for key, given in mine:
            other = (key[0], SIDES[1 - SIDES.index(side)])
            for i, row in enumerate(samples[key]):
                if given is not None and row.site == "other_hand":
                    j = posed_on(samples[other], row.phase)
                    at, turned = _relative(results[key].wrist[i], results[key].hand[i],
                                           results[other].wrist[j], results[other].hand[j])
                    wanted[n], hand[n] = given[1][j] + given[2][j] @ at, given[2][j] @ turned
                n += 1
        solved = _solved(side, [(key, samples[key][i].phase) for key, i in where], wanted, hand,
                         np.array([results[key].arm[i][2] for key, i in where]), body)
        arm, wrist, turned, clamped = solved
        kept = ((np.linalg.norm(wrist - wanted, axis=-1) <= KEPT_WRIST_M)
                & (matrix_angles(turned, hand) <= KEPT_OWN_RADIANS))
        for key, _ in mine:
            rows = np.array([k == key for k, _ in where])
            out[key] = (arm[rows], wrist[rows], turned[rows], clamped[rows],
                        bool(kept[rows].all()))
    return out


def _solved(side: str, phases: list, wanted: np.ndarray, hand: np.ndarray, elbow: np.ndarray,
            body: BodyModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arms (N, 4, 4), wrists, hands and clamp counts of rows solved for ``wanted`` wrists
    and ``hand`` orientations, each phase's rows on its first row's candidate (two solves)."""
    leads = np.array([n == 0 or phases[n] != phases[n - 1] for n in range(len(phases))])
    pronation = 2 * np.arctan2(elbow[:, 2], elbow[:, 0])
    first = solve_arms(body.skeleton, side, wanted[leads], hand[leads],
                       pronation=pronation[leads])
    rest = ~leads
    others = solve_arms(body.skeleton, side, wanted[rest], hand[rest],
                        swivel=first.swivel[(np.cumsum(leads) - 1)[rest]],
                        pronation=pronation[rest])
    prefix = "r_" if side == "right" else "l_"
    arm = np.zeros((len(phases), len(ARM_JOINTS), 4))
    wrist, turned = np.zeros((len(phases), 3)), np.zeros((len(phases), 3, 3))
    clamped = np.zeros(len(phases), int)
    for rows, solved in ((leads, first), (rest, others)):
        arm[rows] = np.stack([solved.rotations[prefix + j] for j in ARM_JOINTS], 1)
        wrist[rows], turned[rows], clamped[rows] = solved.wrist, solved.hand, solved.clamped
    return arm, wrist, turned, clamped
