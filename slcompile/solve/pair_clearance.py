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
KEPT_HAND_RADIANS = np.radians(10.0)
"""A moved sign is kept only if every moved wrist reaches its place this nearly and each
touching hand stays this near and this little turned where it was on the other hand (else
the touches between the hands open)."""
KEPT_OWN_RADIANS = np.radians(20.0)
"""How far each moved hand may turn from the way it was (its palm and fingers as written)."""


def torso_pushes(body: BodyModel, side: str, rows: list, wrist: np.ndarray,
                 hand: np.ndarray) -> np.ndarray:
    """For solved rows (their wrists (N, 3) and hand orientations (N, 3, 3)), the move (N, 3)
    that takes every hand point kept out of the torso outside it (0 for rows outside)."""
    table, which = hand_point_table(body, side, rows)
    points = wrist[:, None] + np.einsum("nij,nkj->nki", hand, table[which][:, TORSO_COLUMNS])
    return body.torso_way_out(points, TORSO_MARGINS_M)


def _pushes(keys: list[tuple[int, str]], samples, results, body: BodyModel
            ) -> list[tuple[tuple[int, str], np.ndarray]]:
    """Per key (in order) with a sample placed on the other hand, the :func:`torso_pushes` of
    those samples: worked out in one call per side."""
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
        push = torso_pushes(body, side, rows, wrist, hand)
        ends = np.cumsum([len(placed) for _, placed in mine])
        for (key, _), part in zip(mine, np.split(push, ends[:-1])):
            found[key] = part
    return [(key, found[key]) for key in keys if key in found]


def keep_pairs_out_of_torso(keys: list[tuple[int, str]], samples, results,
                            body: BodyModel) -> None:
    """Move out of the torso each sign of ``keys`` (hands that touch the other hand) whose
    touching hand sinks into it: both hands, every sample, by the largest push any of its
    touches needs (``results`` are overwritten row by row)."""
    for _ in range(PAIR_ROUNDS):
        moves: dict[int, np.ndarray] = {}
        for key, push in _pushes(keys, samples, results, body):
            largest = push[np.argmax(np.einsum("ni,ni->n", push, push))]
            if largest.any() and (key[0] not in moves
                                  or largest @ largest > moves[key[0]] @ moves[key[0]]):
                moves[key[0]] = largest
        moves = {plan: move for plan, move in moves.items()
                 if not any(r.contact and r.site != "other_hand" for side in SIDES
                            for r in samples.get((plan, side), ()))}
        if not moves:
            return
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
        for plan in sorted(moves):
            mine = [key for key in moved if key[0] == plan]
            if all(moved[key][4] for key in mine) and _touches_kept(plan, samples, results,
                                                                     moved):
                for key in mine:
                    out, (arm, wrist, hand, clamped, _) = results[key], moved[key]
                    out.arm[:], out.wrist[:], out.hand[:] = arm, wrist, hand
                    out.clamped[:] += clamped


def _touches_kept(plan: int, samples, results, moved) -> bool:
    """Whether every touch of the other hand in ``plan`` keeps, once moved, the touching
    hand where it was on the other hand: its wrist within ``KEPT_WRIST_M`` and its turn within
    ``KEPT_HAND_RADIANS`` in the other hand's frame (the other hand as the touch is posed on
    it: its last sample up to the touch's phase)."""
    for side in SIDES:
        key, other = (plan, side), (plan, SIDES[1 - SIDES.index(side)])
        if key not in moved or other not in moved:
            continue
        for i, row in enumerate(samples[key]):
            if row.site != "other_hand":
                continue
            j = posed_on(samples[other], row.phase)
            before = _relative(results[key].wrist[i], results[key].hand[i],
                               results[other].wrist[j], results[other].hand[j])
            after = _relative(moved[key][1][i], moved[key][2][i], moved[other][1][j],
                              moved[other][2][j])
            if (np.linalg.norm(after[0] - before[0]) > KEPT_WRIST_M
                    or matrix_angles(after[1], before[1]) > KEPT_HAND_RADIANS):
                return False
    return True


def _relative(wrist, hand, other_wrist, other_hand) -> tuple[np.ndarray, np.ndarray]:
    """A hand's wrist and orientation in the frame of the other hand."""
    return other_hand.T @ (wrist - other_wrist), other_hand.T @ hand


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
