"""Hand places read against the head circle (analyse/placement.py, lexicon/README-reading.md):
a middle shape of a hand written three times is held where it is written; a hand read at its
own shoulder stands in front of it; a detailed-location symbol keeps the hand on the side of
the head it is written on."""

from slcompile.analyse import analyse
from slcompile.analyse.placement import _head_points
from slcompile.ir.phonology import Articulator
from slcompile.lexicon.settings import load_reading_settings
from slcompile.lexicon.sites import load_sites
from slcompile.syntax.fsw import read_sign

RIGHT, LEFT = Articulator.RIGHT_HAND, Articulator.LEFT_HAND
HIDE = ("AS1f540S2c601S1f540S15a56S2ff00S21404M567x560S15a56528x490S2ff00482x483S1f540532x506"
        "S2c601527x534S1f540494x522S21404552x520")
TRIUMPH = ("AS10050S10058S29709S2ff00S29711M566x550S10050528x520S10058456x520S2ff00482x482"
           "S29711434x473S29709529x474")


def timeline(fsw, articulator=RIGHT):
    return analyse(read_sign(fsw)).timeline(articulator)


def held(segments, index):
    return next(s for s in segments if s.kind == "hold" and index in s.symbols)


def test_a_middle_shape_written_below_the_head_is_below_the_chin():
    """HIDE: the thumb at the ear, then the same fist written below the circle, then the flat
    hand: the middle fist is held below the chin, where it is written."""
    middle = held(timeline(HIDE), 4)
    chin, _ = _head_points()
    assert middle.location is not None
    assert middle.location.target[1] <= chin[1] - load_reading_settings().clear_of_head_m


def test_a_middle_shape_in_open_space_keeps_the_hand_where_it_is():
    """With no head written, shapes written one after another (fingerspelling) change in
    place: the middle one has no place of its own."""
    segments = timeline("AS10000S1f720S14c20M540x520S10000460x490S1f720490x490S14c20520x490")
    middles = [s for s in segments if s.kind == "hold" and s.step not in (0, segments[-1].step)]
    assert middles and all(s.location is None for s in middles)


def test_a_hand_at_its_own_shoulder_stands_in_front_of_it():
    """TRIUMPH: both hands written below and beside the head, at the shoulders on the page:
    each arm holds its hand in front of its own shoulder, below the chin, not at the shoulder
    (which it cannot reach)."""
    sites = load_sites()
    chin, _ = _head_points()
    for articulator, front, shoulder in ((RIGHT, "r_shoulder_front", "r_shoulder"),
                                         (LEFT, "l_shoulder_front", "l_shoulder")):
        location = timeline(TRIUMPH, articulator)[0].location
        assert location.site == front
        assert location.target[2] > sites[shoulder].position[2] + 0.15
        assert location.target[1] < chin[1]


def test_the_other_shoulder_is_kept_for_a_hand():
    """A right hand written below-left of the head is at the left shoulder: reachable."""
    location = timeline("M560x560S2ff00482x482S15a00448x520")[0].location
    assert location.site == "l_shoulder"


def test_a_detailed_location_keeps_a_hand_written_below_under_the_chin():
    """DIRTY: the prefix's detailed location names the chin; the hand is drawn below the
    circle: it is under the chin, clear below it, not on the chin."""
    location = timeline("AS15212S22512S38404M518x537S22512467x515S2ff00482x483"
                        "S15212481x517")[0].location
    chin, _ = _head_points()
    assert location.site == "under_chin"
    assert location.target[1] <= chin[1] - load_reading_settings().clear_of_head_m


def test_a_detailed_location_without_a_head_is_the_site_itself():
    location = timeline("AS15a00S38404M560x560S15a00490x500")[0].location
    assert location.site == "chin" and location.target == load_sites()["chin"].position


def test_the_new_sites_are_not_read_from_the_page():
    sites = load_sites()
    for name in ("r_shoulder_front", "l_shoulder_front"):
        assert not sites[name].on_page


def test_each_hand_is_read_against_the_nearest_head_circle():
    """A compound written as a row of two faces, a hand below each: both hands are read at
    the same place below the chin of their own face, the one under the second face too (it
    is far right of the first circle on the page: against it, beside the shoulder)."""
    fsw = "M640x560S2ff00382x483S2ff00582x483S15a28388x530S15a20588x530"
    first = held(timeline(fsw, LEFT), 2).location
    second = held(timeline(fsw, RIGHT), 3).location
    chin, _ = _head_points()
    assert second.site == first.site and second.page_offset == first.page_offset
    assert second.target[1] <= chin[1] - load_reading_settings().clear_of_head_m
