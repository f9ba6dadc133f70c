"""Stage 4, solve: a sign whose hand touches the other hand inside the torso is moved out of
it whole (:mod:`.pair_clearance`), keeping the touch; a sign that also touches the body stays.
Measured on the Man avatar's body, on a sign of the dev dictionary."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from slcompile.compiler import body_model, choose_avatar
from slcompile.pipeline import check
from slcompile.resolve import resolve
from slcompile.solve import reach
from slcompile.solve.pair_clearance import keep_pairs_out_of_torso, torso_pushes
from slcompile.solve.quaternions import matrix_angles
from slcompile.solve.samples import plan_samples
from slcompile.syntax import parse

SINKING = "AS15d40S15a3aS21100S26504M519x528S26504498x513S21100481x480S15a3a492x495S15d40499x472"
"""Dev dictionary, SOME: the right hand's edge rubs the left palm, held up flat close in front of
the chest, and moves toward the signer along it; placed on it, the hand went into the chest."""


def solved(fsw: str, body):
    document = parse(fsw, fmt="fsw")
    plan = resolve(document.entries[0].items[0], check(document).readings[(1, 0)], name="sign")
    samples = {(0, side): plan_samples(plan, side) for side in plan.hands}
    return samples, reach.solve_samples(samples, body)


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
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reach, "keep_pairs_out_of_torso", lambda *args: None)
        samples, before = solved(SINKING, man)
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


def test_a_sign_that_also_touches_the_body_stays_where_it_is(man):
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reach, "keep_pairs_out_of_torso", lambda *args: None)
        samples, results = solved(SINKING, man)
    left = samples[(0, "left")]
    samples[(0, "left")] = [replace(left[0], contact=True, site="chest"), *left[1:]]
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
