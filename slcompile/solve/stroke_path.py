"""Strokes from a hold: where the hand goes, sample by sample, and the re-solves that keep it on
its way.

A stroke's samples go on from where the hold before them was solved, each from the one before
(:func:`stroke_chain`): a stroke that travels carries the hand's centre (the middle finger's
knuckle, :func:`stroke_hand_point`) along its path as the hand turns, a turn in place pivots
about the point the hand is placed by.  Where the arm's limits keep the hand's centre off its
way the samples are solved again with the wrist moved by the miss (:func:`follow_again`); a
run that then flips the arm over or sinks the hand into the torso falls back to the hand placed
by its touching point all along (:func:`steadier_runs`).  Runs of strokes are whole: every
sample of a run is chained, or none (:func:`chained_runs`).  A turn in place (a twist, shake
or flex) that the arm's limits stop short goes another way before any of this: the other way
round, or about the forearm as its hold is solved (:func:`roomier_turns`).
"""

from __future__ import annotations

import numpy as np

from slcompile.solve.arm_rows import (
    ARM_ROW_FIELDS,
    ArmRows,
    blended_orientations,
    turned_orientations,
)
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.kinematics import matrix_from_q_wxyz
from slcompile.solve.quaternions import angles_between, matrix_angles
from slcompile.solve.samples import Sample
from slcompile.solve.touch import TORSO_MARGINS_M


def stroke_hand_point(body: BodyModel, side: str) -> np.ndarray:
    """Where the middle finger's knuckle (the hand's centre as a viewer follows it, and the
    point :mod:`slcompile.conformance` measures a path by) lies from the wrist, in the wrist's
    frame: the rest offsets of the metacarpal and the knuckle (no handshape turns them)."""
    prefix = "r_" if side == "right" else "l_"
    names = (prefix + "middle0", prefix + "middle1")
    if not all(name in body.skeleton for name in names):
        return np.zeros(3)
    return np.sum([np.asarray(body.skeleton.offset(name), float) for name in names], axis=0)


def stroke_chain(hands: np.ndarray, places: np.ndarray, pivots: np.ndarray,
                 travels: np.ndarray, anchors: np.ndarray, chained: np.ndarray,
                 reached_wrist: np.ndarray, reached_hand: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wrist targets of the stroke rows ``chained`` (N,) that go on from where their hold
    (``anchors``, the row before each run of them) was solved (``reached_wrist`` (N, 3) and
    ``reached_hand`` (N, 3, 3), at the hold rows), each from the row before it: by the step of
    its place (``places`` (N, 3)), turning from the row before's hand to its own (``hands``
    (N, 3, 3)) about its pivot (``pivots`` (N, 3), wrist frame); ``travels`` (N,) marks the
    rows of strokes that travel.  Every row of a run must be chained.  Returns the rows,
    their wrist targets and where their pivots then are.

    A stroke that travels pivots about the hand's centre (:func:`stroke_hand_point`): the
    arrow says which way the hand goes, while a stroke placed by its touching point that
    turns the hand as it goes (toward the orientation of the key it ends at) swings the rest
    of the hand about that point (a fingertip at the temple: the knuckles sweep 10 cm across
    while the tip moves 4 cm), and the touching point chosen afresh at each sample may change
    as the hand turns and make the wrist jump by the difference.  A stroke that turns the
    hand in place pivots about the point it is placed by (a touch stays on its site).  Taking
    each step from the row before keeps the hand from jumping where one kind of stroke
    follows the other.  Where the arm's limits turned the hold's hand from the one asked for,
    a travelling stroke's hands are taken as turned the same way (the arm keeps the hold's
    elbow and forearm along the stroke), or its hand's centre would drift off the arrow's way
    by the difference of the turns' sweeps; a turn in place is placed as asked (taken as
    turned too, the arm flips the wrist partway through some, measured)."""
    rows = np.flatnonzero(chained)
    start = anchors[rows]
    correction = np.where(travels[rows, None, None],
                          np.einsum("nij,nkj->nik", reached_hand[start], hands[start]),
                          np.eye(3))
    before = rows - 1
    step = places[rows] - places[before] + np.einsum(
        "nij,njk,nk->ni", correction, hands[before] - hands[rows], pivots[rows])
    # each run's steps added up from its own hold, one sample after another (a cumulative
    # sum over the whole batch would carry the rounding of other signs' steps into this one)
    total = np.zeros((len(hands), 3))
    position = rows - start
    for offset in range(1, int(position.max(initial=0)) + 1):
        at = np.flatnonzero(position == offset)
        total[rows[at]] = total[rows[at] - 1] + step[at]
    targets = reached_wrist[start] + total[rows]
    return rows, targets, targets + np.einsum("nij,njk,nk->ni", correction, hands[rows],
                                              pivots[rows])


def chained_runs(anchors: np.ndarray, stroke: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """Per row, whether it is a stroke row whose whole run (the stroke rows after one hold)
    is ``usable`` (N,): :func:`stroke_chain` takes whole runs only."""
    ok = stroke & usable & (anchors >= 0)
    whole = np.ones(len(anchors), bool)
    np.logical_and.at(whole, np.maximum(anchors[stroke], 0), ok[stroke])
    return ok & whole[np.maximum(anchors, 0)]


FOLLOW_ROUNDS = 4
"""Re-solves of stroke samples whose hand's centre the arm's limits still keep off the
stroke's way (each moves the wrist target by what is left of the miss)."""


FOLLOW_TOLERANCE_M = 0.005
"""A stroke sample whose hand's centre is nearer than this to its way is not re-solved."""


FOLLOW_TURN_DEGREES = 90.0
"""The most a re-solve of a stroke sample may turn the hand from its first solution."""


def follow_again(body: BodyModel, side: str, solved: ArmRows, rows: np.ndarray,
                 targets: np.ndarray, hands: np.ndarray, pivots: np.ndarray,
                 wanted: np.ndarray, swivel: np.ndarray, pronation: np.ndarray) -> None:
    """Re-solve rows ``rows`` of ``solved`` (stroke samples solved for wrist ``targets`` and
    hands ``hands``, (n, 3) and (n, 3, 3), with the candidate ``swivel`` and forearm turn
    ``pronation`` (n,) of their hold) whose pivot (``pivots``, wrist frame, (n, 3)) misses
    ``wanted`` (n, 3), up to ``FOLLOW_ROUNDS`` times, with the wrist target moved by the
    miss: the limits of the wrist and forearm may leave the hand short of the turn asked
    for, and the hand's centre then off the arrow's way by the turn's sweep.  A re-solve is
    kept only where it comes nearer and turns the hand no more than ``FOLLOW_TURN_DEGREES``
    from the first solution (a wrist that flips over to reach is a jump, not a path); clamp
    counts add up."""
    at = np.arange(len(rows))   # into targets, hands, pivots and wanted
    aimed = targets.copy()
    first = solved.hand[rows].copy()
    for _ in range(FOLLOW_ROUNDS):
        miss = wanted[at] - solved.wrist[rows[at]] - np.einsum(
            "nij,nj->ni", solved.hand[rows[at]], pivots[at])
        far = np.linalg.norm(miss, axis=-1) > FOLLOW_TOLERANCE_M
        if not far.any():
            return
        at, miss = at[far], miss[far]
        aimed[at] += miss
        again = ArmRows.of(solve_arms(body.skeleton, side, aimed[at], hands[at],
                                      swivel=swivel[at], pronation=pronation[at]), side)
        again_miss = wanted[at] - again.wrist - np.einsum("nij,nj->ni", again.hand, pivots[at])
        turned = (np.einsum("nij,nij->n", again.hand, first[at]) - 1) / 2
        nearer = ((np.linalg.norm(again_miss, axis=-1) < np.linalg.norm(miss, axis=-1))
                  & (turned > np.cos(np.radians(FOLLOW_TURN_DEGREES))))
        again.clamped[:] += solved.clamped[rows[at]]
        solved.put(rows[at[nearer]], ArmRows(*(getattr(again, f)[nearer]
                                               for f in ARM_ROW_FIELDS)))
        at = at[nearer]


FLIP_DEGREES = 90.0
"""A joint turning further than this between two samples of a stroke flips the arm over."""


SINK_M = 0.02
"""A stroke sample whose hand sinks deeper than this into the torso (before the torso pushes it
out: :mod:`.reach`) is placed badly."""


def steadier_runs(body: BodyModel, side: str, torso_points: np.ndarray, travels: np.ndarray,
                  along: ArmRows, arms: np.ndarray, stroke: np.ndarray, chained: np.ndarray,
                  anchors: np.ndarray, plain: np.ndarray, hands: np.ndarray,
                  swivel: np.ndarray, pronation: np.ndarray, pivots: np.ndarray,
                  wanted: np.ndarray) -> None:
    """Runs of :func:`stroke_chain` that go badly (:func:`_run_badness`: the arm flips over
    between two samples, counted from their hold's pose, ``arms`` (N, 4, 4) at the hold rows,
    or the hand, by its ``torso_points`` (N, K, 3, wrist frame), sinks into the torso) solved
    again for the ``plain`` wrist targets (N, 3: the hand placed by its touching point all
    along), with each row's ``swivel`` and ``pronation`` (per chained row), and kept where
    that goes better, counting against it how far its hand's centre (``pivots``, wrist
    frame, per chained row; ``travels`` (N,) the rows that travel) goes off the way it is
    asked to go (``wanted``, from :func:`stroke_chain`; :func:`off_way`): placed by its
    touching point, a hand that turns as it goes swings its centre off the arrow's way
    (measured on the dev dictionary: 11 strokes go the arrow's way, DIME, INSTRUCTOR and
    BREASTPLATE among them, for 4 that no longer do).  Where a
    stroke turns a hand the arm's limits do not let it turn, carrying the hand's centre may
    ask the arm to flip over (the flip would slow the whole sign down: no joint turns faster
    than the timing allows), and near the body it may take the hand into the torso (pushed
    out again, it flips too)."""
    rows = np.flatnonzero(chained)
    if not len(rows):
        return
    at = (np.cumsum(stroke) - 1)[rows]   # into along
    points = torso_points[rows]
    posed = arms.copy()
    posed[stroke] = along.arm
    bad = _run_badness(body, posed, along.wrist[at], along.hand[at], points, rows, anchors)
    redo = bad > 1.0
    if not redo.any():
        return
    again = ArmRows.of(solve_arms(body.skeleton, side, plain[rows[redo]], hands[rows[redo]],
                                  swivel=swivel[redo], pronation=pronation[redo]), side)
    posed[rows[redo]] = again.arm
    off = off_way(again.wrist + np.einsum("nij,nj->ni", again.hand, pivots[redo]),
                   wanted[redo], travels[rows[redo]], anchors[rows[redo]])
    better = np.maximum(_run_badness(body, posed, again.wrist, again.hand, points[redo],
                                     rows[redo], anchors), off) < bad[redo]
    along.put(at[redo][better], ArmRows(*(getattr(again, f)[better] for f in ARM_ROW_FIELDS)))


OFF_WAY_DEGREES = 45.0
"""A travelling stroke's hand centre that goes further than this off the way it is asked to go
(from the run's first sample) is read as going another way (a viewer, and the conformance
judge, read an arrow's direction within 45 degrees)."""


OFF_WAY_FROM_M = 0.02
"""The way is measured only at samples this far along it from the run's first."""


def off_way(centres: np.ndarray, wanted: np.ndarray, travels: np.ndarray,
             runs: np.ndarray) -> np.ndarray:
    """Per row (``runs`` (n,) its run's hold, rows of a run together and in time order), the
    largest angle of any travelling sample of its run between the way its hand's centre went
    from the run's first sample (``centres`` (n, 3)) and the way it was asked to go
    (``wanted``), in ``OFF_WAY_DEGREES``."""
    _, first, run = np.unique(runs, return_index=True, return_inverse=True)
    went, asked = centres - centres[first[run]], wanted - wanted[first[run]]
    far = travels & (np.linalg.norm(asked, axis=-1) > OFF_WAY_FROM_M)
    cos = np.einsum("ni,ni->n", went, asked) / np.maximum(
        np.linalg.norm(went, axis=-1) * np.linalg.norm(asked, axis=-1), 1e-12)
    angle = np.where(far, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))), 0.0)
    worst = np.zeros(len(first))
    np.maximum.at(worst, run, angle)
    return worst[run] / OFF_WAY_DEGREES


def _run_badness(body: BodyModel, arms: np.ndarray, wrist: np.ndarray, hand: np.ndarray,
                 points: np.ndarray, rows: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """Per row of ``rows`` (runs each following their hold ``anchors`` directly; ``wrist``,
    ``hand`` and the torso ``points`` of the hand (wrist frame) per row), how badly its run
    goes: the largest turn of any joint of ``arms`` (N, joints, 4) between two of its samples
    in ``FLIP_DEGREES``, or the deepest its hand sinks into the torso in ``SINK_M``, whichever
    is worse (above 1: bad)."""
    step = np.degrees(angles_between(arms[rows], arms[rows - 1]).max(axis=-1)) / FLIP_DEGREES
    placed = wrist[:, None] + np.einsum("nij,nkj->nki", hand, points)
    sink = body.torso_exit(placed, TORSO_MARGINS_M).max(axis=-1) / SINK_M
    worst = np.zeros(len(arms))
    np.maximum.at(worst, anchors[rows], np.maximum(step, sink))
    return worst[anchors[rows]]


STROKE_FLIP_DEGREES = 45.0
"""A travelling stroke's sample whose hand turns further than this from the sample before has
been flipped over by the arm (:func:`unflipped_runs`; the dev dictionary measured 90 and 60
degrees, and 30 beyond the turn the stroke asks for, worse)."""


STROKE_LOST_M = 0.02
"""A travelling stroke's sample whose hand's centre the arm leaves further than this from its
way has lost it as a flip does (:func:`unflipped_runs`; its way starts at the hand's centre as
its hold was solved).  Measured on the dev dictionary: 1 cm puts 13 strokes fewer on their
way than 2 cm, 3 cm 4 fewer, and counting only a jump of 3 cm from the sample before (the
drift of several samples left alone) 9 fewer still."""


def unflipped_runs(body: BodyModel, side: str, solved: ArmRows, rows: np.ndarray,
                   followed: np.ndarray, anchors: np.ndarray, reached_hand: np.ndarray,
                   travels: np.ndarray, pivots: np.ndarray, wanted: np.ndarray,
                   swivel: np.ndarray, pronation: np.ndarray) -> None:
    """Re-solve the samples of each run of :func:`stroke_chain` from the first one whose hand
    the arm flipped over (turned more than ``STROKE_FLIP_DEGREES`` from the sample before it, or
    from the hold for the first) or left off its way (``STROKE_LOST_M``) to the run's end, with
    the hand kept as the sample before the flip reached it and the hand's centre (``pivots``,
    wrist frame) on its way (``wanted``); in a run that only lost its way (no flip), a sample's
    re-solve with the hold's elbow is kept where it leaves the centre no further off than
    that; only strokes that travel (``travels``, (N,)): a turn in place is its turn.
    ``rows`` index ``solved`` and ``followed`` the plan's rows, (n,) each, in time order;
    ``reached_hand`` (N, 3, 3) is the holds' solved hand.

    Where a stroke asks the hand to turn further than the wrist and forearm go (a palm turned
    over as the hand curves down), the arm's solution past its limits flips the hand around
    and swings its centre 15-20 cm off the arrow's way (measured); a hand that stops turning
    where its limits stop it keeps the path, and the hold after turns it the rest.  Where the
    hold's elbow and forearm cannot keep the hand so (its forearm turned the long way round,
    say: EARLY's fingertip brushing the chest and going forward, the hand turned 135 degrees
    from the one kept), the elbow and forearm are chosen afresh for those samples (measured
    on the dev dictionary: 28 more strokes go the arrow's way, 8 more signs keep the timing,
    3 more hands sink into the torso).  A sample the arm swings 15 cm forward of a curve
    with its hand barely turned (WELCOME: the hold's elbow and the turn asked put the wrist
    past what the arm reaches so) has lost the way as a flip does (measured on the dev
    dictionary: 98 more strokes go the arrow's way, 34 fewer curves leave their plane; held to
    the lost run's test, the re-solves of flipped runs cost 5 strokes, MR. among them)."""
    if not len(rows):
        return
    first = followed - 1 == anchors[followed]
    before = np.where(first[:, None, None], reached_hand[anchors[followed]],
                      solved.hand[np.maximum(rows - 1, 0)])
    moving = travels[followed]
    turned = np.degrees(matrix_angles(solved.hand[rows], before)) > STROKE_FLIP_DEGREES
    miss = np.linalg.norm(wanted - solved.wrist[rows]
                          - np.einsum("nij,nj->ni", solved.hand[rows], pivots), axis=-1)
    lost = miss > STROKE_LOST_M
    flipped = (turned | lost) & moving
    if not flipped.any():
        return
    run = np.cumsum(first) - 1
    starts = np.flatnonzero(first)
    ends = np.append(starts[1:], len(rows))
    at, kept, by_turn = [], [], []
    for r in np.unique(run[flipped]):   # the few runs that flip
        f = starts[r] + int(np.argmax(flipped[starts[r]:ends[r]]))
        # a sample that turns in place keeps its own turn
        frozen = [i for i in range(f, ends[r]) if moving[i]]
        at.extend(frozen)
        kept.extend([before[f]] * len(frozen))
        by_turn.extend([bool(turned[f])] * len(frozen))
    at = np.array(at)
    hand = np.array(kept)
    by_turn = np.array(by_turn, bool)
    again = ArmRows.of(solve_arms(body.skeleton, side,
                                  wanted[at] - np.einsum("nij,nj->ni", hand, pivots[at]), hand,
                                  swivel=swivel[at], pronation=pronation[at]), side)
    again_miss = np.linalg.norm(wanted[at] - again.wrist
                                - np.einsum("nij,nj->ni", again.hand, pivots[at]), axis=-1)
    steady = np.degrees(matrix_angles(again.hand, hand)) <= STROKE_FLIP_DEGREES
    # a run that only lost its way takes the hold's elbow only where it is no further off
    steady &= by_turn | (again_miss < np.maximum(miss[at], STROKE_LOST_M))
    solved.put(rows[at[steady]], ArmRows(*(getattr(again, f)[steady] for f in ARM_ROW_FIELDS)))
    loose = np.flatnonzero(~steady)   # the hold's candidate cannot keep the hand
    if len(loose):
        free = ArmRows.of(solve_arms(body.skeleton, side, wanted[at[loose]] - np.einsum(
            "nij,nj->ni", hand[loose], pivots[at[loose]]), hand[loose]), side)
        ok = np.degrees(matrix_angles(free.hand, hand[loose])) <= STROKE_FLIP_DEGREES
        solved.put(rows[at[loose[ok]]], ArmRows(*(getattr(free, f)[ok] for f in ARM_ROW_FIELDS)))


TURN_ROOM = 0.5
"""A turn in place whose hand the arm turns less than this share of the turn asked (at its
furthest from the hold) is tried the other way round, and a twist or shake about the
forearm as the hold holds it (:func:`roomier_turns`)."""


def turns_in_place(samples: list[Sample]) -> np.ndarray:
    """Per sample (N,), whether it turns the hand without travelling (what
    :func:`roomier_turns` may take another way)."""
    return np.array([x.turn != 0.0 and not x.travels for x in samples], bool)


def roomier_turns(body: BodyModel, side: str, samples: list[Sample], hands: np.ndarray,
                  turning: np.ndarray, anchors: np.ndarray, held: ArmRows,
                  hold_rows: np.ndarray) -> np.ndarray:
    """``hands`` (N, 3, 3) with the turns in place ``turning`` (N,) of each run (the stroke
    samples after one hold, ``anchors``) made another way where the arm's limits leave the
    hand short of ``TURN_ROOM`` of the turn asked: the other way round, else (a twist or a
    shake) about the forearm's axis as its hold is solved, the asked way round, else the
    other, the first of them that turns the hand that far (else whichever turns it furthest:
    measured on the dev dictionary, the furthest of all stretches more signs past the timing
    rule's 2.5 seconds for no more turns read).  Each way is tried at the hold's wrist with
    the hold's candidate and forearm turn (``held``, solved for the rows ``hold_rows``): a
    turn in place keeps the wrist near.

    A twist's arc is drawn about a line across the hand as often as along it, and its sense
    then is the reader's: a palm up turned further up is a forearm past its limits (the hand
    stays), turned down it is the twist a signer makes.  A flex or twist from a hold already
    at the wrist's limit toward the arrow goes the other way first and comes back to it,
    which is the flapping the arrow shows; a twist that undoes the change of orientation
    written with it adds to it instead.  And a twist is the forearm's (Lessons in
    SignWriting, rotation): where the hold bends the wrist, the fingers no longer run along
    the forearm (:func:`.samples.twist_axis` takes them for it) and a turn about them asks
    the wrist for what only the forearm does."""
    rows = np.flatnonzero(turning)
    if not len(rows):
        return hands
    start = np.searchsorted(hold_rows, anchors[rows])   # into held
    runs, run = np.unique(anchors[rows], return_inverse=True)
    wanted = _furthest(np.radians(np.abs([samples[r].turn for r in rows])), run, len(runs))
    as_asked = _reached(body, side, held, start, hands[rows])
    short = (_furthest(as_asked, run, len(runs)) < TURN_ROOM * wanted)[run]
    if not short.any():
        return hands
    rows, start, run = rows[short], start[short], run[short]
    asked = [samples[r] for r in rows]
    forearm = _forearm_axes(body, side, held.hand[start], held.arm[start, 3])
    axes = np.array([x.turn_axis for x in asked], float)
    sense = np.sign(np.einsum("ni,ni->n", axes, forearm))
    about = np.where(sense == 0.0, 1.0, sense)[:, None] * forearm
    angles = np.radians([x.turn for x in asked])
    # the other way round, about the forearm, about it the other way round
    ways = ((axes, -angles), (about, angles), (about, -angles))
    blended = blended_orientations(body, side, asked)
    toward = np.array([x.turn_toward for x in asked], bool)
    tried = np.stack([hands[rows]] + [turned_orientations(body, side, blended, way, toward, angle)
                                      for way, angle in ways])
    # the asked way as measured above; the other three in one solve
    others = _reached(body, side, held, np.tile(start, len(ways)),
                      tried[1:].reshape(-1, 3, 3)).reshape(len(ways), -1)
    reached = [as_asked[short], *others]
    twists = np.array([not x.turn_toward for x in asked])
    for k in (2, 3):   # a flex bends the wrist: it has no forearm axis
        reached[k] = np.where(twists, reached[k], -1.0)
    furthest = np.stack([_furthest(r, run, len(runs)) for r in reached])
    chosen = hands.copy()
    enough = furthest >= TURN_ROOM * wanted
    way = np.where(enough.any(axis=0), np.argmax(enough, axis=0), np.argmax(furthest, axis=0))
    chosen[rows] = tried[way[run], np.arange(len(rows))]
    return chosen


def _reached(body: BodyModel, side: str, held: ArmRows, start: np.ndarray, hands: np.ndarray
             ) -> np.ndarray:
    """How far (radians) the arm turns each of ``hands`` (n, 3, 3) from its hold (``held``
    rows ``start``), solved at the hold's wrist with the hold's candidate and forearm turn."""
    solved = solve_arms(body.skeleton, side, held.wrist[start], hands,
                        swivel=held.swivel[start], pronation=held.pronation[start])
    return matrix_angles(solved.hand, held.hand[start])


def _furthest(values: np.ndarray, run: np.ndarray, runs: int) -> np.ndarray:
    """The largest of ``values`` (n,) in each of ``runs`` runs (``run`` (n,) numbers them)."""
    found = np.full(runs, -1.0)
    np.maximum.at(found, run, values)
    return found


def _forearm_axes(body: BodyModel, side: str, hands: np.ndarray, wrists: np.ndarray
                  ) -> np.ndarray:
    """The forearm's long axis (n, 3, world) of arms whose hands are ``hands`` (n, 3, 3) with
    the wrist's local rotations ``wrists`` (n, 4, w x y z): the elbow's frame is the hand's
    with the wrist's turn taken off, and the forearm runs from the elbow to the wrist."""
    prefix = "r_" if side == "right" else "l_"
    along = np.asarray(body.skeleton.offset(prefix + "wrist"), float)
    forearm = np.einsum("nij,nkj->nik", hands, matrix_from_q_wxyz(wrists))
    return forearm @ (along / np.linalg.norm(along))
