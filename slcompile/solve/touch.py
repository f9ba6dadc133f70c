"""Touching: which point of the hand touches, where, and solving touches until they hold.

A touch puts skin on skin: the touching point is a point of the hand's surface, or a joint
centre with the skin beyond it (``SKIN_DEPTH_M``), just outside the site
(``CONTACT_GAP_M``); of the turned hand, the point that meets the surface first
(:class:`Touch`).  Touches the arm's limits keep from their site are re-solved from the hand
as the arm turned it (:func:`touch_again`, up to ``TOUCH_ROUNDS``), then tried with the
point the writing names (:func:`touch_named`), then with the hand turned a little, within
what is still read as the written orientation (:func:`.turned.touch_turned`: the arm may hold
the written hand only away from its site); a touch at the side of a middle face site whose
middle knuckle still crosses the middle of the face slides toward its side
(:func:`touch_beside`).  Hands that touch the other hand are solved last
(:func:`.other_hand.touch_other_hand`), when the other hand's place is known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slcompile.solve.arm_rows import ARM_ROW_FIELDS, ArmRows
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import TORSO_MARGIN_M, BodyModel
from slcompile.solve.hands import KEPT_OUT_JOINTS, SKIN_M
from slcompile.solve.samples import Sample


OTHER_HAND_GAP_M = 0.002


CONTACT_GAP_M = 0.002
"""How far outside the surface (other hand, or body site) the skin of the touching point is
aimed: skin on skin, with only enough room that the two surfaces do not cross."""


TOUCH_POINTS = ("palm", "index_tip", "middle_tip", "ring_tip", "pinky_tip", "thumb_tip",
                "knuckles", "fingers_back", "hand_side")


TORSO_POINTS = ("wrist", "palm", "knuckles", "fingers_back", "thumb_tip", "index_tip",
                "middle_tip", "ring_tip", "pinky_tip", *KEPT_OUT_JOINTS)
"""The hand points kept out of the torso."""


POINT_NAMES = (*TOUCH_POINTS, "wrist")
"""The hand points a touch may be made with: the wrist (the heel of the hand) last, so that it
touches only where no other point reaches as far."""


TABLE_POINTS = (*POINT_NAMES, *KEPT_OUT_JOINTS)
"""The columns of a hand point table: the touching points (their indices are those of
``POINT_NAMES``), then the joints that are only kept out of the body."""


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


TORSO_MARGINS_M = np.array([0.0 if name in KEPT_OUT_JOINTS else TORSO_MARGIN_M
                            for name in TORSO_POINTS])
"""How far outside the torso each of ``TORSO_POINTS`` is kept: the hand's surface by
``TORSO_MARGIN_M``, a joint centre inside the hand by nothing more than the flesh around it."""


TORSO_COLUMNS = [TABLE_POINTS.index(name) for name in TORSO_POINTS]
"""Where the points of ``TORSO_POINTS`` are in ``TABLE_POINTS`` (a hand point table's
columns)."""


SKIN_OF_POINT = np.array([SKIN_DEPTH_M.get(name, 0.0) for name in POINT_NAMES])
"""``SKIN_DEPTH_M`` per point of ``POINT_NAMES`` (0 for a point on the surface)."""


FROM_BELOW = {"under_chin": (0.0, -0.866, 0.5), "r_cheek_below": (0.0, -0.866, 0.5),
              "l_cheek_below": (0.0, -0.866, 0.5), "r_under_chin_side": (0.0, -0.866, 0.5),
              "l_under_chin_side": (0.0, -0.866, 0.5)}
"""Sites a hand reaches up to from below, and the way it comes from: from below and a little in
front (30 degrees off straight down), so that the touching point is near the top of the hand
and the hand hangs below the site (a hand written below the head circle touching the lower
face, :mod:`slcompile.analyse.placement`; SignSpelling Rule 1, the hand is written where it
is).  The skin still meets the site along its ``outward`` (sites.tsv: down and forward, 45
degrees); chosen along that, the point nearest the throat touched, and a fist or a hand held
up had its knuckles at the chin's height.  Measured on 1,500 dev signs: straight from below
(the topmost point) hung the hand so low that the wrist met the chest and the touch was
pushed off it (13 contacts lost); 15 degrees off it, 5; 30 degrees, none, for 3 locations."""


@dataclass(frozen=True, eq=False)
class Touch:
    """Per row, the hand's points (``TABLE_POINTS``, wrist frame, (N, P, 3); the first of them
    the ones that may touch, ``POINT_NAMES``), the row's own point (N,) and whether the row
    touches with whichever of them meets the surface first (N,) rather than with its own;
    ``approach``, per row, the way the hand comes to its site when that is not against the
    site's outward normal (:data:`FROM_BELOW`; zero rows: the normal's way)."""

    candidates: np.ndarray
    named: np.ndarray
    chooses: np.ndarray
    approach: np.ndarray | None = None

    def rows(self, take: np.ndarray) -> Touch:
        return Touch(self.candidates[take], self.named[take], self.chooses[take],
                     None if self.approach is None else self.approach[take])

    def which(self, hands: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Per row, the index (into ``POINT_NAMES``) of the point that touches for the hands
        turned ``hands``: for a choosing row the one whose skin reaches furthest against the
        site's outward ``normals``, or its ``approach`` (the part of the hand that meets the
        surface first), for another its own."""
        which = self.named.copy()
        if self.chooses.any():
            ways = normals
            if self.approach is not None:
                given = np.any(self.approach != 0.0, axis=-1)
                ways = np.where(given[:, None], self.approach, normals)
            toward = np.einsum("nji,nj->ni", hands[self.chooses], -ways[self.chooses])
            touching = self.candidates[self.chooses][:, :len(POINT_NAMES)]
            reach = np.einsum("nkj,nj->nk", touching, toward) + SKIN_OF_POINT
            which[self.chooses] = np.argmax(reach, axis=1)
        return which

    def pick(self, hands: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per row, the touching point (:meth:`which`) placed at the target (wrist frame,
        (N, 3)) and how far its skin lies beyond it (N,)."""
        which = self.which(hands, normals)
        return self.candidates[np.arange(len(which)), which], SKIN_OF_POINT[which]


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
    lift = np.where(contact, gap + SKIN_OF_POINT[which], 0.0)
    return places + lift[:, None] * normals - np.einsum("nij,nj->ni", hands, points)


def touch_candidates(body: BodyModel, side: str, rows: list[Sample]) -> Touch:
    """The touching points of ``rows`` (see :class:`Touch`): a touch chooses its point unless
    it is the palm on a body site (a grasp, or a flat hand laid on the body); a hand held at a
    site reached from below (:data:`FROM_BELOW`) without touching it is placed there by the
    point a touch from below would choose, where the touch before it put the hand, not by its
    palm (which put the fingers of a hand held up over the chin)."""
    table, which = hand_point_table(body, side, rows)
    # worked out once per distinct (point, site, contact), as few as the rows are many
    found: dict[tuple[str, str, bool], int] = {}
    kind = np.fromiter((found.setdefault((r.point, r.site, r.contact), len(found))
                        for r in rows), int, len(rows))
    named = np.array([POINT_NAMES.index(point) for point, _, _ in found], int)[kind]
    chooses = np.array([point != "palm" or site == "other_hand" if contact
                        else site in FROM_BELOW for point, site, contact in found], bool)[kind]
    approach = np.array([FROM_BELOW.get(site, (0.0, 0.0, 0.0)) for _, site, _ in found],
                        float).reshape(len(found), 3)[kind]
    return Touch(table[which], named, chooses, approach if approach.any() else None)


def hand_point_table(body: BodyModel, side: str, rows: list[Sample]
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The hand points (``TABLE_POINTS``, wrist frame) of each distinct posed hand of the
    rows, (H, P, 3), and which of them is each row's (N,): one memo lookup per distinct hand,
    not one per row and point."""
    found: dict[tuple[str, float], int] = {}
    which = np.fromiter((found.setdefault((r.handshape, r.curl), len(found)) for r in rows),
                        int, len(rows))
    posed = [body.hand(shape, side, curl).points for shape, curl in found]
    table = np.array([[points[n] for n in TABLE_POINTS] for points in posed]
                     ).reshape(len(found), len(TABLE_POINTS), 3)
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
        miss = touch_miss(solved, rows, touch.rows(rows), places[rows], normals[rows], gap)
        far = np.linalg.norm(miss, axis=-1) > TOUCH_TOLERANCE_M
        if not far.any():
            break
        rows, aimed, miss = rows[far], aimed[far], miss[far]
        swivel, pronation = swivel[far], pronation[far]
        aimed = aimed + miss
        again = ArmRows.of(solve_arms(body.skeleton, side, aimed, hands[rows], swivel=swivel,
                                   pronation=pronation), side)
        again_miss = touch_miss(again, np.arange(len(rows)), touch.rows(rows), places[rows],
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
    miss = np.linalg.norm(touch_miss(solved, rows, touch.rows(rows), places[rows],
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
    again_miss = np.linalg.norm(touch_miss(again, np.arange(len(rows)), named, places[rows],
                                            normals[rows], gap), axis=-1)
    # a hand sunk into the torso is pushed out of it later, by as much as it sinks
    sunk = sunk_into_torso(body, again.wrist, again.hand, touch.candidates[rows])
    nearer = again_miss + sunk < miss
    solved.put(rows[nearer], ArmRows(*(getattr(again, f)[nearer] for f in ARM_ROW_FIELDS)))
    used[rows[nearer]] = targets[nearer]
    switched[rows[nearer]] = True
    return used, switched


def sunk_into_torso(body: BodyModel, wrists: np.ndarray, hands: np.ndarray,
                    candidates: np.ndarray) -> np.ndarray:
    """How far (n,) the hands at ``wrists`` (n, 3) turned ``hands`` (n, 3, 3), with the hand
    points ``candidates`` (n, P, 3: ``TABLE_POINTS``), would sink into the torso at their
    deepest ``TORSO_POINTS`` (they are pushed out of it later by as much)."""
    return body.torso_exit(wrists[:, None] + np.einsum(
        "nij,nkj->nki", hands, candidates[:, TORSO_COLUMNS]), TORSO_MARGINS_M).max(axis=-1)


def touch_miss(solved: ArmRows, rows: np.ndarray, touch: Touch, places: np.ndarray,
                normals: np.ndarray, gap: float) -> np.ndarray:
    """(n, 3): where the skin of the touching point of ``solved``'s rows ``rows`` should be
    (``gap`` outside ``places`` along ``normals``) less where it is, for the hands as reached."""
    points, skin = touch.pick(solved.hand[rows], normals)
    actual = solved.wrist[rows] + np.einsum("nij,nj->ni", solved.hand[rows], points)
    return places + (gap + skin)[:, None] * normals - actual


def stroke_ends(rows: list[Sample]) -> list[bool]:
    """Per row, whether it is a hold on the other hand that only keeps the hand where the stroke
    before it ended (same place and orientation, no touch of its own).  Such a key names the
    palm while the stroke touched with the point of the hold it started from; placed anew by
    its palm, the hand would jump by the distance between the two points as the stroke ends."""
    return [i > 0 and not row.stroke and not row.contact and row.site == "other_hand"
            and rows[i - 1].stroke and rows[i - 1].site == "other_hand"
            and _close(row.offset, rows[i - 1].offset)
            and _close(row.palm, rows[i - 1].palm)
            and _close(row.finger, rows[i - 1].finger)
            for i, row in enumerate(rows)]


def _close(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    """``np.allclose(a, b)`` for two short tuples of floats, without numpy's cost per call
    (its tolerances; infinities close only to themselves, NaN to nothing)."""
    return all(x == y or (math.isfinite(y) and abs(x - y) <= 1e-8 + 1e-5 * abs(y))
               for x, y in zip(a, b, strict=True))


BESIDE_SITES = {f"{prefix}_{site}_side": sign for prefix, sign in (("r", -1.0), ("l", 1.0))
                for site in ("forehead", "nose", "mouth", "chin", "under_chin")}
"""The sides of the middle face sites a hand written beside the head circle touches, and of
the underside of the chin that a hand written below and beside it touches
(:func:`slcompile.analyse.placement.side_of_touch`), and the side of the middle of the face
(the sign of avatar x) that hand is written on: ``l_`` the signer's left, +X."""


KNUCKLE_BESIDE_M = 0.001
"""How far to its side of the middle of the face (the skull base's x) the middle knuckle of a
hand touching a middle face site from beside it is kept: the hand is written beside the head
circle, and a reader sees it beside the face, not in front of it (SignSpelling Rule 1)."""


BESIDE_SHIFT_M = 0.025
"""How far at most the touch slides along the face toward the hand's side to keep the knuckle
there: within what the contact still reads as the site touched (3 cm, issue #5's contact),
with the centimetre or so the touching point already stands off the site (measured on the
dev dictionary: a 2.5 cm slide of MAN and FATHER with the knuckle kept 1 cm beside the
middle of the face left their fingertip 3.1 cm from the site)."""


BESIDE_REACH_M = 0.028
"""How far from the site the touching point (a joint centre, or a point of the hand's surface)
of a touch slid along the face may end: the 3 cm within which issue #5's contact reads the
site as touched, less a few millimetres."""


def touch_beside(body: BodyModel, side: str, solved: ArmRows, targets: np.ndarray,
                 hands: np.ndarray, touch: Touch, places: np.ndarray, normals: np.ndarray,
                 beside: np.ndarray, gap: float) -> np.ndarray:
    """The touches of ``solved`` at the side of a middle face site (``beside``, per row: the
    side of the face, -1, 0 or +1 in avatar x, :data:`BESIDE_SITES`) whose middle knuckle the
    arm still brought to the other side of the middle of the face, or nearer it than
    ``KNUCKLE_BESIDE_M``: the hand turned so that its fingertip, or thumb, touches at the side
    while the hand itself stands across the face (MAN, FATHER, MOTHER: a five hand tilted over
    the forehead or chin).  They are solved again with the touch slid along the face toward
    the hand's side by the shortfall (at most ``BESIDE_SHIFT_M``), kept where the knuckle
    comes out on its side.  ``hands`` are the hands as asked (turned as the touch
    needed).  Returns the wrist targets of the rows as last solved."""
    used = targets.copy()
    rows = np.flatnonzero(beside != 0)
    if not len(rows):
        return used
    skull_x = body.memo(("skull_x",), lambda: float(body.skeleton["skullbase"].center[0]))
    prefix = "r_" if side == "right" else "l_"
    knuckle = body.memo(("middle_knuckle", side), lambda: np.asarray(
        body.skeleton[prefix + "middle1"].center, float) - np.asarray(
        body.skeleton[prefix + "wrist"].center, float))

    def across(arm: ArmRows, at: np.ndarray, sides: np.ndarray) -> np.ndarray:
        x = arm.wrist[at, 0] + np.einsum("nj,j->n", arm.hand[at, 0], knuckle)
        return (x - skull_x) * sides

    sides = beside[rows]
    short = KNUCKLE_BESIDE_M - across(solved, rows, sides)
    need = short > 0
    rows, sides, short = rows[need], sides[need], short[need]
    if not len(rows):
        return used
    slide = np.zeros((len(rows), 3))
    slide[:, 0] = sides * np.minimum(short, BESIDE_SHIFT_M)
    moved = places[rows] + slide
    aimed = targets[rows] + slide
    again = ArmRows.of(solve_arms(body.skeleton, side, aimed, hands[rows],
                               swivel=solved.swivel[rows], pronation=solved.pronation[rows]),
                       side)
    again.clamped[:] += solved.clamped[rows]
    aimed = touch_again(body, side, again, aimed, hands[rows], touch.rows(rows), moved,
                        normals[rows], np.ones(len(rows), bool), gap)
    everywhere = np.arange(len(rows))
    miss = np.linalg.norm(touch_miss(again, everywhere, touch.rows(rows), moved,
                                     normals[rows], gap), axis=-1)
    # only a slide that brings the knuckle to its side is worth moving the touch off its site,
    # and only as far as the touching point still reads as on it
    points, _ = touch.rows(rows).pick(again.hand, normals[rows])
    reached = again.wrist + np.einsum("nij,nj->ni", again.hand, points)
    off_site = np.linalg.norm(reached - places[rows], axis=-1)
    better = (across(again, everywhere, sides) > 0.0) & (miss <= NAMED_TOUCH_M) & (
        off_site <= BESIDE_REACH_M)
    solved.put(rows[better], ArmRows(*(getattr(again, f)[better] for f in ARM_ROW_FIELDS)))
    used[rows[better]] = aimed[better]
    return used
