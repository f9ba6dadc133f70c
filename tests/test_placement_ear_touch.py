"""The ears are touched from the side (lexicon/sites.tsv ``outward`` of r_ear and l_ear), and
by a hand written above the head circle from above (analyse/placement.py ``side_of_touch``:
``r_ear_above``); the reading keeps the ear written.  Along the ear's offset from the earlobe
(up) a touch came from above for every hand, and the wrist sat on the ear with the hand held
over the head (PHONE)."""

import numpy as np

from slcompile.analyse import analyse
from slcompile.body.skeleton import load_skeleton
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.phonology import Articulator
from slcompile.lexicon.sites import load_sites
from slcompile.resolve import compose
from slcompile.solve.body import BodyModel
from slcompile.syntax import parse
from slcompile.syntax.fsw import read_sign

RIGHT = Articulator.RIGHT_HAND
PHONE = "AS19a02S20600S2ff00M535x529S2ff00482x483S19a02515x488S20600506x518"
"""The Y hand written right of the circle, the touch star at the ear (sgn4 PHONE)."""
GOVERNMENT = ("AS10033S2a20cS20500S10021S2ff00M564x518S10021534x459S10033510x470S2a20c536x485"
              "S2ff00482x483S20500520x487")
"""The index hand written above and right of the circle, the touch star at the ear."""


def touched_sites(fsw):
    sign = read_sign(fsw)
    plan = compose(sign, analyse(sign), name="x")
    return [h.key.site for phase in plan.phases for side, h in phase.hands
            if side == "right" and h.key.contact]


def test_a_hand_beside_the_head_touches_the_ear_itself_from_the_side():
    assert set(touched_sites(PHONE)) == {"r_ear"}
    body = BodyModel(load_skeleton())
    assert np.dot(body.outward("r_ear"), [-1.0, 0.0, 0.0]) > 0.5
    assert np.dot(body.outward("l_ear"), [1.0, 0.0, 0.0]) > 0.5


def test_a_hand_above_the_head_touches_the_ear_from_above():
    segments = analyse(read_sign(GOVERNMENT)).timeline(RIGHT)
    assert "r_ear" in [s.contact.site for s in segments if s.contact]
    assert "r_ear_above" in touched_sites(GOVERNMENT)
    sites, body = load_sites(), BodyModel(load_skeleton())
    assert sites["r_ear_above"].position == sites["r_ear"].position
    assert body.outward("r_ear_above")[1] > 0.5 and body.outward("r_ear_above")[0] < 0


def test_phone_s_hand_stays_beside_the_head():
    out = compile_to_gltf([parse(PHONE)], avatar=choose_avatar("man"), mesh=False)
    report = judge(out.gltf.glb(), only=["location", "contact"], examples=10)
    assert report["location"].failures == [] and report["location"].passed == 1
    assert report["contact"].failures == []
