"""Touches turned: a touch the written orientation keeps from its site, solved again with the
hand turned a little (:func:`touch_turned`), never past what the eye still reads as written.

The written orientation may be one the arm holds only away from the site (a wrist bent past its
limits, an elbow bent fully short of its own shoulder or chest); a real signer turns the hand a
little to touch.  Each turn of ``HAND_TURNS`` (about the body's three axes) is tried, the
nearest ``SHORTLIST`` of each touch re-solved as :func:`.touch.touch_again` does, and the one
kept whose miss, sinking into the torso and ``TURN_COST_M`` per radian off what is written add
up to least, where that is less than the touch as it was.
"""

from __future__ import annotations

import numpy as np

from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.quaternions import matrix_angles
from slcompile.solve.touch import Touch, aim, sunk_into_torso, touch_again, touch_miss

TURNED_TOUCH_M = 0.012
"""A touch that still misses by more than this once re-solved with either point is tried with
the hand turned a little (:func:`touch_turned`)."""


TURN_COST_M = 0.03
"""Metres of miss a radian of the hand (as the arm holds it) away from what is written is
worth: 20 degrees further off only where that brings the touch 1 cm nearer (a palm or finger
direction is read within 45 degrees, a touch within 3 cm)."""


SHORTLIST = 2
"""How many of a touch's turns, those that came nearest when first solved, are re-solved from
the hand as the arm turned it (:func:`touch_again`) before one is chosen."""


TURN_SLACK = np.radians(10.0)
"""How much further than ``MAX_TURN`` a turn tried may go (the arm's limits may give back
part of it)."""


MAX_TURN = np.radians(45.0)
"""The furthest a touch turns the hand from what is written (the hand as the arm holds it):
within the 45 degrees a palm or finger direction is read by."""


def _turns(degrees: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (K, 3, 3) of the hand about the body's three axes by each of ``degrees`` both
    ways, and their angles (K,) in radians."""
    mats, angles = [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            for deg in degrees:
                a = np.radians(sign * deg)
                c, s = np.cos(a), np.sin(a)
                i, j = [k for k in range(3) if k != axis]
                m = np.eye(3)
                m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
                mats.append(m)
                angles.append(abs(a))
    return np.array(mats), np.array(angles)


HAND_TURNS, HAND_TURN_ANGLES = _turns((20.0, 30.0, 45.0, 60.0))
"""The turns a touch tries (:func:`touch_turned`); past ``MAX_TURN`` only for a hand the arm
holds further off already."""


def touch_turned(body: BodyModel, side: str, solved: ArmRows, targets: np.ndarray,
                  hands: np.ndarray, touch: Touch, places: np.ndarray, normals: np.ndarray,
                  contact: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """The touches of ``solved`` that still miss by more than ``TURNED_TOUCH_M`` (counting how
    far the hand would sink into the torso, which pushes it off its site later: a hand hung
    below the chin to touch it from below may meet the chest) solved again
    with the hand turned by each of ``HAND_TURNS`` (about the body's axes), keeping the turn
    whose miss, with how far the hand would sink into the torso and ``TURN_COST_M`` per radian
    the hand is off what is written, is least, where that is less than the touch as it is.
    The written orientation may be one the arm holds only away from the site (a wrist bent
    past its limits, an elbow bent fully short of its own shoulder or chest); a real signer
    turns the hand a little to touch.  Returns the wrist targets of the rows as last solved,
    and the turn (n, 3, 3) each row's hand was asked with (the identity for a row not turned).
    The strokes from a turned hold keep their hand as written (turned with it, measured on the
    dev dictionary, more of them go the wrong way)."""
    used = targets.copy()
    turns = np.tile(np.eye(3), (len(targets), 1, 1))
    rows = np.flatnonzero(contact)
    if not len(rows):
        return used, turns
    miss = np.linalg.norm(touch_miss(solved, rows, touch.rows(rows), places[rows],
                                      normals[rows], gap), axis=-1)
    # a hand sunk into the torso is pushed out of it later, and its touch then misses by as much
    miss = miss + sunk_into_torso(body, solved.wrist[rows], solved.hand[rows],
                                  touch.candidates[rows])
    retry = miss > TURNED_TOUCH_M
    rows = rows[retry]
    if not len(rows):
        return used, turns
    off = matrix_angles(solved.hand[rows], hands[rows])
    current = miss[retry] + TURN_COST_M * off
    # each row with each turn that can leave its hand within reading of what is written
    limit = np.maximum(off, MAX_TURN)
    row, turn = np.nonzero(HAND_TURN_ANGLES[None] <= limit[:, None] + TURN_SLACK)
    at = rows[row]
    asked = HAND_TURNS[turn] @ hands[at]
    tried = touch.rows(at)
    aimed = aim(tried.candidates, tried.which(asked, normals[at]), asked, places[at],
                normals[at], np.ones(len(at), bool), gap)
    again = ArmRows.of(solve_arms(body.skeleton, side, aimed, asked), side)
    first = _turn_score(body, again, np.arange(len(at)), tried, hands[at], places[at],
                        normals[at], gap, limit[row])
    # the turns of each row that came nearest re-solved from the hand as the arm turned it
    short = _first_of_each(row, first, SHORTLIST)
    short = np.sort(short[np.isfinite(first[short])])
    picked = ArmRows(*(getattr(again, f)[short] for f in ARM_ROW_FIELDS))
    aimed = touch_again(body, side, picked, aimed[short], asked[short], tried.rows(short),
                        places[at[short]], normals[at[short]], np.ones(len(short), bool), gap)
    score = _turn_score(body, picked, np.arange(len(short)), tried.rows(short),
                        hands[at[short]], places[at[short]], normals[at[short]], gap,
                        limit[row[short]])
    take = _first_of_each(row[short], score, 1)
    take = take[score[take] < current[row[short][take]]]
    better = rows[row[short][take]]
    solved.put(better, ArmRows(*(getattr(picked, f)[take] for f in ARM_ROW_FIELDS)))
    used[better] = aimed[take]
    turns[better] = HAND_TURNS[turn[short][take]]
    return used, turns


def _first_of_each(groups: np.ndarray, values: np.ndarray, count: int) -> np.ndarray:
    """Indices of the ``count`` least ``values`` of each group (``groups``), ties by index."""
    order = np.lexsort((np.arange(len(values)), values, groups))
    ranked = groups[order]
    rank = np.arange(len(order)) - np.searchsorted(ranked, ranked)
    return order[rank < count]


def _turn_score(body: BodyModel, solved: ArmRows, rows: np.ndarray, touch: Touch,
                written: np.ndarray, places: np.ndarray, normals: np.ndarray, gap: float,
                limit: np.ndarray) -> np.ndarray:
    """Per row of ``solved`` (``rows``): its touch's miss, how far the hand sinks into the
    torso, and ``TURN_COST_M`` per radian the hand is off what is written; infinite where
    it is off by more than ``limit``."""
    miss = np.linalg.norm(touch_miss(solved, rows, touch, places, normals, gap), axis=-1)
    off = matrix_angles(solved.hand[rows], written)
    score = miss + sunk_into_torso(body, solved.wrist[rows], solved.hand[rows],
                                   touch.candidates) + TURN_COST_M * off
    # a hand turned further than the eye reads it as written only if it was so already
    return np.where(off > limit, np.inf, score)
