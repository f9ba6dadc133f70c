"""Contacts: which point of the hand touches and with what skin (solve/reach), the touches the
arm's limits first keep from their site, which hand a contact star written at an arrowhead
belongs to (analyse/movement), and which of two hands placed by each other touches
(resolve)."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.analyse import analyse
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.phonology import Articulator
from slcompile.resolve import resolve
from slcompile.solve.touch import POINT_NAMES, SKIN_DEPTH_M, Touch
from slcompile.syntax import parse
from slcompile.syntax.fsw import read_sign

RIGHT, LEFT = Articulator.RIGHT_HAND, Articulator.LEFT_HAND
TOWARD_BODY = np.array([[0.0, 0.0, 1.0]])  # a site's outward normal: the hand comes from +Z


def _touch(points: dict[str, tuple[float, float, float]], named: str, chooses: bool) -> Touch:
    """One row of touching candidates: the given points (wrist frame), the others far away."""
    table = np.array([points.get(n, (0.0, 0.0, 1.0)) for n in POINT_NAMES], float)
    return Touch(table[None], np.array([POINT_NAMES.index(named)]), np.array([chooses]))


def test_the_point_that_meets_the_surface_first_touches_with_its_skin():
    # the fingertip is 5 mm further toward the body than the palm's surface; its pad's skin
    # lies beyond it, so it meets the surface first
    touch = _touch({"palm": (0.0, 0.0, -0.010), "middle_tip": (0.0, 0.08, -0.015)},
                   "middle_tip", chooses=True)
    point, skin = touch.pick(np.eye(3)[None], TOWARD_BODY)
    assert np.allclose(point[0], (0.0, 0.08, -0.015))
    assert skin[0] == pytest.approx(SKIN_DEPTH_M["middle_tip"])


def test_the_heel_of_the_hand_touches_only_where_nothing_else_reaches_as_far():
    palm_deep = {"palm": (0.0, 0.05, -0.012), "wrist": (0.0, 0.0, 0.0)}
    assert POINT_NAMES[-1] == "wrist"
    point, _ = _touch(palm_deep, "middle_tip", True).pick(np.eye(3)[None], TOWARD_BODY)
    assert np.allclose(point[0], palm_deep["palm"])  # a tie with the heel: the palm
    # the hand tilted with its fingers away from the body: the heel is nearest
    tilted = {"palm": (0.0, 0.05, 0.02), "middle_tip": (0.0, 0.15, 0.06), "wrist": (0, 0, 0)}
    point, skin = _touch(tilted, "middle_tip", True).pick(np.eye(3)[None], TOWARD_BODY)
    assert np.allclose(point[0], 0.0) and skin[0] == pytest.approx(SKIN_DEPTH_M["wrist"])


def test_a_row_that_names_its_point_keeps_it():
    touch = _touch({"palm": (0.0, 0.05, -0.012), "index_tip": (0.0, 0.1, -0.05)}, "palm",
                   chooses=False)
    point, skin = touch.pick(np.eye(3)[None], TOWARD_BODY)
    assert np.allclose(point[0], (0.0, 0.05, -0.012)) and skin[0] == 0.0


SIGNS = {
    # RECORD (dev dictionary entry 199): the flat hand touching the chest palm up, fingers
    # forward, a pose the arm reaches only with its limits turning the hand (the touch is
    # re-solved for that), then the other hand
    "record": "AS15a37S18520S20500S20500S15a51S15a37S20c00M518x548S15a37483x452S18520493x463"
              "S20500488x479S20500501x479S15a37483x509S15a51486x506S20c00482x535",
    # BODY: both flat hands touching, then again where their arrows end, the stars written
    # there, away from the hands drawn at the start
    "body": "M530x531S15a01507x469S15a07469x469S20500484x520S20500503x520S20500485x486"
            "S20500503x485S22a04502x501S22a14483x501",
}


def test_a_contact_star_at_an_arrowhead_belongs_to_that_hand():
    r = analyse(read_sign(SIGNS["body"]))
    assert "SW303" not in [d.code for d in r.diagnostics]
    assert not r.unrealised
    for hand in (RIGHT, LEFT):
        contacts = [s.contact for s in r.timeline(hand) if s.contact is not None]
        assert len(contacts) == 2  # at the start and where the arrow ends
    ends = [s for s in r.timeline(RIGHT) if s.contact is not None][-1]
    assert ends.kind == "hold" and len(ends.contact.symbols) == 1


def test_a_contact_far_from_every_hand_and_arrow_is_still_reported():
    r = analyse(read_sign("M700x700S15a30300x300S22a04300x340S20500650x650"))
    assert "SW303" in [d.code for d in r.diagnostics]


def _spml(signs: list[tuple[str, str]]) -> str:
    entries = "".join(f'<entry id="{n}"><term>{fsw}</term><term>{name}</term></entry>'
                      for n, (name, fsw) in enumerate(signs, 1))
    return f'<?xml version="1.0" encoding="UTF-8"?><spml>{entries}</spml>'


def test_touches_reach_their_site_for_the_judge():
    """The judge measures joint centres within 3 cm of the site: skin on skin, as a signer's
    hand touches, passes it."""
    out = compile_to_gltf([parse(_spml(list(SIGNS.items())))], avatar=choose_avatar("man"),
                          mesh=False)
    contact = judge(out.gltf.glb(), only=["contact"]).rules["contact"]
    assert contact.judged >= 5 and contact.passed == contact.judged, contact.failures


RECTANGLE = "M534x540S10021504x475S10029468x475S20500497x460S24302507x503S2431a467x503S20500494x529"
"""sgn4 RECTANGLE: the index fingers touch (star 2), trace the rectangle apart and down, and
touch again at the end (star 5, written for the left hand, while the right stays placed by its
first touch)."""


def test_a_hand_touching_the_hand_placed_by_it_keeps_its_touch():
    sign = read_sign(RECTANGLE)
    plan = resolve(sign, analyse(sign), name="rectangle")
    last = plan.phases[-1]
    right, left = last.hand("right"), last.hand("left")
    assert right.key.site == "other_hand" and right.key.contact is None
    assert left.key.site == "other_hand" and left.key.contact == "touch"
    assert 5 in left.symbols


COINS = ("AS1ce47S15a37S26503S20500S20500S20500S21400M531x523S15a37480x489S1ce47504x485"
         "S26503492x510S20500489x477S20500478x483S20500469x491S21400513x509")
"""sgn4 COINS: both hands touch each other at the start; then only the right hand moves."""


def test_the_base_hand_of_a_touch_of_both_stays_the_base_while_the_other_moves():
    sign = read_sign(COINS)
    plan = resolve(sign, analyse(sign), name="coins")
    first, *later = [phase.hand("left") for phase in plan.phases]
    assert first.key.site == "neutral" and first.key.contact is None
    assert all(h.key.site == "neutral" and h.key.contact is None for h in later)
