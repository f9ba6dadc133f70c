"""Touches the written orientation keeps from their site (slcompile/solve/turned.py,
``touch_turned``): the hand turned a little, never past what the eye reads as written, so
that it reaches the body or the other hand."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.body import load_skeleton
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.solve.arm_rows import ArmRows, sample_orientations
from slcompile.solve.arms import solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.samples import Sample
from slcompile.solve.touch import CONTACT_GAP_M, touch_again, touch_candidates, touch_named
from slcompile.solve.turned import (HAND_TURN_ANGLES, HAND_TURNS, MAX_TURN, TURNED_TOUCH_M,
                                    touch_turned)
from slcompile.syntax import parse

BODY = BodyModel(load_skeleton())


def _row(site: str, palm, finger, point: str = "middle_tip") -> Sample:
    return Sample(phase=0, fraction=1.0, site=site, offset=(0.0, 0.0, 0.0), point=point,
                  palm_start=palm, finger_start=finger, palm=palm, finger=finger, blend=1.0,
                  handshape="S15a", curl=0.0, turn_axis=(0.0, 0.0, 0.0), turn=0.0,
                  turn_toward=False, contact=True)


def _touched(rows: list[Sample]):
    """The rows solved the way solve/reach.py solves touching holds on a body site, up to
    (not including) the turn; with the places, normals and the miss of each."""
    hands = sample_orientations(BODY, "right", rows)
    touch = touch_candidates(BODY, "right", rows)
    normals = np.array([BODY.outward(r.site) for r in rows])
    places = np.array([BODY.site(r.site) for r in rows])
    points, skin = touch.pick(hands, normals)
    targets = places + (CONTACT_GAP_M + skin)[:, None] * normals - np.einsum(
        "nij,nj->ni", hands, points)
    solved = ArmRows.of(solve_arms(BODY.skeleton, "right", targets, hands), "right")
    contact = np.ones(len(rows), bool)
    targets = touch_again(BODY, "right", solved, targets, hands, touch, places, normals,
                          contact, CONTACT_GAP_M)
    targets, _ = touch_named(BODY, "right", solved, targets, hands, touch, places, normals,
                             contact, CONTACT_GAP_M)
    return solved, targets, hands, touch, places, normals, contact


def _miss(solved, touch, places, normals) -> np.ndarray:
    points, skin = touch.pick(solved.hand, normals)
    actual = solved.wrist + np.einsum("nij,nj->ni", solved.hand, points)
    return np.linalg.norm(places + (CONTACT_GAP_M + skin)[:, None] * normals - actual, axis=-1)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip((np.einsum("nij,nij->n", a, b) - 1) / 2, -1.0, 1.0))


def test_the_turns_are_rotations_about_the_body_s_axes_both_ways():
    assert np.allclose(HAND_TURNS @ np.transpose(HAND_TURNS, (0, 2, 1)), np.eye(3))
    assert np.allclose(np.linalg.det(HAND_TURNS), 1.0)
    rest = np.tile(np.eye(3), (len(HAND_TURNS), 1, 1))
    assert np.allclose(_angle(HAND_TURNS, rest), HAND_TURN_ANGLES)
    # each turn has its opposite, and none is the identity
    inverse = np.transpose(HAND_TURNS, (0, 2, 1))
    assert all(np.abs(HAND_TURNS - m).max(axis=(1, 2)).min() < 1e-12 for m in inverse)
    assert HAND_TURN_ANGLES.min() > 0


def test_a_flat_hand_laid_on_the_chest_fingers_forward_turns_to_reach_it():
    # palm down, fingers forward and across to the signer's left, on the right of the chest:
    # with the hand as written the arm cannot bring any of its points there (ORDINARY's hand,
    # fingers forward and to the right, it now can: the arm's score reads each axis)
    rows = [_row("r_chest", (0.0, -1.0, 0.0), (0.7071, 0.0, 0.7071))]
    solved, targets, hands, touch, places, normals, contact = _touched(rows)
    before = _miss(solved, touch, places, normals)
    assert before[0] > TURNED_TOUCH_M
    written_off = _angle(solved.hand, hands)
    _, turns = touch_turned(BODY, "right", solved, targets, hands, touch, places, normals,
                            contact, CONTACT_GAP_M)
    after = _miss(solved, touch, places, normals)
    assert after[0] < min(0.01, before[0] / 2)
    assert not np.allclose(turns[0], np.eye(3))
    # the hand as the arm holds it stays within what is read as the written orientation
    assert _angle(solved.hand, hands)[0] <= max(written_off[0], MAX_TURN) + 1e-9


def test_a_touch_that_reaches_its_site_is_not_turned():
    # the fingertips touching the chest, fingers pointing at it: reached as written
    rows = [_row("chest", (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))]
    solved, targets, hands, touch, places, normals, contact = _touched(rows)
    assert _miss(solved, touch, places, normals)[0] <= TURNED_TOUCH_M
    wrist = solved.wrist.copy()
    used, turns = touch_turned(BODY, "right", solved, targets, hands, touch, places, normals,
                               contact, CONTACT_GAP_M)
    assert np.allclose(turns[0], np.eye(3)) and np.array_equal(solved.wrist, wrist)
    assert np.array_equal(used, targets)


SIGNS = {
    # dev dictionary entries that touch where the hand as written cannot: a flat hand on the
    # chest, fingers forward (ORDINARY); the fingertips on the right chest (BOARD); the heel
    # of the hand on the other palm (MEDICINE); the thumb tip on the other palm (HOW)
    "ordinary": "M527x534S11551500x474S2e30d474x467S22a04474x492S20500475x508S37c0b478x524"
                "S15a57485x505",
    "board": "AS14710S36d00S20500S20500S2d608M531x515S36d00479x485S20500466x501S20500521x502"
             "S2d608486x503S14710447x486",
    "medicine": "AS1c520S15d38S20500S2f900S2c500M543x524S15d38458x477S20500474x506"
                "S1c520472x479S2c500503x480S2f900473x519",
    "how": "M536x515S1f710504x500S1f748479x500S20500496x486S2b700517x488S2b744464x488",
}


def _spml(signs: dict[str, str]) -> str:
    entries = "".join(f'<entry id="{n}"><term>{fsw}</term><term>{name}</term></entry>'
                      for n, (name, fsw) in enumerate(signs.items(), 1))
    return f'<?xml version="1.0" encoding="UTF-8"?><spml>{entries}</spml>'


def _judged(name: str, rules: list[str]):
    out = compile_to_gltf([parse(_spml({name: SIGNS[name]}))], avatar=choose_avatar("man"),
                          mesh=False)
    return judge(out.gltf.glb(), only=rules)


@pytest.mark.parametrize("name", sorted(SIGNS))
def test_touches_the_written_orientation_keeps_from_their_site_reach_it(name):
    contact = _judged(name, ["contact"]).rules["contact"]
    assert contact.judged >= 1 and contact.passed == contact.judged, contact.failures


# BOARD's stroke after its turned touch (S2d6, along the chest) keeps the thumb's base out of
# the torso too (solve.hands.KEPT_OUT_JOINTS)
@pytest.mark.parametrize("name", sorted(SIGNS))
def test_turned_touches_keep_the_hands_out_of_the_torso(name):
    plausibility = _judged(name, ["plausibility"]).rules["plausibility"]
    assert plausibility.passed == plausibility.judged, plausibility.failures
