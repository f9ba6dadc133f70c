"""The C arm candidates (slcompile/native/arms.c) against their numpy reference
(tests/reference_arms.py): for every candidate of a batch of wrist targets and hands around
the body, the same pronation, flexion, shoulder and wrist rotations, clamps and score to
rounding."""

import numpy as np
import pytest

import reference_arms
from slcompile import native
from slcompile.body import load_skeleton
from slcompile.body.limits import apply_limits, kernel_box
from slcompile.solve.arm import POLE
from slcompile.solve.arms import (SWIVELS, TWISTS, _arm_at_rest, _arms, _geometry, _scored,
                                   chain_pose, hand_orientations)
from slcompile.solve.kinematics import ancestors

SKELETON = load_skeleton()


def _batch(side: str, count: int, seed: int, near: bool):
    rng = np.random.default_rng(seed)
    x = -0.25 if side == "right" else 0.25
    targets = np.array([x, 1.25, 0.25]) + rng.normal(scale=[0.2, 0.25, 0.15], size=(count, 3))
    targets[: count // 10] *= 3  # far beyond reach: the clavicle helps
    hands = hand_orientations(SKELETON, side, rng.normal(size=(count, 3)),
                              rng.normal(size=(count, 3)))
    pronation = rng.uniform(-1.5, 1.5, count) if near else None
    if near:
        pronation[::3] = np.nan
    return _geometry(SKELETON, side, targets, hands, None, pronation)[0]


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("near", [False, True])
def test_the_c_candidates_are_the_reference_to_rounding(side, near):
    g = _batch(side, 400, 1 + near, near)
    ref = reference_arms.geometry_of(g)
    rows = np.arange(400)
    candidates = np.arange(len(SWIVELS) * len(TWISTS))
    score, arm = _scored(g, rows, candidates)
    want_score, want = reference_arms.scored(ref, rows, candidates, SKELETON, side)
    assert score.shape == want_score.shape == (len(candidates), len(rows))
    assert set(arm) == set(want)
    for key in ("psi", "theta", "q_sh", "q_wr"):
        assert np.allclose(arm[key], want[key], rtol=0, atol=1e-9), key
    # the limits may tip a tie between two clamps the other way (tests/test_native_limits.py)
    for key in ("limited_sh", "limited_wr"):
        apart = np.abs(arm[key] - want[key]).max(axis=-1) > 1e-9
        assert apart.mean() < 1e-3, (key, apart.sum())
    # a joint the limits leave alone has a clamp of 2 arccos(1 - rounding): about 1e-8 rad,
    # times SHOULDER_CLAMP_COST
    assert np.allclose(score, want_score, rtol=0, atol=1e-5)
    best, want_best = score.argmin(axis=0), want_score.argmin(axis=0)
    differ = best != want_best  # only where two candidates tie to rounding
    assert differ.mean() < 0.01
    assert np.allclose(score[best[differ], rows[differ]],
                       want_score[want_best[differ], rows[differ]], rtol=0, atol=1e-5)
    fixed = _arms(g, rows, candidates[rows % len(candidates)])
    for key, value in fixed.items():
        assert np.allclose(value, arm[key].reshape(len(candidates), len(rows), *value.shape[1:])[
            rows % len(candidates), rows], rtol=0, atol=0), key


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("turned", [False, True])
def test_the_c_geometry_is_the_reference_to_rounding(side, turned):
    """The C geometry (with the clavicle's help) against the numpy form it replaced, on
    targets near and far (a tenth beyond reach: the clavicle turns, through its limits), a
    few straight along the elbow's pole from the shoulder (the backward bend), and with the
    spine and the clavicle already turned in each row or not."""
    count = 300
    rng = np.random.default_rng(11 + turned)
    x = -0.25 if side == "right" else 0.25
    targets = np.array([x, 1.25, 0.25]) + rng.normal(scale=[0.2, 0.25, 0.15], size=(count, 3))
    targets[: count // 10] *= 3
    hands = hand_orientations(SKELETON, side, rng.normal(size=(count, 3)),
                              rng.normal(size=(count, 3)))
    prefix = "r_" if side == "right" else "l_"
    ac, shoulder = prefix + "acromioclavicular", prefix + "shoulder"
    base = {}
    if turned:
        for name in ("vl5", ac):
            quats = np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(scale=0.1, size=(count, 4))
            base[name] = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    # three rows whose targets are well within reach (0.4 m of the shoulder; the clavicle
    # helps beyond 0.9 of 0.57 m) moved onto the pole, in the clavicle's frame as the
    # geometry leaves it (through its limits, as some row is far)
    settled = reference_arms.geometry(SKELETON, side, targets, hands, base)[1]
    positions, orientations = chain_pose(SKELETON, shoulder, settled, count)
    reach = np.linalg.norm(targets - positions[shoulder], axis=1)
    along = np.flatnonzero(reach < 0.4)[:3]
    assert len(along) == 3
    pole = orientations[ac] @ np.array([(-1.0 if side == "right" else 1.0) * POLE[0], POLE[1],
                                        POLE[2]])
    targets[along] = positions[shoulder][along] + 0.3 * pole[along] / np.linalg.norm(
        pole[along], axis=1, keepdims=True)
    want_rows, want_base = reference_arms.geometry(SKELETON, side, targets, hands, base)
    g, got_base = _geometry(SKELETON, side, targets, hands, base, None)
    assert set(got_base) == set(want_base) == set(base) | {ac}
    for name, value in want_base.items():
        np.testing.assert_allclose(got_base[name], value, rtol=0, atol=1e-12, err_msg=name)
    for got, want, name in zip(g.rows, want_rows, ("distance", "t_hat", "q", "side_q", "hand")):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=name)
    clavicle = base.get(ac, np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)))
    assert (np.abs(got_base[ac] - clavicle).max(axis=1)[: count // 10] > 1e-3).any()
    if not turned:  # at rest the clavicle is within its limits: rows within reach keep it
        np.testing.assert_array_equal(got_base[ac][along], clavicle[along])
    # those rows' targets lie along the pole (fixed in the clavicle's frame): the backward bend
    local_pole = np.array([(-1.0 if side == "right" else 1.0) * POLE[0], POLE[1], POLE[2]])
    assert (np.abs(g.rows[1][along] @ local_pole) / np.linalg.norm(local_pole) > 1 - 1e-9).all()


@pytest.mark.parametrize("side", ["right", "left"])
def test_the_arm_joints_limited_row_by_row_are_apply_limits_to_the_bit(side):
    """The arm solve's own clamp of its four joints (native.limit_rows, each with its box)
    gives what apply_limits gives, bit for bit, on rotations inside and far outside."""
    rng = np.random.default_rng(5)
    prefix = "r_" if side == "right" else "l_"
    names = [prefix + n for n in ("acromioclavicular", "shoulder", "elbow", "wrist")]
    rotations = {}
    for n, name in enumerate(names):
        quats = np.array([1.0, 0.0, 0.0, 0.0]) + rng.normal(scale=0.2 + n * 0.3, size=(200, 4))
        rotations[name] = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    want, report = apply_limits(rotations, SKELETON)
    assert report.count > 0  # some rows outside, so the clamp is exercised
    constants = _arm_at_rest(SKELETON, side)[1]
    for name in names:
        got = native.limit_rows(constants, kernel_box(SKELETON, name), rotations[name])
        np.testing.assert_array_equal(got, want[name], err_msg=name)


@pytest.mark.parametrize("tip", ["r_wrist", "l_shoulder", "skullbase"])
def test_the_c_chain_is_the_reference_to_rounding(tip):
    rng = np.random.default_rng(7)
    rows = 50
    names = ancestors(SKELETON, [tip])
    # some joints turned, each row its own way; the others (the root among them) at rest
    rotations = {}
    for name in names[1::2]:
        quats = rng.normal(size=(rows, 4))
        rotations[name] = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    positions, orientations = chain_pose(SKELETON, tip, rotations, rows)
    want_positions, want_orientations = reference_arms.chain_pose(SKELETON, tip, rotations,
                                                                  rows)
    assert list(positions) == list(want_positions) == names
    for name in names:
        np.testing.assert_allclose(positions[name], want_positions[name], rtol=0, atol=1e-12)
        np.testing.assert_allclose(orientations[name], want_orientations[name], rtol=0,
                                   atol=1e-12)
    assert names[0] not in rotations  # the root at rest: its rest position in every row
    np.testing.assert_array_equal(positions[names[0]],
                                  np.tile(SKELETON[names[0]].center, (rows, 1)))


@pytest.mark.parametrize("side", ["right", "left"])
def test_scoring_for_the_lowest_only_keeps_each_rows_lowest(side):
    """Candidates left unfinished because their swivel and shoulder clamp alone cost more
    than a candidate of their row before them: each row's lowest candidate, its score and
    its arm are those of scoring every candidate in full, to the bit, for rows of their own
    and for pairs (as the solver's second round gives them)."""
    g = _batch(side, 400, 5, False)
    rows = np.arange(400)
    candidates = np.arange(len(SWIVELS) * len(TWISTS))
    full, arm = _scored(g, rows, candidates)
    lowest, kept = _scored(g, rows, candidates, lowest_only=True)
    unfinished = np.isinf(lowest)
    assert 0.2 < unfinished.mean() < 1 and not np.isinf(full).any()
    assert np.all(full[unfinished] > full.min(axis=0)[np.nonzero(unfinished)[1]])
    best = full.argmin(axis=0)
    assert np.array_equal(lowest.argmin(axis=0), best)
    assert np.array_equal(lowest[best, rows], full[best, rows])
    picked = best * len(rows) + rows
    for key in arm:
        assert np.array_equal(kept[key][picked], arm[key][picked]), key
    assert np.isnan(kept["limited_wr"][unfinished.ravel()]).all()
    assert not np.isnan(kept["psi"][~unfinished.ravel()]).any()
    # with a score to come below (as the second round has, per row): the rows whose lowest is
    # below it keep it; no candidate of the others finishes below theirs
    lowest_full = full.min(axis=0)
    below = np.where(rows % 2, lowest_full * 0.5, lowest_full * 1.5)
    under, _ = _scored(g, rows, candidates, lowest_only=True, below=below)
    keep = rows % 2 == 0
    assert np.array_equal(under.argmin(axis=0)[keep], best[keep])
    assert np.array_equal(under.min(axis=0)[keep], lowest_full[keep])
    assert (under[:, ~keep] >= below[~keep]).all()
    assert np.isinf(under).mean() > unfinished.mean()
    paired_rows, paired = np.repeat(rows[:50], 6), np.tile(candidates[::17][:6], 50)
    full, _ = _scored(g, paired_rows, paired, paired=True)
    lowest, _ = _scored(g, paired_rows, paired, paired=True, lowest_only=True)
    assert np.array_equal(full.reshape(50, 6).argmin(axis=1), lowest.reshape(50, 6).argmin(axis=1))
    assert np.array_equal(full.reshape(50, 6).min(axis=1), lowest.reshape(50, 6).min(axis=1))
