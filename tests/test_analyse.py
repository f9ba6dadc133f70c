"""The analysis rules, one test each: arrow attachment, direction, placement, contact types,
dynamics, non-manuals, diagnostics of the analysis (SW301-SW307)."""

import pytest

from slcompile.analyse import analyse
from slcompile.ir.phonology import Articulator
from slcompile.syntax.fsw import read_sign

RIGHT, LEFT = Articulator.RIGHT_HAND, Articulator.LEFT_HAND


def reading(fsw, **options):
    return analyse(read_sign(fsw), **options)


def moves(r, articulator=RIGHT):
    return [s.movement for s in r.timeline(articulator) if s.movement is not None]


def codes(r):
    return [d.code for d in r.diagnostics]


@pytest.mark.parametrize("fill,hands", [(0, ["right"]), (1, ["left"]), (2, ["both"])])
def test_arrowhead_fill_names_the_hand(fill, hands):
    """Black arrowhead right, white left, open both (notes §4.4)."""
    r = reading(f"M560x560S14c20520x480S14c28460x480S22a{fill}0495x440")
    found = {m.hands for a in (RIGHT, LEFT) for m in moves(r, a)}
    assert sorted(found) == hands
    if fill == 2:
        assert moves(r, RIGHT) and moves(r, LEFT)


@pytest.mark.parametrize("key,direction", [
    ("S22a00", (0, 1, 0)), ("S22a04", (0, -1, 0)), ("S22a02", (1, 0, 0)), ("S22a06", (-1, 0, 0)),
    ("S26500", (0, 0, 1)), ("S26504", (0, 0, -1))])
def test_arrow_direction(key, direction):
    """Double stem (wall) moves up/down/sideways; single stem (floor) forward/back."""
    (movement,) = moves(reading(f"M560x560S14c20490x480{key}495x440"))
    assert tuple(round(v) for v in movement.direction) == direction


def test_diagonal_arrow_moves_up_and_away():
    (movement,) = moves(reading("M560x560S14c20490x480S25500495x440"))
    assert movement.direction[1] > 0 and movement.direction[2] > 0


def test_repetition_and_size_come_from_the_lexicon():
    (double,) = moves(reading("M560x560S14c20490x480S22f00495x440"))
    assert double.repetition == 2
    (large,) = moves(reading("M560x560S14c20490x480S22c00495x440"))
    assert large.size == "large"


def test_arrow_without_a_hand_is_reported():
    r = reading("M560x560S22a00495x440")
    assert codes(r) == ["SW301"] and r.unrealised == (0,)


def test_arrow_for_a_hand_not_written():
    r = reading("M560x560S14c20490x480S22a10495x440")
    assert codes(r) == ["SW306"] and moves(r)[0].hands == "right"


@pytest.mark.parametrize("base,kind", [("S205", "touch"), ("S208", "grasp"), ("S20b", "strike"),
                                       ("S20e", "brush"), ("S211", "rub"), ("S214", "surface")])
def test_contact_types(base, kind):
    """Each contact base gives its kind (Lessons in SignWriting, lesson 3)."""
    r = reading(f"M560x560S2ff00482x482S15a00495x518{base}00500x512")
    contacts = [s.contact for s in r.timeline(RIGHT) if s.contact]
    assert [c.kind for c in contacts] == [kind]


def test_repeated_contact():
    r = reading("M560x560S2ff00482x482S15a00495x518S20600500x512")
    (contact,) = [s.contact for s in r.timeline(RIGHT) if s.contact]
    assert contact.repeated


def test_contact_at_the_chin_places_the_hand_there():
    """MOTHER: the touch star just below the head circle is the chin."""
    r = reading("AS15210S20600S30005M537x531S30005482x482S15210517x493S20600495x520")
    hold = r.timeline(RIGHT)[0]
    assert hold.contact.site == "chin" and hold.location.site == "chin"


def test_contact_between_two_hands():
    r = reading("M540x540S15a30480x500S15a38480x510S20500490x494")
    sites = [s.contact.site for a in (RIGHT, LEFT) for s in r.timeline(a) if s.contact]
    assert sites == ["other_hand"]


def test_contact_far_from_every_hand():
    r = reading("M700x700S15a30300x300S20500650x650")
    assert "SW303" in codes(r)


@pytest.mark.parametrize("text,site", [
    ("M560x560S2ff00482x482S15a00495x508", "mouth"),     # THANK-YOU's hand
    ("M560x560S2ff00482x482S15a00494x450", "forehead"),
    ("M560x560S2ff00482x482S15a00521x480", "r_ear")])
def test_placement_against_the_head(text, site):
    assert reading(text).timeline(RIGHT)[0].location.site == site


def test_no_head_is_neutral_space():
    location = reading("M560x560S14c20490x480").timeline(RIGHT)[0].location
    assert location.reference == "neutral" and location.site == "neutral"


def test_neutral_space_ends_at_the_stomach():
    """A fingerspelled column (LITERATE's L-I-T-E-R-A-T-E, shortened to L...E): the last letter,
    written far below, is held no lower than the stomach; the spread across is kept."""
    from slcompile.lexicon.sites import load_sites

    r = reading("AS1dc20S19220S1fb20S14a20M515x591S1dc20484x408S19220494x439S1fb20495x540"
                "S14a20470x576")
    first, last = r.timeline(RIGHT)[0].location, r.timeline(RIGHT)[-1].location
    assert last.target[1] == load_sites()["stomach"].position[1]
    assert first.target[1] > load_sites()["neutral"].position[1]
    assert last.target[0] > first.target[0]  # written further left: toward the signer's left


def test_trunk_line_is_a_reference():
    location = reading("M560x560S36d00479x492S15a00490x520").timeline(RIGHT)[0].location
    assert location.reference == "trunk"


def test_out_of_reach():
    assert "SW305" in codes(reading("M749x749S2ff00482x482S15a00740x740"))


@pytest.mark.parametrize("base,mark", [("S2f7", "fast"), ("S2f8", "slow"), ("S2f9", "tense"),
                                       ("S2fa", "relaxed"), ("S2fb", "simultaneous"),
                                       ("S2fc", "alternating"), ("S2fd", "every_other_time"),
                                       ("S2fe", "gradual")])
def test_each_dynamic(base, mark):
    r = reading(f"M560x560S14c20490x480{base}00500x450")
    assert mark in r.dynamics.marks() and r.dynamics.symbols == (1,)


@pytest.mark.parametrize("key,articulator", [("S30a00", Articulator.BROWS),
                                             ("S34400", Articulator.MOUTH),
                                             ("S35900", Articulator.TONGUE_JAW),
                                             ("S31400", Articulator.EYES)])
def test_face_symbols_drive_their_articulator(key, articulator):
    r = reading(f"M560x560{key}482x482S14c20520x500")
    assert articulator in r.articulators
    assert r.timeline(articulator)[0].nonmanual.key == key
    assert r.timeline(RIGHT)[0].location.reference == "head"  # face symbols draw the head


def test_the_head_circle_places_but_does_not_move():
    r = reading("M560x560S2ff00482x482S14c20520x500")
    assert r.articulators == (RIGHT,) and r.unrealised == ()


def test_lanes_shift_the_body():
    assert reading("L518x529S14c20481x471").lane_shift == -1
    assert reading("R518x529S14c20481x471").lane_shift == 1
    assert reading("M518x529S14c20481x471").lane_shift == 0


def test_left_handed_mirrors_the_signer():
    r = reading("M560x560S14c20490x480S22a00495x440", left_handed=True)
    assert r.articulators == (LEFT,) and moves(r, LEFT)[0].hands == "left"


def test_symbols_are_traced_to_segments():
    """Every segment names the symbols it realises (for the output's extras.segments)."""
    r = reading("AS14c20S27106M518x529S14c20481x471S27106503x489")
    hold, move = r.timeline(RIGHT)[:2]
    assert hold.symbols == (0,) and move.symbols == (1,)


def test_every_analysis_code_is_documented():
    from slcompile.errors import CODES

    assert {f"SW30{i}" for i in range(1, 8)} <= set(CODES)


def test_detailed_location_refines_the_hand_location():
    """Detailed-location symbols stand in the prefix only; one naming a site places the hand."""
    r = reading("AS15a00S38404M560x560S15a00490x500")
    assert r.refinements and r.refinements[0][0] == "S38404"
    assert r.timeline(RIGHT)[0].location.site == "chin"


def test_reading_settings_are_lexicon_data():
    """The open choices are a lexicon setting (lexicon/reading-settings.tsv)."""
    import dataclasses

    from slcompile.lexicon.settings import load_reading_settings

    settings = load_reading_settings()
    assert settings.side_view_palm == "midline" and settings.neutral_contact_site == "chest"
    outward = dataclasses.replace(settings, side_view_palm="outward")
    hold = reading("M560x560S14c10490x480", settings=outward).timeline(RIGHT)[0]
    assert hold.hand.palm_normal == (-1, 0, 0)
    far = dataclasses.replace(settings, contact_far_units=1.0)
    assert "SW303" in codes(reading("M560x560S15a00490x480S20500520x480", settings=far))
