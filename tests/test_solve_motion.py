"""Stage 4, solve: the batched arm solver, interpolation inside the limits, timing, layout."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slcompile.body import load_skeleton
from slcompile.body.limits import apply_limits, outside_box, quaternion_from_euler
from slcompile.ir.pose import JointKeys
from slcompile.pipeline import check
from slcompile.resolve import resolve
from slcompile.solve import solve_arm
from slcompile.solve.arms import hand_orientations, solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.motion import _inside_between, merge_shared, solve_plans
from slcompile.solve.quaternions import angles_between, slerp
from slcompile.solve.timing import minimum_jerk
from slcompile.syntax import parse

SKELETON = load_skeleton()
ARM = ("r_shoulder", "r_elbow", "r_wrist", "r_index1")  # middle angles within ±90°


def test_the_batch_reaches_what_the_single_solver_reaches():
    rng = np.random.default_rng(7)
    targets = np.column_stack([rng.uniform(-0.3, 0.15, 40), rng.uniform(1.05, 1.55, 40),
                               rng.uniform(0.18, 0.38, 40)])
    palms = np.tile([0.0, 0.0, 1.0], (40, 1))
    fingers = np.tile([0.0, 1.0, 0.0], (40, 1))
    batch = solve_arms(SKELETON, "right", targets,
                       hand_orientations(SKELETON, "right", palms, fingers))
    assert np.mean(np.linalg.norm(batch.wrist - targets, axis=1) < 0.01) > 0.95
    single = solve_arm(SKELETON, "right", targets[0], palms[0], fingers[0])
    assert np.linalg.norm(batch.wrist[0] - single.wrist) < 0.01
    for joint, rotations in batch.rotations.items():  # already within the limits
        assert np.allclose(apply_limits({joint: rotations}, SKELETON)[0][joint], rotations)


def test_a_fixed_candidate_keeps_the_forearm_turning_smoothly():
    angles = np.radians(np.linspace(0, 60, 13))
    palms = np.stack([np.zeros_like(angles), -np.cos(angles), np.sin(angles)], axis=1)
    fingers = np.tile([0.0, 0.0, 1.0], (13, 1))
    targets = np.tile([-0.05, 1.25, 0.32], (13, 1))
    hands = hand_orientations(SKELETON, "right", palms, fingers)
    first = solve_arms(SKELETON, "right", targets[:1], hands[:1])
    along = solve_arms(SKELETON, "right", targets, hands,
                       swivel=np.full(13, first.swivel[0]),
                       pronation=np.full(13, first.pronation[0]))
    elbow = along.rotations["r_elbow"]
    steps = np.degrees(angles_between(elbow[:-1], elbow[1:]))
    assert steps.max() < 15


limited = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3 * len(ARM))])


def pose_from(fractions) -> np.ndarray:
    """A pose within the limits: each joint's Euler angles at fractions of its ranges."""
    out = []
    for j, joint in enumerate(ARM):
        limits = SKELETON.limits_of(joint)
        angles = []
        for axis, f in zip(limits.order, fractions[3 * j:3 * j + 3]):
            rng = limits.range(axis)
            angles.append(np.radians(rng.lo + (f + 1) / 2 * (rng.hi - rng.lo)))
        out.append(quaternion_from_euler(np.array([angles]), limits.order)[0])
    return np.array(out)


@settings(max_examples=30)
@given(limited, limited)
def test_interpolation_and_the_viewers_slerp_stay_within_the_limits(a, b):
    start, end = pose_from(a), pose_from(b)
    between = PoseInterpolator(SKELETON, ARM)
    n = between.keys_needed(start, end)
    keys = np.concatenate([start[None], between.between(start, end, np.arange(1, n) / n),
                           end[None]])
    dense, _, where = between.densify(keys, np.arange(len(keys), dtype=float))
    assert list(where) == sorted(where) and where[-1] == len(dense) - 1
    middles = slerp(dense[:-1], dense[1:], 0.5)
    for index, joint in enumerate(ARM):
        for poses in (dense[:, index], middles[:, index]):
            clamped, _ = apply_limits({joint: poses}, SKELETON)
            assert np.degrees(angles_between(clamped[joint], poses)).max() < 0.5


@settings(max_examples=10)
@given(st.lists(limited, min_size=2, max_size=6))
def test_poses_remembered_together_give_the_transitions_worked_out_alone(fractions):
    poses = np.array([pose_from(f) for f in fractions])
    alone, together = PoseInterpolator(SKELETON, ARM), PoseInterpolator(SKELETON, ARM)
    together.remember(poses)
    for start, end in zip(poses[:-1], poses[1:]):
        n = alone.keys_needed(start, end)
        assert together.keys_needed(start, end) == n
        steps = np.arange(1, n) / n
        assert np.allclose(together.between(start, end, steps),
                           alone.between(start, end, steps), rtol=0, atol=1e-12)


def test_the_viewers_slerp_stays_within_the_limits_across_gimbal_lock():
    # two keys of dev dictionary BUSINESSMAN's right shoulder (zxy) on its way from rest to
    # its first hold, 3 degrees apart across x = -90: the slerp between them swung z 15
    # degrees, 11.5 out of its range
    order = SKELETON.limits_of("r_shoulder").order
    ends = quaternion_from_euler(np.radians([[-3.54, -88.4, 83.94], [-3.67, -91.45, 86.85]]),
                                 order)
    between = PoseInterpolator(SKELETON, ("r_shoulder",))
    dense, _, _ = between.densify(ends[:, None], np.array([0.0, 1.0]))
    middles = slerp(dense[:-1, 0], dense[1:, 0], 0.5)
    for poses in (dense[:, 0], middles):
        clamped, _ = apply_limits({"r_shoulder": poses}, SKELETON)
        assert np.degrees(angles_between(clamped["r_shoulder"], poses)).max() < 0.5


def test_the_viewers_slerp_stays_within_the_limits_where_it_passes_the_lock():
    # a random sign's right shoulder from rest to its first hold (zxy: x 0 to -98.6, an eased
    # transition): four steps were cleared at their middles, while a slerp 20% into the last
    # passed near the lock and left the box by 0.8 degrees; every point of every step is
    # checked here, by how far the limits would turn it
    order = SKELETON.limits_of("r_shoulder").order
    ends = quaternion_from_euler(np.radians([[0.0, 0.0, 0.0], [-36.7, -98.6, 127.1]]), order)
    between = PoseInterpolator(SKELETON, ("r_shoulder",))
    dense, _, _ = between.densify(ends[:, None], np.array([0.0, 26.0]), np.array([True]),
                                  least=7)
    fractions = np.linspace(0.0, 1.0, 41)[:, None, None]
    points = slerp(np.broadcast_to(dense[:-1, 0], (41, len(dense) - 1, 4)),
                   np.broadcast_to(dense[1:, 0], (41, len(dense) - 1, 4)), fractions)
    clamped, _ = apply_limits({"r_shoulder": points.reshape(-1, 4)}, SKELETON)
    assert np.degrees(angles_between(clamped["r_shoulder"], points.reshape(-1, 4))).max() < 0.5


def test_minimum_jerk_rises_and_falls():
    t = np.linspace(0, 1, 101)
    s = minimum_jerk(t)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    speed = np.diff(s)
    assert speed.argmax() in (49, 50) and speed[0] < speed[50] / 10


def test_the_same_plans_give_the_same_keys():
    document = parse("AS14c20S27106M518x529S14c20481x471S27106503x489", fmt="fsw")
    reading = check(document).readings[(1, 0)]
    plan = resolve(document.entries[0].items[0], reading, name="hello")
    first, second = (solve_plans([plan], BodyModel(SKELETON))[0] for _ in range(2))
    assert np.array_equal(first.rotations, second.rotations)
    assert np.array_equal(first.times, second.times) and first.joints == second.joints
    assert first.times[0] == 0 and np.all(np.diff(first.times) > 0)
    assert first.clamped == second.clamped


def test_a_shrug_composed_onto_the_arms_clavicle_stays_within_the_limits():
    # the arm has turned the left clavicle near its z limit (50 degrees); a shrug of 20
    # degrees about the same axis on top would take it to 65: the limits hold it at 50, and
    # the clamps are counted
    joint = "l_acromioclavicular"
    times = np.array([0.0, 0.5, 1.0])
    arm = quaternion_from_euler(np.radians([[20.0, 0.0, 0.0], [45.0, 0.0, 0.0],
                                            [35.0, 0.0, 0.0]]), "zxy")  # z first
    shrug = JointKeys((joint, "skullbase"), times, np.stack([
        quaternion_from_euler(np.radians([[20.0, 0.0, 0.0]] * 3), "zxy"),
        np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))]))
    keyed, rotations, face, clamped, where = merge_shared((joint,), times, arm[None], (shrug,),
                                                          SKELETON)
    # about one axis, the slerps between the keys stay inside: no key is put between them
    assert np.array_equal(keyed, times) and list(where) == [0, 1, 2]
    assert [t.joints for t in face] == [("skullbase",)]
    _, report = apply_limits({joint: rotations[0]}, SKELETON)
    assert report.count == 0, "every composed key is within the limits"
    assert clamped == 2  # 20 + 45 and 20 + 35 are past 50; 20 + 20 is not
    np.testing.assert_allclose(angles_between(rotations[0], arm), np.radians([20.0, 5.0, 15.0]),
                               atol=1e-9)


def test_keys_put_between_composed_keys_keep_their_slerps_inside_and_the_rest_as_shown():
    # two keys of the left clavicle on the edge of its z range (-5 degrees, zxy) with x and y
    # turning 26 degrees between them: a viewer's slerp dips half a degree past the edge, so
    # keys go between them; the skull base, keyed there too, stays on its own slerp
    joint = "l_acromioclavicular"
    times = np.array([0.0, 0.1])
    edge = quaternion_from_euler(np.radians([[-5.0, 0.0, 0.0], [-5.0, -24.4, -10.0]]), "zxy")
    nod = quaternion_from_euler(np.radians([[0.0, 0.0, 0.0], [15.0, 0.0, 0.0]]), "xyz")
    keyed, rotations, where = _inside_between((joint, "skullbase"), times,
                                              np.stack([edge, nod]), (joint,), SKELETON)
    assert len(keyed) > 2 and list(where) == [0, len(keyed) - 1]
    np.testing.assert_allclose(rotations[1], _along(nod[0], nod[1], keyed / 0.1), atol=1e-12)
    box = SKELETON.limits_of(joint)
    lo = np.radians([[r.lo for r in box.ranges_in_order]])
    hi = np.radians([[r.hi for r in box.ranges_in_order]])
    between = np.concatenate([_along(rotations[0][k], rotations[0][k + 1], np.linspace(0, 1, 17))
                              for k in range(len(keyed) - 1)])
    assert not outside_box(between, box.order, np.repeat(lo, len(between), 0),
                           np.repeat(hi, len(between), 0), np.radians(0.5)).any()
    plain = _along(edge[0], edge[1], np.linspace(0, 1, 17))
    assert outside_box(plain, box.order, np.repeat(lo, 17, 0), np.repeat(hi, 17, 0),
                       np.radians(0.25)).any(), "without the keys it would leave the limits"


def _along(q0, q1, fractions):
    """The slerp from q0 to q1 at each of the fractions."""
    count = len(fractions)
    return slerp(np.tile(q0, (count, 1)), np.tile(q1, (count, 1)), fractions)


def test_any_and_all_of_four_are_numpys_reductions():
    from slcompile.solve.quaternions import all_of_four, any_of_four

    rng = np.random.default_rng(4)
    keys = rng.integers(0, 3, (7, 5, 4)).astype(float)
    for mask in (keys != 0, keys[1:] != keys[:-1], (keys == 1)[:, ::2], np.zeros((0, 4), bool)):
        assert np.array_equal(any_of_four(mask), np.any(mask, axis=-1))
        assert np.array_equal(all_of_four(mask), np.all(mask, axis=-1))
