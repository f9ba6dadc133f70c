"""A hand written beside the head circle that touches the middle of the face touches it on its
own side, from that side (analyse/placement.py ``side_of_touch``, used by resolve; the side
sites and their ``outward`` column in lexicon/sites.tsv; solve/body.py ``outward``); the
reading keeps the site written."""

import numpy as np

from slcompile.analyse import analyse
from slcompile.resolve import compose
from slcompile.ir.phonology import Articulator
from slcompile.lexicon.sites import load_sites
from slcompile.solve.body import BodyModel
from slcompile.body.skeleton import load_skeleton
from slcompile.syntax.fsw import read_sign

RIGHT, LEFT = Articulator.RIGHT_HAND, Articulator.LEFT_HAND
MOTHER = "M532x531S2ff00482x483S14c20509x496S20600489x520"
"""The open hand written right of the circle, the touch star at the chin (sgn4 MOTHER)."""
FATHER = "AS14c20S20600S30007M538x518S20600490x471S14c20515x472S2ff00482x483"
"""The same hand right of the circle, the star at the forehead (sgn4 FATHER)."""
CHIN_BELOW = "AS15a00S20500S2ff00M530x545S2ff00482x482S15a00490x520S20500494x512"
"""A flat hand written below the circle, the star at the chin: under the chin, as before."""


def contact_site(fsw, articulator=RIGHT):
    """The site the plan's first touching key touches."""
    sign = read_sign(fsw)
    plan = compose(sign, analyse(sign), name="x")
    return next(h.key.site for phase in plan.phases for side, h in phase.hands
                if side == articulator.value.split("_")[0] and h.key.contact)


def test_the_reading_keeps_the_site_written():
    segments = analyse(read_sign(MOTHER)).timeline(RIGHT)
    assert [s.contact.site for s in segments if s.contact] == ["chin"]


def test_a_hand_written_beside_the_head_touches_the_chin_on_its_side():
    assert contact_site(MOTHER) == "r_chin_side"


def test_a_hand_written_beside_the_head_touches_the_forehead_on_its_side():
    assert contact_site(FATHER) == "r_forehead_side"


CUSTODY = "M545x585S2ff00482x483S14c20518x473S20500511x512S15d5a490x550S20340497x570S28a0d516x555"
"""The open hand written right of the circle, the star at the right cheek (sgn4 CUSTODY)."""


def test_a_hand_written_beside_the_head_touches_its_own_cheek_from_the_side():
    assert contact_site(CUSTODY) == "r_cheek_side"
    body = BodyModel(load_skeleton())
    assert body.outward("r_cheek_side")[0] < -0.3 and body.outward("l_cheek_side")[0] > 0.3
    assert load_sites()["r_cheek_side"].position == load_sites()["r_cheek"].position


def test_a_hand_written_below_the_head_still_touches_under_the_chin():
    assert contact_site(CHIN_BELOW) == "under_chin"


def test_side_sites_lie_toward_their_side_and_face_half_sideways():
    sites, body = load_sites(), BodyModel(load_skeleton())
    for middle in ("forehead", "nose", "mouth", "chin"):
        right, left = sites[f"r_{middle}_side"], sites[f"l_{middle}_side"]
        assert right.position[0] < sites[middle].position[0] < left.position[0]
        assert not right.on_page and not left.on_page
        assert np.dot(body.outward(right.name), [-1.0, 0.0, 0.0]) > 0.5
        assert np.dot(body.outward(left.name), [1.0, 0.0, 0.0]) > 0.5
        assert np.linalg.norm(np.array(right.position) - sites[middle].position) < 0.035


def test_a_site_without_its_own_outward_faces_along_its_offset():
    body = BodyModel(load_skeleton())
    assert np.allclose(body.outward("forehead"), [0.0, 0.0, 1.0])
    assert load_sites()["forehead"].outward is None


def test_a_left_handed_signer_touches_the_mirrored_side():
    # the whole sign is the mirror image: the left hand leads and touches the chin's left side
    sign = read_sign(MOTHER)
    plan = compose(sign, analyse(sign, left_handed=True), name="x")
    sites = [h.key.site for phase in plan.phases for side, h in phase.hands if h.key.contact]
    assert sites and set(sites) == {"l_chin_side"}
