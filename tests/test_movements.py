"""Strokes from arrows and the samples along them: the arrow frame of the diagonal planes, where
a stroke starts after a touch, two hands that stroke while one is placed on the other, and
shakes that reach their extremes."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.conformance.rules import arrow_direction
from slcompile.ir.plan import HandKey, HandPhase, Phase, Plan, Stroke
from slcompile.lexicon.movements import MovementTemplate, load_movements
from slcompile.resolve.paths import _stroke, arrow_frame
from slcompile.solve.samples import (
    keys_per_pass,
    plan_samples,
    steady,
    stroke_start,
    turn_extremes,
)

PALM_DOWN = (0.0, -1.0, 0.0)
FORWARD = (0.0, 0.0, 1.0)


def _key(site="neutral", offset=(0.0, 0.0, 0.0), point="palm", contact=None,
         finger=FORWARD) -> HandKey:
    return HandKey(site=site, offset=offset, palm=PALM_DOWN, finger=finger, handshape="S14c",
                   point=point, contact=contact)


def _line(end) -> Stroke:
    steps = np.linspace(0.0, 1.0, 5)[:, None] * np.asarray(end, float)
    return Stroke(path=tuple(map(tuple, steps.tolist())), kind="straight")


def _plan(*phases: Phase) -> Plan:
    return Plan(name="test", source="test", phases=phases)


# --- the arrow frame ----------------------------------------------------------------------

@pytest.mark.parametrize("plane, depth", [("diagonal_away", 1.0), ("diagonal_towards", -1.0)])
@pytest.mark.parametrize("angle", [0.0, 45.0, 135.0, 180.0, 225.0])
def test_diagonal_arrows_lean_the_named_way_whether_up_or_down(plane, angle, depth):
    # Sutton's four diagonal planes: up-forward, down-forward, up-back, down-back
    _, v, _ = arrow_frame(plane, angle, False)
    assert np.sign(v[2]) == depth
    assert v[1] == pytest.approx(np.cos(np.radians(angle)) / np.sqrt(2), abs=1e-9)


def test_straight_strokes_go_the_way_the_written_arrow_points():
    """Every straight arrow's stroke ends along the direction the writing gives it (the
    judge's reading of the rotation), for every plane with a fixed frame."""
    checked = 0
    for base, template in load_movements().items():
        if not isinstance(template, MovementTemplate) or template.path != "straight":
            continue
        for rotation in "0123456789abcdef":
            arrow = arrow_direction(template, rotation)
            if arrow is None or template.direction(rotation) is None:
                continue
            end = np.asarray(_stroke(base + "0" + rotation, False).path[-1])
            assert float(end @ arrow) / np.linalg.norm(end) > 0.99, (base, rotation)
            checked += 1
    assert checked > 100


# --- where a stroke starts ----------------------------------------------------------------

def test_a_stroke_after_a_touch_starts_where_the_touch_placed_the_hand():
    touch = _key(site="chest", point="knuckles", contact="touch")
    moved = _key(site="chest", offset=(0.0, -0.06, 0.0))
    start = stroke_start(moved, touch)
    assert (start.point, start.contact, start.offset) == ("knuckles", "touch", moved.offset)
    # a stroke from a place elsewhere, or after a plain hold, starts from the key as it is
    assert stroke_start(moved, _key(site="neutral", point="knuckles", contact="touch")) is moved
    assert stroke_start(moved, _key(site="chest")) is moved
    assert stroke_start(moved, None) is moved


def test_a_run_of_strokes_keeps_the_point_of_the_hold_it_started_from():
    touch = _key(site="chest", point="index_tip", contact="strike")
    first = _key(site="chest", offset=(-0.06, 0.0, 0.0))
    second = _key(site="chest", offset=(-0.12, 0.0, 0.0))
    plan = _plan(Phase("hold", (("right", HandPhase(touch)),)),
                 Phase("move", (("right", HandPhase(first, _line((-0.06, 0, 0)))),)),
                 Phase("move", (("right", HandPhase(second, _line((-0.06, 0, 0)))),)))
    samples = plan_samples(plan, "right")
    strokes = [s for s in samples if s.stroke]
    assert {s.point for s in strokes} == {"index_tip"}
    assert all(s.contact for s in strokes)
    # the offsets run on without a jump where one stroke hands over to the next
    xs = [s.offset[0] for s in strokes]
    assert xs == sorted(xs, reverse=True) and xs[-1] == pytest.approx(-0.12)


# --- two hands, one placed on the other -------------------------------------------------------

def test_hands_moving_apart_from_a_touch_each_travel_their_own_arrow():
    right_touch = _key(site="other_hand", point="pinky_tip", contact="touch")
    left_hold = _key(site="neutral", offset=(0.1, 0.0, 0.0))
    right_end = _key(site="other_hand", offset=(-0.12, 0.0, 0.0))
    left_end = _key(site="neutral", offset=(0.22, 0.0, 0.0))
    plan = _plan(
        Phase("hold", (("right", HandPhase(right_touch)), ("left", HandPhase(left_hold)))),
        Phase("move", (("right", HandPhase(right_end, _line((-0.12, 0, 0)))),
                       ("left", HandPhase(left_end, _line((0.12, 0, 0)))))),
        Phase("hold", (("right", HandPhase(right_end)), ("left", HandPhase(left_end)))))
    right = plan_samples(plan, "right")
    # placed against the left hand as it ends the phase, 12 cm further out: the right hand
    # ends 12 cm right of where the touch was, and holds there
    assert right[0].offset == (0.0, 0.0, 0.0)
    assert [s.offset[0] for s in right[1:]][-2:] == [pytest.approx(-0.24)] * 2
    assert right[1].offset[0] < -0.12   # the first key is near the start, in the world


def test_a_hand_without_a_stroke_of_its_own_is_carried_by_the_other():
    right_touch = _key(site="other_hand", point="palm", contact="touch")
    left_hold = _key(site="neutral")
    left_end = _key(site="neutral", offset=(0.0, 0.1, 0.0))
    plan = _plan(
        Phase("hold", (("right", HandPhase(right_touch)), ("left", HandPhase(left_hold)))),
        Phase("move", (("right", HandPhase(right_touch)),
                       ("left", HandPhase(left_end, _line((0, 0.1, 0)))))))
    assert [s.offset for s in plan_samples(plan, "right")] == [(0.0, 0.0, 0.0)] * 2


def test_a_new_touch_on_the_other_hand_is_placed_where_it_is_written():
    right_touch = _key(site="other_hand", point="thumb_tip", contact="touch")
    right_moved = _key(site="other_hand", offset=(-0.06, 0.0, 0.0))
    left_hold = _key(site="neutral")
    left_moved = _key(site="neutral", offset=(-0.06, 0.0, 0.0))
    plan = _plan(
        Phase("hold", (("right", HandPhase(right_touch)), ("left", HandPhase(left_hold)))),
        Phase("move", (("right", HandPhase(right_moved, _line((-0.06, 0, 0)))),
                       ("left", HandPhase(left_moved, _line((-0.06, 0, 0)))))),
        Phase("hold", (("right", HandPhase(right_touch)), ("left", HandPhase(left_moved)))))
    right = plan_samples(plan, "right")
    # moving together as a unit: the right hand ends the stroke where it touched the left
    # (placed against the left hand as it ends the phase), and touches it there again
    assert right[1].offset[0] > 0.05
    assert [s.offset[0] for s in right[-2:]] == [pytest.approx(0.0, abs=1e-9)] * 2


def test_the_other_hands_travel_is_taken_as_it_is_sampled_not_as_its_keys_say():
    # TO BOAST: the left hand's keys stay where the hands met while its strokes go out 8.5 cm
    # and out again (each from that key); the right hand, on it, goes its own way: out with
    # the left's first stroke (the left's travel taken off: 8.5 cm), then on with the left's
    # second (the left ends where it ended the first: nothing taken off)
    right_touch = _key(site="other_hand", point="knuckles", contact="touch")
    left = _key(site="neutral")
    right_out = _key(site="other_hand", offset=(0.085, 0.0, 0.0))
    right_on = _key(site="other_hand", offset=(0.17, 0.0, 0.0))
    plan = _plan(
        Phase("hold", (("right", HandPhase(right_touch)), ("left", HandPhase(left)))),
        Phase("move", (("right", HandPhase(right_out, _line((0.085, 0, 0)))),
                       ("left", HandPhase(left, _line((-0.085, 0, 0)))))),
        Phase("move", (("right", HandPhase(right_on, _line((0.085, 0, 0)))),
                       ("left", HandPhase(left, _line((-0.085, 0, 0)))))))
    right = plan_samples(plan, "right")
    ends = [s.offset[0] for s in right if s.fraction == 1.0]
    assert ends == [pytest.approx(0.0), pytest.approx(0.17), pytest.approx(0.255)]


# --- shakes --------------------------------------------------------------------------------

def test_a_shake_is_sampled_on_its_extremes_at_a_steady_pace():
    stroke = _stroke("S2e200", False)
    swing = load_movements()["S2e2"].shape.segments[0][0].params["deg"]
    assert max(stroke.turn) == pytest.approx(swing / 2)
    assert min(stroke.turn) == pytest.approx(-swing / 2)
    assert turn_extremes(stroke.turn) == 6 and steady(stroke)
    keys = keys_per_pass(stroke)
    assert keys == 12
    hold = _key()
    plan = _plan(Phase("hold", (("right", HandPhase(hold)),)),
                 Phase("move", (("right", HandPhase(hold, stroke)),)))
    turns = [s.turn for s in plan_samples(plan, "right") if s.stroke]
    assert len(turns) == keys
    assert sorted(round(abs(t), 6) for t in turns)[-6:] == [pytest.approx(swing / 2)] * 6


def test_a_travelling_stroke_keeps_its_easing():
    assert not steady(_line((0.0, 0.06, 0.0)))
    assert not steady(_stroke("S2a200", False))  # a single twist turns one way only



# --- which way round ------------------------------------------------------------------------

def _rotation(stroke: Stroke) -> np.ndarray:
    """The stroke's whole turn as a rotation vector (axis x degrees), avatar space."""
    return np.asarray(stroke.turn_axis) * stroke.turn[-1]


def _reflect_x(vector: np.ndarray) -> np.ndarray:
    return vector * np.array([-1.0, 1.0, 1.0])


@pytest.mark.parametrize("base, rotation, mirrored", [
    ("S2a2", "0", "8"),   # a rotation arrow about its own axis, upright (wall plane)
    ("S2a2", "2", "a"),   # the same arrow turned 90 degrees, its glyph mirrored
    ("S24b", "0", "8"),   # a travel rotation (about the travel)
    ("S24e", "0", "8"),   # a travel rotation about the plane's normal
])
def test_a_mirrored_turn_is_the_mirror_image_of_the_turn(base, rotation, mirrored):
    # the mirror image of a turn (the page's left-right flip is the avatar's X) is the
    # opposite turn about the mirrored axis: as a rotation vector (a pseudovector), the
    # reflected vector negated
    plain = _rotation(_stroke(base + "0" + rotation, False))
    image = _rotation(_stroke(base + "0" + mirrored, False))
    assert np.linalg.norm(plain) > 45.0
    assert np.allclose(image, -_reflect_x(plain), atol=1e-6)


@pytest.mark.parametrize("base", ["S24b", "S24e", "S281", "S284"])
def test_a_travel_rotation_drawn_reverse_turns_the_other_way_on_the_same_path(base):
    # fills 3-5 draw the arc in front of the stem (lexicon/movements.tsv)
    plain, reverse = _stroke(base + "00", False), _stroke(base + "30", False)
    assert np.allclose(_rotation(reverse), -_rotation(plain))
    assert reverse.path == plain.path


def test_an_arm_circle_drawn_reverse_goes_the_other_way_round():
    plain, reverse = _stroke("S2e700", False), _stroke("S2e730", False)
    assert plain.closed and reverse.closed
    path, back = np.asarray(plain.path), np.asarray(reverse.path)
    # the same circle, from the same start, the other way round
    assert np.allclose(back, path[::-1] - path[-1], atol=1e-6)
    assert not np.allclose(back[len(back) // 4], path[len(path) // 4], atol=1e-3)
