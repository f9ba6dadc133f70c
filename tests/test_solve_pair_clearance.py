"""Stage 4, solve: a sign whose hand touches the other hand inside the torso is moved out of
it whole (:mod:`.pair_clearance`), keeping the touch, forward where the arms cannot take the
move out along the torso's normal; a move that would open a touch is refused; a sign that also
touches the body stays.  Measured on the Man avatar's body, on signs of the dev dictionary."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.compiler import body_model, choose_avatar
from slcompile.pipeline import check
from slcompile.resolve import resolve
from slcompile.solve import pair_clearance, reach
from slcompile.conformance import judge
from slcompile.compiler import compile_to_gltf
from slcompile.solve.pair_clearance import keep_pairs_out_of_torso, torso_pushes
from slcompile.solve.quaternions import matrix_angles
from slcompile.solve.samples import plan_samples
from slcompile.syntax import parse

SINKING = "AS15d40S15a3aS21100S26504M519x528S26504498x513S21100481x480S15a3a492x495S15d40499x472"
"""Dev dictionary, SOME: the right hand's edge rubs the left palm, held up flat close in front of
the chest, and moves toward the signer along it; placed on it, the hand went into the chest."""
CANT_AFFORD = ("M594x602S34700428x483S27106438x435S20b00444x589S10011459x532S1001a421x549"
               "S26504443x568S2ff00536x482S27102548x436S15a37529x557S10014562x525S26a04567x563"
               "S20500569x584S20500583x583")
"""Dev dictionary, CAN'T AFFORD: the right index touches the left palm beside the chest; moved
out along the torso's normal (sideways) the right arm cannot keep the hand, moved forward it
can."""
SEQUIM = ("M569x552S14c0b539x526S1c511544x497S20500531x517S36d00479x448S22a01531x486"
          "S15007500x459S20500490x461S22a03489x485")
"""Dev dictionary, SEQUIM: moved out of the chest, the right hand on the left turns 11-12
degrees about its touch (a bound on the turn alone, 10 degrees, kept it in the chest)."""
MY_ALMIGHTY = ("AS15a28S15a07S22a07S20500S36d00M565x534S15a07482x508S15a28537x474S20500500x523"
               "S22a07552x467S36d00479x495")
"""Dev dictionary, MY ALMIGHTY: the move out of the chest would turn the right hand off the
left by under 20 degrees and open the touch to 5 cm: it is refused."""


def solved(fsw: str, body):
    document = parse(fsw, fmt="fsw")
    plan = resolve(document.entries[0].items[0], check(document).readings[(1, 0)], name="sign")
    samples = {(0, side): plan_samples(plan, side) for side in plan.hands}
    return samples, reach.solve_samples(samples, body)


def unmoved(fsw: str, body):
    """:func:`solved` without the pair clearance: the hands as the touches put them."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reach, "keep_pairs_out_of_torso", lambda *args: None)
        return solved(fsw, body)


def depths(body, samples, results, side: str) -> np.ndarray:
    move = torso_pushes(body, side, samples[(0, side)], results[(0, side)].wrist,
                        results[(0, side)].hand)
    return np.linalg.norm(move, axis=-1)


def touches(samples, results) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each right-hand touch of the left hand: the right wrist and hand in the frame of the
    left hand as the touch is posed on it (its last sample up to the touch's phase)."""
    left, right = results[(0, "left")], results[(0, "right")]
    phases = [r.phase for r in samples[(0, "left")]]
    out = []
    for i, row in enumerate(samples[(0, "right")]):
        if row.site == "other_hand":
            j = max(k for k, phase in enumerate(phases) if phase <= row.phase)
            out.append((left.hand[j].T @ (right.wrist[i] - left.wrist[j]),
                        left.hand[j].T @ right.hand[i]))
    return out


@pytest.fixture(scope="module")
def man():
    return body_model(choose_avatar("man"))


def test_a_hand_touching_the_other_hand_inside_the_chest_moves_out_with_it(man):
    samples, before = unmoved(SINKING, man)
    assert depths(man, samples, before, "right").max() > 0.04
    samples, after = solved(SINKING, man)
    for side in ("right", "left"):
        assert depths(man, samples, after, side).max() < 0.001  # within its 1 cm margin
    # the left hand moved, and the right hand is where it was on it
    shift = after[(0, "left")].wrist - before[(0, "left")].wrist
    assert np.linalg.norm(shift, axis=-1).min() > 0.02
    for (at, turned), (was, turned_was) in zip(touches(samples, after), touches(samples, before)):
        assert np.linalg.norm(at - was) < 0.02
        assert np.degrees(matrix_angles(turned, turned_was)) < 10


def without_forward(patch) -> None:
    """Pair clearance as it was: moves out along the torso's normal only."""
    along_normal = pair_clearance._move_pairs
    patch.setattr(pair_clearance, "_move_pairs",
                  lambda keys, samples, results, body, forward:
                  (set(), set()) if forward else along_normal(keys, samples, results, body,
                                                              forward))


def test_a_pair_the_arms_cannot_move_sideways_moves_forward(man):
    with pytest.MonkeyPatch.context() as patch:
        without_forward(patch)
        samples, sideways = solved(CANT_AFFORD, man)
    assert depths(man, samples, sideways, "right").max() > 0.02
    samples, after = solved(CANT_AFFORD, man)
    for side in ("right", "left"):
        assert depths(man, samples, after, side).max() < 0.001
    for (at, turned), (was, turned_was) in zip(touches(samples, after),
                                               touches(samples, sideways)):
        assert np.linalg.norm(at - was) < 0.03  # two passes of at most 2 cm
        assert np.degrees(matrix_angles(turned, turned_was)) < 20
    output = compile_to_gltf([parse(CANT_AFFORD, fmt="fsw")], avatar=choose_avatar("man"),
                             mesh=False)
    report = judge(output.gltf.glb(), only=["contact", "plausibility"])
    assert not report["contact"].failures and not report["plausibility"].failures


def test_a_hand_turned_about_its_touch_moves_out_with_the_other(man):
    samples, before = unmoved(SEQUIM, man)
    assert depths(man, samples, before, "right").max() > 0.04
    samples, after = solved(SEQUIM, man)
    assert depths(man, samples, after, "right").max() < 0.001
    turns = [np.degrees(matrix_angles(turned, turned_was)) for (_, turned), (_, turned_was)
             in zip(touches(samples, after), touches(samples, before))]
    assert 10 < max(turns) < 20


def test_a_move_that_would_open_a_touch_is_refused():
    output = compile_to_gltf([parse(MY_ALMIGHTY, fmt="fsw")], avatar=choose_avatar("man"),
                             mesh=False)
    assert not judge(output.gltf.glb(), only=["contact"])["contact"].failures


def test_a_sign_that_also_touches_the_body_stays_where_it_is(man):
    samples, results = unmoved(SINKING, man)
    left = samples[(0, "left")]
    samples[(0, "left")] = [left[0]._replace(contact=True, site="chest"), *left[1:]]
    wrists = {key: solved_.wrist.copy() for key, solved_ in results.items()}
    keep_pairs_out_of_torso([(0, "right")], samples, results, man)
    for key, was in wrists.items():
        assert np.array_equal(results[key].wrist, was)


def test_the_way_out_of_the_torso_is_along_its_normal_and_never_through_the_back(man):
    chest = np.asarray(man.skeleton["vt6"].center, float)
    y = chest[1]
    front, side = chest[2] + 0.07 + 0.09, chest[0] + 0.125  # the ellipse's front and side
    points = np.array([[[chest[0], y, front - 0.03]],          # 3 cm inside the front
                       [[side - 0.02, y, chest[2] + 0.07]],    # 2 cm inside the side
                       [[chest[0], y, chest[2]]],              # deep, behind the centre
                       [[chest[0], y, front + 0.05]]])         # outside
    move = man.torso_way_out(points, margin=0.0)
    np.testing.assert_allclose(move[0], [0, 0, 0.03], atol=1e-9)
    np.testing.assert_allclose(move[1], [0.02, 0, 0], atol=1e-9)
    assert move[2][2] > 0.15 and abs(move[2][0]) < 1e-9  # forward, out through the front
    assert not move[3].any()
    assert np.all(man.torso_exit(points + move[:, None], margin=0.0) < 1e-9)
