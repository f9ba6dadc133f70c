"""Touching: which point of the hand touches, where, and solving touches until they hold.

A touch puts skin on skin: the touching point is a point of the hand's surface, or a joint
centre with the skin beyond it (``SKIN_DEPTH_M``), just outside the site
(``CONTACT_GAP_M``); of the turned hand, the point that meets the surface first
(:class:`Touch`).  Touches the arm's limits keep from their site are re-solved from the hand
as the arm turned it (:func:`touch_again`, up to ``TOUCH_ROUNDS``), then tried with the
point the writing names (:func:`touch_named`), then with the hand turned a little, within
what is still read as the written orientation (:func:`touch_turned`: the arm may hold the
written hand only away from its site).  Hands that touch the other hand are solved last
(:func:`touch_other_hand`), when the other hand's place is known (the middle of its palm or
the back of its knuckles): the holds first, then the strokes with their hold's elbow choice
and touching point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from slcompile.solve.arm import hand_axes
from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows, sample_orientations, stroke_anchors
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.hands import SKIN_M
from slcompile.solve.samples import Sample


OTHER_HAND_GAP_M = 0.002


CONTACT_GAP_M = 0.002
"""How far outside the surface (other hand, or body site) the skin of the touching point is
aimed: skin on skin, with only enough room that the two surfaces do not cross."""


TOUCH_POINTS = ("palm", "index_tip", "middle_tip", "ring_tip", "pinky_tip", "thumb_tip",
                "knuckles", "fingers_back", "hand_side")


TORSO_POINTS = ("wrist", "palm", "knuckles", "fingers_back", "thumb_tip", "index_tip",
                "middle_tip", "ring_tip", "pinky_tip")
"""The hand points kept out of the torso."""


POINT_NAMES = (*TOUCH_POINTS, "wrist")
"""The hand points a touch may be made with: the wrist (the heel of the hand) last, so that it
touches only where no other point reaches as far."""


SKIN_DEPTH_M = {"wrist": SKIN_M, "index_tip": 0.006, "middle_tip": 0.006, "ring_tip": 0.006,
                "pinky_tip": 0.006, "thumb_tip": 0.007, "knuckles": 0.008}
"""How far the skin that touches lies from a hand point that is a joint centre (the skeleton's
joints lie inside the hand): the finger pad below a fingertip's end point, half a finger's
thickness at its middle joints (about 1.6 cm: adult hand anthropometry, Greiner 1991, "Hand
anthropometry of U.S. Army personnel", rounded), and for the wrist the heel of the hand, in
line with the palm's surface (``SKIN_M``).  The palm, the back of the fingers and the hand's
side are points on the skin already (:mod:`.hands`), 0."""


TOUCH_ROUNDS = 3
"""Re-solves of a touch that still misses its site once the arm's limits have turned the hand
(each moves the wrist target by what is left of the miss)."""


TOUCH_TOLERANCE_M = 0.002
"""A touch nearer than this to its place is not re-solved."""


NAMED_TOUCH_M = 0.01
"""A touch that misses by more than this with the point that meets the surface first is tried
with its named point (:func:`touch_named`)."""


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


_TORSO_COLUMNS = [POINT_NAMES.index(name) for name in TORSO_POINTS]


_SKIN = np.array([SKIN_DEPTH_M.get(name, 0.0) for name in POINT_NAMES])


@dataclass(frozen=True, eq=False)
class Touch:
    """Per row, the hand points that may touch (``POINT_NAMES``, wrist frame, (N, P, 3)), the
    row's own point (N,) and whether the row touches with whichever of them meets the surface
    first (N,) rather than with its own."""

    candidates: np.ndarray
    named: np.ndarray
    chooses: np.ndarray

    def rows(self, take: np.ndarray) -> Touch:
        return Touch(self.candidates[take], self.named[take], self.chooses[take])

    def which(self, hands: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Per row, the index (into ``POINT_NAMES``) of the point that touches for the hands
        turned ``hands``: for a choosing row the one whose skin reaches furthest against the
        site's outward ``normals`` (the part of the hand that meets the surface first), for
        another its own."""
        which = self.named.copy()
        if self.chooses.any():
            toward = np.einsum("nji,nj->ni", hands[self.chooses], -normals[self.chooses])
            reach = np.einsum("nkj,nj->nk", self.candidates[self.chooses], toward) + _SKIN
            which[self.chooses] = np.argmax(reach, axis=1)
        return which

    def pick(self, hands: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per row, the touching point (:meth:`which`) placed at the target (wrist frame,
        (N, 3)) and how far its skin lies beyond it (N,)."""
        which = self.which(hands, normals)
        return self.candidates[np.arange(len(which)), which], _SKIN[which]


def stroke_points(candidates: np.ndarray, stroke: np.ndarray, anchors: np.ndarray,
                   rows: list[Sample]) -> np.ndarray:
    """The hand points (wrist frame) the stroke rows are placed by: for a row whose handshape
    is no longer its hold's, those of the hold it starts from.  A stroke's path moves the hand
    as its hold placed it; a stroke that changes the handshape takes the new one halfway
    (:mod:`.samples`), and placed by the new shape's point (a fist opening: the fingertip
    10 cm further out) the wrist would jump partway while the hand is meant to go the way
    the arrow points.  A finger movement (the same shape, curling) keeps its own points."""
    anchor = anchors[stroke]
    changed = np.array([a >= 0 and rows[a].handshape != rows[i].handshape
                        for i, a in zip(np.flatnonzero(stroke), anchor)], bool)
    return np.where(changed[:, None, None], candidates[np.maximum(anchor, 0)],
                    candidates[stroke])


def aim(candidates: np.ndarray, which: np.ndarray, hands: np.ndarray, places: np.ndarray,
         normals: np.ndarray, contact: np.ndarray, gap: float) -> np.ndarray:
    """The wrist targets (n, 3) that put hand point ``which`` (n,) of ``candidates``
    (n, P, 3) of the hands turned ``hands`` at ``places``: for a touch its skin ``gap``
    outside the place along ``normals``."""
    points = candidates[np.arange(len(which)), which]
    lift = np.where(contact, gap + _SKIN[which], 0.0)
    return places + lift[:, None] * normals - np.einsum("nij,nj->ni", hands, points)


def touch_candidates(body: BodyModel, side: str, rows: list[Sample]) -> Touch:
    """The touching points of ``rows`` (see :class:`Touch`): a touch chooses its point unless
    it is the palm on a body site (a grasp, or a flat hand laid on the body)."""
    table, which = hand_point_table(body, side, rows)
    named = np.fromiter((POINT_NAMES.index(r.point) for r in rows), int, len(rows))
    chooses = np.fromiter((r.contact and (r.point != "palm" or r.site == "other_hand")
                           for r in rows), bool, len(rows))
    return Touch(table[which], named, chooses)


def hand_point_table(body: BodyModel, side: str, rows: list[Sample]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The hand points (``POINT_NAMES``, wrist frame) of each distinct posed hand of the rows,
    (H, P, 3), and which of them is each row's (N,): one memo lookup per distinct hand, not
    one per row and point."""
    found: dict[tuple[str, float], int] = {}
    which = np.fromiter((found.setdefault((r.handshape, r.curl), len(found)) for r in rows),
                        int, len(rows))
    table = np.array([[body.hand(shape, side, curl).points[n] for n in POINT_NAMES]
                      for shape, curl in found]).reshape(len(found), len(POINT_NAMES), 3)
    return table, which


def touch_again(body: BodyModel, side: str, solved: ArmRows, targets: np.ndarray,
                 hands: np.ndarray, touch: Touch, places: np.ndarray, normals: np.ndarray,
                 contact: np.ndarray, gap: float) -> np.ndarray:
    """Re-solve the touching rows of ``solved`` (up to ``TOUCH_ROUNDS`` times) with the wrist
    target moved by what the touching point of the hand as it was reached still misses: the
    arm's limits may have turned the hand or stopped the wrist short.  Each row keeps its
    candidate, and a re-solve only where it comes nearer; clamp counts add up.  Returns the
    wrist targets the rows were solved for last."""
    used = targets.copy()
    rows = np.flatnonzero(contact)
    aimed = targets[rows].copy()
    swivel, pronation = solved.swivel[rows], solved.pronation[rows]
    for _ in range(TOUCH_ROUNDS):
        miss = _touch_miss(solved, rows, touch.rows(rows), places[rows], normals[rows], gap)
        far = np.linalg.norm(miss, axis=-1) > TOUCH_TOLERANCE_M
        if not far.any():
            break
        rows, aimed, miss = rows[far], aimed[far], miss[far]
        swivel, pronation = swivel[far], pronation[far]
        aimed = aimed + miss
        again = ArmRows.of(solve_arms(body.skeleton, side, aimed, hands[rows], swivel=swivel,
                                   pronation=pronation), side)
        again_miss = _touch_miss(again, np.arange(len(rows)), touch.rows(rows), places[rows],
                                 normals[rows], gap)
        nearer = np.linalg.norm(again_miss, axis=-1) < np.linalg.norm(miss, axis=-1)
        again.clamped[:] += solved.clamped[rows]
        # the candidate chosen first is the one later samples keep (as before the re-solve)
        again.swivel[:], again.pronation[:] = swivel, pronation
        solved.put(rows[nearer], ArmRows(*(getattr(again, f)[nearer] for f in ARM_ROW_FIELDS)))
        rows, aimed = rows[nearer], aimed[nearer]
        swivel, pronation = swivel[nearer], pronation[nearer]
        used[rows] = aimed
    return used


def touch_named(body: BodyModel, side: str, solved: ArmRows, targets: np.ndarray,
                 hands: np.ndarray, touch: Touch, places: np.ndarray, normals: np.ndarray,
                 contact: np.ndarray, gap: float) -> np.ndarray:
    """The touches of ``solved`` that still miss by more than ``NAMED_TOUCH_M`` solved once more
    touching with the row's own point (the one the writing names,
    :func:`slcompile.resolve.contact_point`) where that comes nearer, counting how far the hand
    would sink into the torso.  The part of the hand that meets the surface first along its
    normal may be one the arm cannot bring there (the wrist on top of its own shoulder) while
    the named fingertip can reach it; the arm then chooses its candidate afresh.  Returns the
    wrist targets of the rows as last solved, and which rows now touch with their named
    point."""
    used = targets.copy()
    switched = np.zeros(len(targets), bool)
    rows = np.flatnonzero(contact)
    miss = np.linalg.norm(_touch_miss(solved, rows, touch.rows(rows), places[rows],
                                      normals[rows], gap), axis=-1)
    retry = (miss > NAMED_TOUCH_M) & touch.chooses[rows]
    rows, miss = rows[retry], miss[retry]
    if not len(rows):
        return used, switched
    named = Touch(touch.candidates[rows], touch.named[rows], np.zeros(len(rows), bool))
    points, skin = named.pick(hands[rows], normals[rows])
    targets = places[rows] + (gap + skin)[:, None] * normals[rows] - np.einsum(
        "nij,nj->ni", hands[rows], points)
    again = ArmRows.of(solve_arms(body.skeleton, side, targets, hands[rows]), side)
    targets = touch_again(body, side, again, targets, hands[rows], named, places[rows],
                           normals[rows], np.ones(len(rows), bool), gap)
    again_miss = np.linalg.norm(_touch_miss(again, np.arange(len(rows)), named, places[rows],
                                            normals[rows], gap), axis=-1)
    # a hand sunk into the torso is pushed out of it later, by as much as it sinks
    sunk = body.torso_exit(again.wrist[:, None] + np.einsum(
        "nij,nkj->nki", again.hand, touch.candidates[rows][:, _TORSO_COLUMNS])).max(axis=-1)
    nearer = again_miss + sunk < miss
    solved.put(rows[nearer], ArmRows(*(getattr(again, f)[nearer] for f in ARM_ROW_FIELDS)))
    used[rows[nearer]] = targets[nearer]
    switched[rows[nearer]] = True
    return used, switched


def touch_turned(body: BodyModel, side: str, solved: ArmRows, targets: np.ndarray,
                  hands: np.ndarray, touch: Touch, places: np.ndarray, normals: np.ndarray,
                  contact: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """The touches of ``solved`` that still miss by more than ``TURNED_TOUCH_M`` solved again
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
    miss = np.linalg.norm(_touch_miss(solved, rows, touch.rows(rows), places[rows],
                                      normals[rows], gap), axis=-1)
    retry = miss > TURNED_TOUCH_M
    rows = rows[retry]
    if not len(rows):
        return used, turns
    off = _turned_from(solved.hand[rows], hands[rows])
    current = miss[retry] + _sunk(body, solved.wrist[rows], solved.hand[rows],
                                  touch.candidates[rows]) + TURN_COST_M * off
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
    miss = np.linalg.norm(_touch_miss(solved, rows, touch, places, normals, gap), axis=-1)
    off = _turned_from(solved.hand[rows], written)
    score = miss + _sunk(body, solved.wrist[rows], solved.hand[rows], touch.candidates) \
        + TURN_COST_M * off
    # a hand turned further than the eye reads it as written only if it was so already
    return np.where(off > limit, np.inf, score)


def _turned_from(reached: np.ndarray, written: np.ndarray) -> np.ndarray:
    """The angle (n,) in radians between the hands as the arm turned them and as written."""
    cos = (np.einsum("nij,nij->n", reached, written) - 1) / 2
    return np.arccos(np.clip(cos, -1.0, 1.0))


def _sunk(body: BodyModel, wrists: np.ndarray, hands: np.ndarray, candidates: np.ndarray
          ) -> np.ndarray:
    """How far (n,) the hands would sink into the torso (they are pushed out of it later by as
    much)."""
    return body.torso_exit(wrists[:, None] + np.einsum(
        "nij,nkj->nki", hands, candidates[:, _TORSO_COLUMNS])).max(axis=-1)


def _touch_miss(solved: ArmRows, rows: np.ndarray, touch: Touch, places: np.ndarray,
                normals: np.ndarray, gap: float) -> np.ndarray:
    """(n, 3): where the skin of the touching point of ``solved``'s rows ``rows`` should be
    (``gap`` outside ``places`` along ``normals``) less where it is, for the hands as reached."""
    points, skin = touch.pick(solved.hand[rows], normals)
    actual = solved.wrist[rows] + np.einsum("nij,nj->ni", solved.hand[rows], points)
    return places + (gap + skin)[:, None] * normals - actual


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
        phases = [r.phase for r in other_rows]
        for i, row in enumerate(samples[key]):
            if row.site != "other_hand":
                continue
            # the other hand as it is posed in this phase (its last sample up to it)
            j = max((k for k, phase in enumerate(phases) if phase <= row.phase), default=0)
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
    anchors = {key: stroke_anchors([[replace(r, stroke=True) if end else r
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
    moved = used - (places[hold] + (OTHER_HAND_GAP_M + _SKIN[touching])[:, None]
                    * direction[hold] - np.einsum("nij,nj->ni", hands[hold], points))
    # a stroke touches with the point its hold touches with: chosen afresh at each sample,
    # the point would change as the hand turns and the wrist jump by the difference
    on_hold = anchor_at >= 0
    held_point = touching[np.maximum(anchor_at, 0)]
    touch = Touch(touch.candidates[along],
                   np.where(on_hold, held_point, touch.named[along]),
                   touch.chooses[along] & ~on_hold)
    points, skin = touch.pick(hands[along], direction[along])
    aimed = places[along] + (OTHER_HAND_GAP_M + skin)[:, None] * direction[along] - np.einsum(
        "nij,nj->ni", hands[along], points)
    aimed += np.where(on_hold[:, None], moved[np.maximum(anchor_at, 0)], 0.0)
    stroked = ArmRows.of(solve_arms(body.skeleton, side, aimed, hands[along], swivel=swivel,
                                 pronation=pronation), side)
    # a stroke along the other hand's surface stays on it (each keeps its candidate)
    contact = np.array([rows[n].contact for n in along])
    touch_again(body, side, stroked, aimed, hands[along], touch, places[along],
                 direction[along], contact, OTHER_HAND_GAP_M)
    _store(results, [picked[n] for n in along], stroked)


def stroke_ends(rows: list[Sample]) -> list[bool]:
    """Per row, whether it is a hold on the other hand that only keeps the hand where the stroke
    before it ended (same place and orientation, no touch of its own).  Such a key names the
    palm while the stroke touched with the point of the hold it started from; placed anew by
    its palm, the hand would jump by the distance between the two points as the stroke ends."""
    return [i > 0 and not row.stroke and not row.contact and row.site == "other_hand"
            and rows[i - 1].stroke and rows[i - 1].site == "other_hand"
            and np.allclose(row.offset, rows[i - 1].offset)
            and np.allclose(row.palm, rows[i - 1].palm)
            and np.allclose(row.finger, rows[i - 1].finger)
            for i, row in enumerate(rows)]


def _store(results, where: list[tuple[tuple[int, str], int]], solved: ArmRows) -> None:
    """Row ``n`` of ``solved`` written into ``results`` at ``where[n]`` (key, sample)."""
    for n, (key, i) in enumerate(where):
        out = results[key]
        out.arm[i], out.clamped[i] = solved.arm[n], solved.clamped[n]
        out.wrist[i], out.hand[i] = solved.wrist[n], solved.hand[n]
