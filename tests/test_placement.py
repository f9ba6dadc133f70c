"""Contact sites read against the head circle (analyse/placement.py): a star read as the
touching hand's own shoulder is read at the hand's written place; a hand written below the
circle touches the lower face from below, under the chin (lexicon/README-reading.md)."""

from slcompile.analyse import analyse
from slcompile.ir.phonology import Articulator
from slcompile.lexicon.sites import load_sites
from slcompile.syntax.fsw import read_sign

RIGHT, LEFT = Articulator.RIGHT_HAND, Articulator.LEFT_HAND


def contact_hold(fsw, articulator=RIGHT):
    return next(s for s in analyse(read_sign(fsw)).timeline(articulator) if s.contact)


def test_own_shoulder_star_is_read_at_the_hand():
    """BIRTHDAY: the star below-right of a hand written beside the face is nearest the right
    shoulder on the page, which the right arm cannot touch; the hand's place says the cheek."""
    hold = contact_hold("M544x548S14410519x493S30006482x483S20f00513x527S22510518x479"
                        "S22f04514x541")
    assert hold.contact.site == "r_cheek"


def test_own_shoulder_star_of_a_hand_below_goes_under_the_chin():
    """SAY: a hand below the head, its star beside it toward the shoulder: the mouth at the
    hand's place, touched from below."""
    hold = contact_hold("M532x543S30c00482x483S10000487x513S20600510x521")
    assert hold.contact.site == "under_chin"


def test_lower_face_contact_of_a_hand_below_is_under_the_chin():
    """THANK-YOU: the star inside the circle (mouth) of a hand written below it: the hand stays
    below the chin, touching it from below."""
    fsw = "M526x545S15d00501x516S2ff00482x482S15d08474x529S20500516x512"
    hold = contact_hold(fsw)
    sites = load_sites()
    assert hold.contact.site == "under_chin"
    assert hold.location.target[1] < sites["chin"].position[1]


def test_lower_face_contact_of_a_hand_beside_is_kept():
    """A hand written beside the circle (not below) keeps the star's own reading."""
    hold = contact_hold("M560x560S2ff00482x482S15a00521x500S20500512x510")
    assert hold.contact.site == "r_cheek"


def test_other_shoulder_is_kept():
    """A left hand (rotation 8) touching the right shoulder can reach it: the star's reading
    stays."""
    hold = contact_hold("M560x560S2ff00482x482S15a38500x540S20500519x530", LEFT)
    assert hold.contact.site == "r_shoulder"


def test_under_chin_is_below_the_chin_and_off_the_page():
    sites = load_sites()
    assert sites["under_chin"].position[1] < sites["chin"].position[1]
    assert not sites["under_chin"].on_page


def test_shoulder_star_of_a_hand_below_at_the_face_goes_under_the_chin():
    """WATER: the W hand written below the circle at the chin, its star drawn out to its left
    (nearest the left shoulder on the page): the hand's place says the chin, touched from
    below."""
    hold = contact_hold("M518x542S18717490x518S30004482x483S20600467x518")
    assert hold.contact.site == "under_chin"


def test_ear_star_of_a_hand_below_at_the_face_is_the_lower_cheek_from_below():
    """HOME: the flat-O written under the face, its star beside the circle at the ear's height:
    the cheek on that side, touched from below, under the chin."""
    hold = contact_hold("AS18517S20500S30004M531x546S30004482x482S20500521x495S18517500x519")
    sites = load_sites()
    assert hold.contact.site == "r_cheek_below"
    assert sites["r_cheek_below"].position[1] < sites["r_cheek"].position[1]
