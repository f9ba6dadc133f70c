"""A hand written beside the head circle that touches the middle of the face (or, written below
and beside it, the underside of the chin) stays on that side of the face: it touches the site's
side (analyse/placement.py ``side_of_touch``; the ``*_under_chin_side`` sites of
lexicon/sites.tsv), and where the arm still brings its middle knuckle across the middle of the
face the touch slides toward the hand's side (solve/touch.py ``touch_beside``)."""

import numpy as np

from test_placement_ear_touch import touched_sites

from slcompile.analyse import analyse
from slcompile.body.skeleton import load_skeleton
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.phonology import Articulator
from slcompile.lexicon.sites import load_sites
from slcompile.solve.body import BodyModel
from slcompile.solve.touch import BESIDE_SITES, FROM_BELOW
from slcompile.syntax import parse
from slcompile.syntax.fsw import read_sign

RIGHT = Articulator.RIGHT_HAND
LIE = "AS10012S26602S20e00S33b00M542x535S33b00482x483S10012512x517S20e00499x523S26602462x518"
"""The index hand written below and right of the circle, the star under the chin (sgn4 LIE)."""
MAN = ("AS14c10S20500S22b04S20500S30000S38520M518x557S30000482x483S22b04465x497S20500494x469"
       "S20500497x536S14c10467x460S14c10472x526")
"""The right open hand written left of the circle, its star at the forehead (sgn4 MAN): the
fingertip touching the forehead's left side turned the hand so that its knuckle crossed to
the right of the middle of the face."""


def test_a_hand_written_below_and_beside_the_head_touches_under_the_chin_on_its_side():
    assert touched_sites(LIE)[0] == "r_under_chin_side"
    segments = analyse(read_sign(LIE)).timeline(RIGHT)
    assert [s.contact.site for s in segments if s.contact][0] == "under_chin"


def test_the_under_chin_sides_lie_to_their_side_and_are_reached_from_below():
    sites, body = load_sites(), BodyModel(load_skeleton())
    middle = np.array(sites["under_chin"].position)
    for name, sign in (("r_under_chin_side", -1.0), ("l_under_chin_side", 1.0)):
        offset = np.array(sites[name].position) - middle
        assert sign * offset[0] > 0.01 and np.allclose(offset[1:], 0.0)
        assert FROM_BELOW[name] == FROM_BELOW["under_chin"]
        assert np.allclose(body.outward(name), body.outward("under_chin"))
        assert BESIDE_SITES[name] == sign


def test_every_side_site_slid_along_is_a_body_site_on_its_side():
    sites = load_sites()
    for name, sign in BESIDE_SITES.items():
        assert name in sites and sign * sites[name].position[0] > 0.0


def test_the_knuckle_of_a_hand_written_beside_the_head_stays_on_its_side():
    out = compile_to_gltf([parse(MAN)], avatar=choose_avatar("man"), mesh=False)
    report = judge(out.gltf.glb(), only=["location", "contact"], examples=10)
    assert report["location"].failures == [] and report["location"].passed == 2
    assert report["contact"].failures == []
