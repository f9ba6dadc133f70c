"""Hand rules: side from rotation, orientation from fill and rotation, two hands of one half,
ordering of a hand written twice, and a hand written three or more times: each shape held in a
step of its own, between the movements the temporal prefix puts around it."""

import pytest

from slcompile.analyse import analyse
from slcompile.analyse.hands import (HandSymbol, assign_hands, between_moves, configuration,
                                     order_hand, page_angle, prefix_positions)
from slcompile.ir.phonology import Articulator, Side
from slcompile.syntax.fsw import read_sign


def hand(key, x=490, y=480):
    return read_sign(f"M600x600{key}{x}x{y}").symbols[0]


@pytest.mark.parametrize("rotation,angle", [(0, 0), (1, 45), (2, 90), (4, 180), (7, 315),
                                            (8, 0), (9, 315), (10, 270), (12, 180), (15, 45)])
def test_page_angle(rotation, angle):
    """0-7 counter-clockwise from up; 8-f the mirror images, clockwise (notes §4.3)."""
    assert page_angle(rotation) == angle


@pytest.mark.parametrize("fill,normal,palm", [
    (0, (0, 0, -1), "toward the signer"), (2, (0, 0, 1), "away from the signer"),
    (3, (0, 1, 0), "up"), (5, (0, -1, 0), "down")])
def test_palm_from_fill(fill, normal, palm):
    config = configuration(0, hand(f"S14c{fill}0"), Side.RIGHT)
    assert config.palm_normal == normal and config.palm == palm
    assert config.plane == ("wall" if fill < 3 else "floor")


def test_side_view_turns_the_palm_to_the_midline():
    right = configuration(0, hand("S14c10"), Side.RIGHT)
    left = configuration(0, hand("S14c18"), Side.LEFT)
    assert right.palm_normal == (1, 0, 0) and left.palm_normal == (-1, 0, 0)
    floor = configuration(0, hand("S14c40"), Side.RIGHT)
    assert floor.palm_normal[0] == 1 and floor.finger_direction == (0, 0, 1)


@pytest.mark.parametrize("key,direction", [
    ("S14c20", (0, 1, 0)), ("S14c22", (1, 0, 0)), ("S14c26", (-1, 0, 0)), ("S14c24", (0, -1, 0)),
    ("S14c2a", (-1, 0, 0)), ("S14c50", (0, 0, 1)), ("S14c54", (0, 0, -1))])
def test_finger_direction(key, direction):
    """Wall plane: page up is up; floor plane: page up is away; the page's left is +X."""
    config = configuration(0, hand(key), Side.RIGHT)
    assert tuple(round(v) for v in config.finger_direction) == direction


def test_rotation_decides_the_hand():
    sign = read_sign("M600x600S14c20520x480S14c28460x480")
    by_side, found = assign_hands(sign, sign.symbols, False, None)
    assert [h.index for h in by_side[Side.RIGHT]] == [0]
    assert [h.index for h in by_side[Side.LEFT]] == [1] and found == []
    mirrored, _ = assign_hands(sign, sign.symbols, True, None)
    assert [h.index for h in mirrored[Side.LEFT]] == [0]


def test_two_hands_of_one_half_apart_are_two_hands():
    sign = read_sign("M600x600S14c20520x480S14c20460x480")
    by_side, found = assign_hands(sign, sign.symbols, False, None)
    assert [h.index for h in by_side[Side.RIGHT]] == [0]
    assert [h.index for h in by_side[Side.LEFT]] == [1]
    assert [d.code for d in found] == ["SW304"]


def test_a_shape_pointing_out_of_its_half_over_another_is_the_other_hand():
    """THREE-WEEKS: the 3 hand moves across a flat hand written with a right-hand symbol
    pointing to the signer's right (S15a06), which only a left hand across the body can do;
    the flat hand is the left hand, drawn unmirrored (SW304)."""
    sign = read_sign("M527x523S15a06478x511S26506512x494S20e00497x495S11e20472x477")
    by_side, found = assign_hands(sign, sign.symbols, False, None, frozenset({Side.RIGHT}))
    assert [h.symbol.key for h in by_side[Side.RIGHT]] == ["S11e20"]
    assert [h.symbol.key for h in by_side[Side.LEFT]] == ["S15a06"]
    assert [d.code for d in found] == ["SW304"]
    # a movement between them in the prefix: one hand changing shape
    changing = read_sign("AS15a06S22a04S11e20M600x600S15a06490x480S22a04495x500S11e20490x520")
    by_side, found = assign_hands(changing, changing.symbols, False, None)
    assert len(by_side[Side.RIGHT]) == 2 and not by_side[Side.LEFT] and found == []


def test_one_hand_written_twice_is_ordered_by_the_prefix():
    sign = read_sign("AS20300S22a04S14c20M600x600S14c20490x440S20300490x500S22a04495x475")
    by_side, found = assign_hands(sign, sign.symbols, False, None)
    assert len(by_side[Side.RIGHT]) == 2 and found == []
    ordered, found = order_hand(sign, by_side[Side.RIGHT], None, None)
    assert [h.symbol.key for h in ordered] == ["S20300", "S14c20"] and found == []


def test_without_prefix_the_arrow_orders_them():
    sign = read_sign("M600x600S14c20490x440S20300490x500S22a04495x475")
    by_side, _ = assign_hands(sign, sign.symbols, False, None)
    ordered, found = order_hand(sign, by_side[Side.RIGHT], page_angle(4), None)  # arrow down
    assert [h.symbol.key for h in ordered] == ["S14c20", "S20300"] and found == []


def test_without_prefix_or_arrow_it_is_reported():
    sign = read_sign("M600x600S14c20490x440S20300490x500")
    by_side, _ = assign_hands(sign, sign.symbols, False, None)
    ordered, found = order_hand(sign, by_side[Side.RIGHT], None, None)
    assert [d.code for d in found] == ["SW302"]


def test_configuration_carries_the_finger_angles():
    fist = dict(configuration(0, hand("S20320"), Side.RIGHT).fingers)
    flat = dict(configuration(0, hand("S15a20"), Side.RIGHT).fingers)
    assert fist["index"][0] > 60 and flat["index"][:3] == (0, 0, 0)
    assert set(fist) == {"index", "middle", "ring", "pinky", "thumb"}


def held_shapes(fsw):
    """The right hand's timeline as (kind, step, written symbol keys of its holds' shapes)."""
    sign = read_sign(fsw)
    segments = analyse(sign).timeline(Articulator.RIGHT_HAND)
    return [(s.kind, s.step, s.hand.handshape if s.kind == "hold" and s.hand else None)
            for s in segments]


def test_a_hand_written_four_times_holds_each_shape_in_turn():
    """SEPTEMBER fingerspelled (S-E-P-T, dev dictionary): four shapes, no movement; each is
    held in its own step, in the prefix's order (they used to share the last step, so that
    only the last shape was shown)."""
    timeline = held_shapes("AS20320S14a20S14021S1fb20M544x512S20320455x494S14a20474x494"
                           "S14021494x488S1fb20529x490")
    assert timeline == [("hold", 0, "S203"), ("hold", 1, "S14a"), ("hold", 2, "S140"),
                        ("hold", 3, "S1fb")]


def test_the_prefix_puts_the_movements_between_the_shapes():
    """HEZEKIAH fingerspelled: H E Z, the Z's movement, then E K I A H; the middle shapes
    before the movement in the prefix are held before it."""
    timeline = held_shapes(
        "AS11502S14a20S10020S24506S14a20S14020S19220S1f720S11502M545x546S11502455x475"
        "S14a20487x475S10020508x460S14a20487x492S24506514x453S19220495x505S1f720470x530"
        "S11502493x531S14020462x493")
    assert [k for k, _, _ in timeline] == ["hold"] * 3 + ["move"] + ["hold"] * 5
    assert [step for _, step, _ in timeline] == list(range(9))
    assert [shape for _, _, shape in timeline if shape] == [
        "S115", "S14a", "S100", "S14a", "S140", "S192", "S1f7", "S115"]


def test_without_a_prefix_the_movements_come_before_the_middle_shapes():
    sign = read_sign("M600x600S10020480x480S14c20500x480S20320520x480S22a04500x500")
    shapes = [HandSymbol(i, sign.symbols[i], Side.RIGHT) for i in range(3)]
    assert between_moves(sign, shapes, [3]) == [1]
    timeline = held_shapes("M600x600S10020480x480S14c20500x480S20320520x480S22a04500x500")
    assert [k for k, _, _ in timeline] == ["hold", "move", "hold", "hold"]
    assert [step for _, step, _ in timeline] == [0, 1, 2, 3]


def test_prefix_positions_count_repeated_keys_in_turn():
    sign = read_sign("AS14a20S10020S14a20M600x600S14a20480x480S10020500x480S14a20520x480")
    assert prefix_positions(sign, [0, 1, 2]) == [0, 1, 2]
    assert prefix_positions(sign, [2, 0]) == [0, 2]
    unlisted = read_sign("AS14a20M600x600S14a20480x480S10020500x480")
    assert prefix_positions(unlisted, [0, 1]) is None


def test_the_prefix_orders_a_shape_written_twice():
    """E-Z-E: the two copies of E take the prefix's first and last places (before, a key
    written twice made the prefix unusable and the arrow ordered them)."""
    sign = read_sign("AS14a20S10020S14a20M600x600S14a20520x480S10020480x480S14a20500x480")
    hands = [HandSymbol(i, s, Side.RIGHT) for i, s in enumerate(sign.symbols)]
    rightward, found = order_hand(sign, hands, 270, None)  # an arrow to the page's right
    assert [h.index for h in rightward] == [2, 1, 0] and found == []
    assert [h.index for h in order_hand(sign, hands, 90, None)[0]] == [0, 1, 2]
    assert [h.index for h in order_hand(sign, hands, None, None)[0]] == [0, 1, 2]


def test_a_shape_drawn_unmirrored_for_both_hands_is_given_to_the_other_hand():
    """MANY (dev dictionary): two fists side by side, both drawn unmirrored (rotation 0), open
    into a mirrored pair of 5s.  The fist nearer the left hand's 5 is the left hand's (it was
    read as the right hand's third shape)."""
    sign = read_sign("AS20300S20300S26600S26610S14c00S14c08S2fb00S2f900S2f720M528x541"
                     "S14c08505x459S2fb00492x486S14c00471x459S20300476x526S20300509x526"
                     "S26600508x493S26610475x493S2f900494x529S2f720493x500")
    by_side, _ = assign_hands(sign, sign.symbols, False, None, frozenset({Side.RIGHT,
                                                                          Side.LEFT}))
    assert sorted(h.index for h in by_side[Side.RIGHT]) == [2, 3]
    assert sorted(h.index for h in by_side[Side.LEFT]) == [0, 4]
    assert all(h.side is Side.LEFT for h in by_side[Side.LEFT])


def test_a_fingerspelled_row_keeps_its_repeated_letter():
    """C-O-?-O-... written in a row by one hand with a left-hand symbol beside it: the two Os
    have another letter between them on their line, so they stay the right hand's."""
    sign = read_sign("M600x600S16d20550x534S17620532x535S19a20514x532S17620492x534"
                     "S1fb20474x530S15038494x565")
    by_side, _ = assign_hands(sign, sign.symbols, False, None)
    assert sorted(h.index for h in by_side[Side.RIGHT]) == [0, 1, 2, 3, 4]
    assert [h.index for h in by_side[Side.LEFT]] == [5]


def test_a_middle_shape_takes_its_own_place_when_the_first_is_the_same():
    """E-Z-E-K with the Z's movement after Z: the middle E is the prefix's second E (the first
    is the starting shape), so it comes after the movement."""
    sign = read_sign("AS14a20S10020S24506S14a20S14020M600x600S14a20460x480S10020480x480"
                     "S24506480x460S14a20500x480S14020520x480")
    shapes = [HandSymbol(i, sign.symbols[i], Side.RIGHT) for i in (0, 1, 3, 4)]
    assert between_moves(sign, shapes, [2]) == [0, 1]


def test_one_shape_written_at_two_places_with_a_movement_between_is_one_hand():
    """ARIZONA (dev dictionary): A, touch, down, arc, A, touch, down.  The prefix lists the
    movements between the two copies of the A, so it is one hand at two places, not two hands
    (the copies' places in the prefix were both read as the first)."""
    fsw = ("AS1f711S20e00S22a04S26502S1f711S20e00S22a04S30005S30003M532x589S30005482x482"
           "S1f711513x516S1f711481x516S20e00515x500S20e00481x500S22a04516x550S22a04484x550"
           "S26502499x544")
    sign = read_sign(fsw)
    by_side, found = assign_hands(sign, sign.symbols, False, None)
    assert sorted(h.index for h in by_side[Side.RIGHT]) == [1, 2]
    assert by_side[Side.LEFT] == [] and found == []
