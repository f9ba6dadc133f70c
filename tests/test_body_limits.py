"""Joint limits: every thesis table row converts into our axes as limits.json says, requests
beyond a limit are clamped to it and counted, requests inside are untouched, and the left side
mirrors the right."""

import re

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from slcompile.body import apply_limits, load_skeleton
from slcompile.body.limits import euler_from_quaternion, outside_box, quaternion_from_euler

SKELETON = load_skeleton()
ZERO = (0, 0)
LOCKED = {"x": ZERO, "y": ZERO, "z": ZERO}
FINGER_1 = {"x": (-15, 15), "y": (-10, 7), "z": (-25, 100)}

# Our ranges for the right side (and the centre), worked out by hand from each thesis row:
# the arm's thesis X/Y/Z become our -z/-y/-x, the shoulder's our -(X+90)/-x/+y, and so on
# (README.md). Each row: (thesis row, joints, {axis: (min, max)}).
ROWS = [
    ("4.3.1 vertebrae and skullbase ±20",
     "vl5 vl3 vl1 vt10 vt6 vt1 vc4 vc2 skullbase", {a: (-20, 20) for a in "xyz"}),
    ("4.3.1 HumanoidRoot and sacroiliac 0", "HumanoidRoot sacroiliac", LOCKED),
    ("4.3.1 sternoclavicular 0", "r_sternoclavicular", LOCKED),
    ("4.3 acromioclavicular", "r_acromioclavicular",
     {"x": (-30, 13), "y": (-13, 24), "z": (-50, 5)}),
    ("4.4 shoulder", "r_shoulder", {"x": (-158, 53), "y": (-45, 135), "z": (-170, 0)}),
    ("4.4 elbow", "r_elbow", {"x": (-146, 0), "y": (-84, 71), "z": ZERO}),
    ("4.4 wrist", "r_wrist", {"x": (-19, 33), "y": ZERO, "z": (-71, 73)}),
    ("4.5 thumb1", "r_thumb1", {"x": (-120, 90), "y": (-20, 180), "z": (-180, 0)}),
    ("4.5 thumb2", "r_thumb2", {"x": (-5, 5), "y": (-30, 85), "z": ZERO}),
    ("4.5 thumb3", "r_thumb3", {"x": ZERO, "y": (-60, 90), "z": ZERO}),
    ("4.5 middle0 index0", "r_middle0 r_index0", LOCKED),
    ("4.5 ring0", "r_ring0", {"x": (-5, 5), "y": ZERO, "z": ZERO}),
    ("4.5 pinky0", "r_pinky0", {"x": (-5, 5), "y": ZERO, "z": ZERO}),
    ("4.5 middle1", "r_middle1", FINGER_1),
    ("4.5 middle1 used for index1", "r_index1", FINGER_1),
    ("4.5 ring1", "r_ring1", {"x": (-15, 15), "y": (-25, 5), "z": (-25, 115)}),
    ("4.5 pinky1", "r_pinky1", {"x": (-15, 25), "y": (-18, 5), "z": (-25, 115)}),
    ("4.5 pinky2 ring2 middle2 index2", "r_pinky2 r_ring2 r_middle2 r_index2",
     {"x": ZERO, "y": ZERO, "z": (-5, 110)}),
    ("4.5 pinky3 ring3 middle3 index3", "r_pinky3 r_ring3 r_middle3 r_index3",
     {"x": ZERO, "y": ZERO, "z": (-15, 90)}),
]


def mirrored(ranges):
    """The left side: x keeps its sign, y and z change sign."""
    return {a: r if a == "x" else (-r[1], -r[0]) for a, r in ranges.items()}


def cases():
    for row, joints, ranges in ROWS:
        for joint in joints.split():
            yield pytest.param(joint, ranges, id=f"{row} | {joint}")
            if joint.startswith("r_"):
                yield pytest.param("l_" + joint[2:], mirrored(ranges), id=f"{row} | l_{joint[2:]}")


CASES = list(cases())


def axis_quat(axis, degrees):
    q = np.zeros(4)
    q[0] = np.cos(np.radians(degrees) / 2)
    q["xyz".index(axis) + 1] = np.sin(np.radians(degrees) / 2)
    return q


def turning(start, end, degrees):
    """Rotation by ``degrees`` in the plane that takes direction ``start`` toward ``end``."""
    axis = np.cross(start, end)
    axis = axis / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return np.concatenate([[np.cos(half)], np.sin(half) * axis])


def mirror(q):
    return np.array([q[0], q[1], -q[2], -q[3]])


def assert_same_rotation(p, q, atol=1e-9):
    assert abs(abs(float(np.dot(p, q))) - 1) < atol, (p, q)


def in_ranges(angles_deg, ranges, order, slack=1e-6):
    """Is each angle (degrees, any turn) inside its axis's range?"""
    for angle, axis in zip(angles_deg, order):
        lo, hi = ranges[axis]
        if not any(lo - slack <= angle + turn <= hi + slack for turn in (-360, 0, 360)):
            return False
    return True


def test_every_limited_joint_is_in_a_row():
    covered = {p.values[0] for p in CASES}
    limited = {n for n, lim in SKELETON.limits.items() if not SKELETON[n].is_end_site}
    assert covered == limited


@pytest.mark.parametrize("joint,ranges", CASES)
def test_ranges_match_the_thesis_row(joint, ranges):
    limits = SKELETON.limits_of(joint)
    assert {a: tuple(limits.range(a)) for a in "xyz"} == ranges


@pytest.mark.parametrize("joint,ranges", CASES)
def test_beyond_a_limit_is_clamped_to_it_and_counted(joint, ranges):
    order = SKELETON.limits_of(joint).order
    tested = 0
    for axis in "xyz":
        lo, hi = ranges[axis]
        for bound, outward in ((hi, 10), (lo, -10)):
            request = bound + outward
            if abs(request) >= 180:
                continue  # nothing lies beyond a full half-turn
            # the same rotation written as the other Euler triple may already be inside
            slot = order.index(axis)
            other = [180.0, 180.0, 180.0]
            other[slot] = 180 - request if slot == 1 else request + 180
            if in_ranges([(v + 180) % 360 - 180 for v in other], ranges, order):
                continue
            clamped, report = apply_limits({joint: axis_quat(axis, request)}, SKELETON)
            assert_same_rotation(clamped[joint], axis_quat(axis, bound))
            assert report.count == 1 and report.examined == 1
            assert report.for_joint(joint).max_degrees == pytest.approx(10)
            tested += 1
    assert tested >= 2, "every row has limits to go beyond (thumb1 has only two)"


@pytest.mark.parametrize("joint,ranges", CASES)
def test_inside_the_limits_is_untouched(joint, ranges):
    order = SKELETON.limits_of(joint).order
    requests = [axis_quat(axis, f * r) for axis in "xyz" for r in ranges[axis]
                for f in (0.5, 1.0)]
    half_way = np.array([[np.radians(0.5 * ranges[a][i]) for a in order] for i in (0, 1)])
    requests += list(quaternion_from_euler(half_way, order))
    requests = np.array(requests)
    clamped, report = apply_limits({joint: requests}, SKELETON)
    assert report.count == 0 and report.joints == ()
    assert np.array_equal(clamped[joint], requests)


def test_thesis_numbers_convert_through_the_frames():
    """What a reader checks: our ranges and order follow from the printed thesis numbers."""
    checked = 0
    for name, limits in SKELETON.limits.items():
        if limits.thesis is None:
            continue
        equations = SKELETON.frames[limits.frame]["ours"]
        order = ""
        for thesis_axis in "XYZ":
            for ours, equation in equations.items():
                sign, axis, offset = re.fullmatch(r"([+-])([XYZ])([+-]\d+)?", equation).groups()
                if axis == thesis_axis:
                    order += ours
                    lo, hi = limits.thesis[axis]
                    k, d = (1 if sign == "+" else -1), int(offset or 0)
                    assert tuple(limits.range(ours)) == tuple(sorted((k * lo + d, k * hi + d)))
        assert limits.order == order, name
        checked += 1
    assert checked == 32  # 9 vertebrae, the clavicle, 3 arm, 3 thumb and 16 finger joints


# --- the thesis's Blender rig and ours pose the arm alike ---------------------------------------

BLENDER_TO_OURS = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])  # Blender Z up, -Y front


def blender_bone_frame(direction):
    """Blender's rest frame of a bone along ``direction`` with roll 0 (vec_roll_to_mat3), as
    columns X, Y, Z in our axes."""
    x, y, z = np.asarray(direction, float) / np.linalg.norm(direction)
    theta = 1 + y
    if theta < 1e-6:  # along -Y: Blender's special case
        frame = np.diag([-1.0, -1.0, 1.0])
    else:
        frame = np.array([[1 - x * x / theta, x, -x * z / theta],
                          [-x, y, -z],
                          [-x * z / theta, z, 1 - z * z / theta]])
    return BLENDER_TO_OURS @ frame


def matrix(axis, degrees):
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i = "xyz".index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    m = np.eye(3)
    m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
    return m


def our_matrix(name, thesis_angles):
    limits = SKELETON.limits_of(name)
    equations = SKELETON.frames[limits.frame]["ours"]
    result = np.eye(3)
    for ours in limits.order:
        sign, axis, offset = re.fullmatch(r"([+-])([XYZ])([+-]\d+)?", equations[ours]).groups()
        angle = (1 if sign == "+" else -1) * thesis_angles[axis] + int(offset or 0)
        result = matrix(ours, angle) @ result
    return result


def test_thesis_rig_and_ours_put_every_arm_bone_in_the_same_place():
    """Model of the thesis's rig: crucifixion rest pose with palms down, Blender bones with
    default roll (the arm's pointing to the avatar's right, the thumb's forward), posed with
    Blender's Euler XYZ inside the thesis's ranges.  Ours: arms down, identity rest, angles
    from the frame equations of limits.json.  Every bone must end up with the same frame."""
    arm = ["r_acromioclavicular", "r_shoulder", "r_elbow", "r_wrist"]
    chains = [arm + ["r_thumb1", "r_thumb2", "r_thumb3"],
              arm + ["r_ring0", "r_ring1", "r_ring2", "r_ring3"]]
    lateral, forward = blender_bone_frame((-1, 0, 0)), blender_bone_frame((0, -1, 0))
    down = matrix("z", 90)  # takes the crucifixion-pose right arm (-x) down to -y
    rng = np.random.default_rng(3)
    for chain in chains:
        rest = {n: forward if "thumb" in n else lateral for n in chain}
        # our rest frame of each thesis bone: the clavicle as in the thesis, the arm hanging
        ours_rest = {n: rest[n] if n == arm[0] else down @ rest[n] for n in chain}
        for _ in range(100):
            thesis_world, our_world, parent_rest = np.eye(3), np.eye(3), np.eye(3)
            for name in chain:
                t = SKELETON.limits_of(name).thesis
                angles = {a: rng.uniform(t[a].lo, t[a].hi) for a in "XYZ"}
                pose = matrix("z", angles["Z"]) @ matrix("y", angles["Y"]) @ matrix("x", angles["X"])
                thesis_world = thesis_world @ parent_rest.T @ rest[name] @ pose
                our_world = our_world @ our_matrix(name, angles)
                np.testing.assert_allclose(our_world @ ours_rest[name], thesis_world, atol=1e-9,
                                           err_msg=name)
                parent_rest = rest[name]


# --- what the ranges mean in the contract's rest pose -------------------------------------------

DOWN, FRONT, LEFT, UP = (0, -1, 0), (0, 0, 1), (1, 0, 0), (0, 1, 0)
BACK, RIGHT = (0, 0, -1), (-1, 0, 0)
ANATOMY = [  # (joint, segment at rest, moved toward, degrees, degrees left after clamping)
    ("r_elbow", DOWN, FRONT, 90, 90),          # flexion
    ("r_elbow", DOWN, BACK, 10, 0),            # no hyperextension
    ("r_shoulder", DOWN, FRONT, 90, 90),       # flexion
    ("r_shoulder", DOWN, RIGHT, 90, 90),       # abduction, arm out to its own side
    ("r_shoulder", DOWN, BACK, 60, 53),        # extension stops at 53
    ("r_shoulder", DOWN, LEFT, 10, 0),         # no adduction through the body
    ("l_shoulder", DOWN, LEFT, 90, 90),
    ("l_shoulder", DOWN, RIGHT, 10, 0),
    ("r_wrist", DOWN, LEFT, 70, 70),           # palmar flexion: the right palm faces +x
    ("r_wrist", DOWN, LEFT, 80, 73),
    ("r_wrist", DOWN, FRONT, 25, 19),          # radial deviation (thumb side in front)
    ("l_wrist", DOWN, RIGHT, 80, 73),          # the left palm faces -x
    ("r_index1", DOWN, LEFT, 90, 90),          # flexion toward the palm
    ("r_index1", DOWN, RIGHT, 30, 25),         # hyperextension stops at 25
    ("l_index1", DOWN, RIGHT, 90, 90),
    ("l_index1", DOWN, LEFT, 30, 25),
    ("r_middle2", DOWN, LEFT, 120, 110),
    ("skullbase", UP, FRONT, 15, 15),          # nod
    ("skullbase", UP, FRONT, 30, 20),
]


@pytest.mark.parametrize("joint,start,toward,degrees,allowed", ANATOMY)
def test_ranges_mean_anatomical_motions(joint, start, toward, degrees, allowed):
    clamped, report = apply_limits({joint: turning(start, toward, degrees)}, SKELETON)
    assert_same_rotation(clamped[joint], turning(start, toward, allowed))
    assert report.count == (0 if allowed == degrees else 1)


# --- behaviour of apply_limits -----------------------------------------------------------------

LIMITED = sorted(n for n, lim in SKELETON.limits.items() if not lim.is_locked)
unit_quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).map(np.array).filter(
    lambda q: np.linalg.norm(q) > 0.1).map(lambda q: q / np.linalg.norm(q))


def quaternion_matrix(q):
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def euler_matrix(order, angles_deg):
    """R = R3(c) @ R2(b) @ R1(a) about the axes of ``order``, from this file's own matrices."""
    result = np.eye(3)
    for axis, angle in zip(order, angles_deg):
        result = matrix(axis, angle) @ result
    return result


def within_limits(q, joint, slack=1e-6):
    """Is rotation ``q`` within the joint's limits: is there an Euler triple with each angle
    inside its range (up to ``slack`` degrees) whose rotation is ``q``'s (up to ``slack``, as
    the angle between them)?  Away from gimbal lock the candidates are ``q``'s two triples.  At
    the lock (b = +-90) a rotation has a family of triples, R(a + t, b, c + sigma t), which meets
    the ranges iff a range end of the first or the last angle is in it; near the lock, where a
    and c are only known to about 1e-16 / cos b, the split of the family at the lock is also a
    candidate (its rotation is about cos b away, so it only counts when cos b <~ slack)."""
    limits = SKELETON.limits_of(joint)
    order = limits.order
    ranges = {axis: tuple(limits.range(axis)) for axis in "xyz"}
    q = np.asarray(q, float) / np.linalg.norm(q)  # euler_from_quaternion expects unit ones
    radians = euler_from_quaternion(q[None], order)[0]
    a, b, c = np.degrees(radians)
    triples = [[a, b, c], [(a + 360) % 360 - 180, 180 - b, (c + 360) % 360 - 180]]
    if np.cos(radians[1]) < 1e-6:
        b = np.copysign(90.0, b)
        locked = euler_matrix(order, [a, b, c])
        sigma = next(s for s in (1, -1)
                     if np.allclose(euler_matrix(order, [a + 50, b, c + 50 * s]), locked))
        (lo1, hi1), (lo3, hi3) = ranges[order[0]], ranges[order[2]]
        for t in (lo1 - a, hi1 - a, sigma * (lo3 - c), sigma * (hi3 - c)):
            triples.append([(v + 180) % 360 - 180 for v in (a + t, b, c + sigma * t)])
    wanted = quaternion_matrix(q)
    # the Frobenius distance between two rotation matrices is 2 sqrt(2) sin(angle / 2)
    return any(in_ranges(t, ranges, order, slack) and
               np.linalg.norm(euler_matrix(order, t) - wanted) / np.sqrt(2)
               <= np.radians(slack) for t in triples)


def turned_degrees(p, q):
    """The angle between the rotations of unit quaternions p and q, accurate when tiny."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    dot = abs(float(np.dot(p, q)))
    return np.degrees(2 * np.arctan2(np.linalg.norm(p[0] * q[1:] - q[0] * p[1:]
                                                    - np.cross(p[1:], q[1:])), dot))


def check_clamping(joint, q):
    once, report = apply_limits({joint: q}, SKELETON)
    twice, again = apply_limits(once, SKELETON)
    assert again.count == 0 and np.array_equal(twice[joint], once[joint])
    assert within_limits(once[joint], joint)
    assert report.examined == 1
    if report.count:
        assert report.max_degrees == pytest.approx(turned_degrees(q, once[joint]), abs=1e-6)
    else:
        assert np.array_equal(once[joint], q)
    return once[joint], report


# Hypothesis's finds at and near gimbal lock (zxy, x = -90).  The first two are at the lock and
# inside (r_shoulder: z -170, x -90, y -10 is the same rotation).  The third is 1e-6 rad from the
# lock, where its only triples are z -90, y -90 and z 90, y 90, both outside l_shoulder's
# limits; it was returned unchanged because its split at the lock (z 150, y 30) is inside.
@example(joint="r_shoulder", q=np.array([0, 0, 0.70710678, 0.70710678]))
@example(joint="l_shoulder", q=np.array([0, 0, 0.70710678, 0.70710678]))
@example(joint="l_shoulder", q=np.array([0, 7.071067811863707e-07, -0.7071067811863707,
                                         -0.7071067811863707]))
@settings(max_examples=300, deadline=None)
@given(joint=st.sampled_from(LIMITED), q=unit_quaternions)
def test_clamped_rotations_are_within_limits_and_clamping_is_idempotent(joint, q):
    check_clamping(joint, q)


def test_at_gimbal_lock_a_rotation_inside_through_another_split_is_untouched():
    q = np.array([0, 0, 1, 1]) / np.sqrt(2)  # 180 degrees about (y + z)
    order = SKELETON.limits_of("r_shoulder").order
    assert order == "zxy"
    # euler_from_quaternion gives z 180, x -90, y 0 (z outside [-170, 0]); the same rotation is
    assert_same_rotation(quaternion_from_euler(np.radians([[-170, -90, -10]]), order)[0], q)
    for joint, rotation in (("r_shoulder", q), ("l_shoulder", mirror(q))):
        clamped, report = check_clamping(joint, rotation)
        assert report.count == 0


@pytest.mark.parametrize("offset", [1e-12, 1e-9, 1e-8, 3e-8, 1e-7, 5e-7, 9.9e-7])
def test_near_gimbal_lock_a_rotation_outside_moves_to_the_lock(offset):
    """z 180, x -90 + offset, y 0: its only triples have z 180 or y 180, outside, but the
    rotation at the lock with z -170, y -10 is inside and ``offset`` away.  Within the
    tolerance (1e-6 degrees, 1.7e-8 rad) that counts as inside; beyond it the rotation moves
    there, by ``offset`` (not by the 10 degrees that clamping z 180 to -170 would take)."""
    order = SKELETON.limits_of("r_shoulder").order
    q = quaternion_from_euler(np.array([[np.pi, -np.pi / 2 + offset, 0.0]]), order)[0]
    outside = offset > np.radians(1e-6)
    for joint, rotation in (("r_shoulder", q), ("l_shoulder", mirror(q))):
        assert within_limits(rotation, joint) != outside
        clamped, report = check_clamping(joint, rotation)
        assert report.count == outside
        if outside:
            assert np.radians(report.max_degrees) == pytest.approx(offset, rel=1e-3)
            a, b, c = np.degrees(euler_from_quaternion(clamped[None], order)[0])
            assert b == pytest.approx(-90, abs=1e-12)  # at the lock, where it is inside


@pytest.mark.parametrize("degrees_off", [0.1, 0.52, 2.0, 5.0])
def test_a_degree_or_so_from_gimbal_lock_a_rotation_outside_slides_its_split(degrees_off):
    """z -40, x -90 + d, y 18 on the left shoulder (zxy; z in [0, 170]): its own triples are
    outside, and clamping them (y, then z) would turn it by 27 degrees or more; at the lock z
    + y is all that counts, and z 0, y -22 is inside, so the same middle angle with that split
    is about d sin(40) away: the clamp goes there, off the lock, with a triple a viewer's
    interpolation can start from (from a random sign of a text whose transition crossed the
    lock)."""
    order = SKELETON.limits_of("l_shoulder").order
    q = quaternion_from_euler(np.radians([[-39.4, -90.0 + degrees_off, 17.9]]), order)[0]
    clamped, report = check_clamping("l_shoulder", q)
    assert report.count == 1
    assert report.max_degrees < 0.7 * degrees_off + 1e-9
    a, b, c = np.degrees(euler_from_quaternion(clamped[None], order)[0])
    assert b == pytest.approx(-90.0 + degrees_off, abs=1e-9) and 0 <= a <= 170


def test_near_gimbal_lock_every_limited_joint_clamps_into_its_limits():
    """Rotations with the middle angle within 1e-4 rad of +-90 degrees, down to the lock."""
    rng = np.random.default_rng(11)
    for joint in LIMITED:
        order = SKELETON.limits_of(joint).order
        n = 50
        offsets = rng.choice([0.0, 1e-12, 1e-10, 1e-9, 2e-9, 1e-8, 1e-7, 9.9e-7, 1e-6, 1.1e-6,
                              1e-5, 1e-4], n) * rng.choice([-1, 1], n)
        angles = np.stack([rng.uniform(-np.pi, np.pi, n),
                           rng.choice([-1, 1], n) * np.pi / 2 + offsets,
                           rng.uniform(-np.pi, np.pi, n)], axis=-1)
        for q in quaternion_from_euler(angles, order):
            check_clamping(joint, q)


@settings(max_examples=300, deadline=None)
@given(joint=st.sampled_from([n for n in LIMITED if n.startswith("r_")]), q=unit_quaternions)
def test_left_clamping_mirrors_right_clamping(joint, q):
    left = "l_" + joint[2:]
    clamped, report = apply_limits({joint: q, left: mirror(q)}, SKELETON)
    assert_same_rotation(clamped[left], mirror(clamped[joint]), atol=1e-8)
    right_change, left_change = report.for_joint(joint), report.for_joint(left)
    assert (right_change is None) == (left_change is None)
    if right_change:
        assert left_change.max_degrees == pytest.approx(right_change.max_degrees, abs=1e-6)


def test_free_joints_pass_and_locked_joints_return_to_rest():
    q = axis_quat("x", 170)
    clamped, report = apply_limits({"r_knee": q, "chin_bottom": q, "tongue2": q,
                                    "r_sternoclavicular": q, "r_index_tip": q}, SKELETON)
    assert all(np.array_equal(clamped[n], q) for n in ("r_knee", "chin_bottom", "tongue2"))
    assert_same_rotation(clamped["r_sternoclavicular"], np.array([1.0, 0, 0, 0]))
    assert report.count == 2 and report.examined == 5
    assert report.max_degrees == pytest.approx(170)


def test_samples_keep_their_shape_and_hemisphere_and_are_counted_each():
    frames = np.array([[axis_quat("x", -150), axis_quat("x", -90), -axis_quat("x", -160)],
                       [axis_quat("x", 0), -axis_quat("x", 20), axis_quat("y", 30)]])
    clamped, report = apply_limits({"r_elbow": frames}, SKELETON)
    out = clamped["r_elbow"]
    assert out.shape == (2, 3, 4)
    assert report.examined == 6 and report.count == 3  # -150, -160 (flexion) and +20
    change = report.for_joint("r_elbow")
    assert change.count == 3 and change.max_degrees == pytest.approx(20)
    assert change.total_degrees == pytest.approx(4 + 14 + 20)
    assert out[0, 2, 0] < 0 and np.dot(out[0, 2], frames[0, 2]) > 0  # caller's hemisphere kept
    assert np.array_equal(out[0, 1], frames[0, 1]) and np.array_equal(out[1, 0], frames[1, 0])
    assert np.array_equal(out[1, 2], frames[1, 2])  # 30° pronation is allowed


def test_input_errors():
    with pytest.raises(KeyError, match="no joint 'r_elbo'"):
        apply_limits({"r_elbo": axis_quat("x", 0)}, SKELETON)
    with pytest.raises(ValueError, match=r"r_elbow: expected quaternions .* shape \(3,\)"):
        apply_limits({"r_elbow": [1, 0, 0]}, SKELETON)
    with pytest.raises(ValueError, match="r_elbow: expected unit quaternions"):
        apply_limits({"r_elbow": [2, 0, 0, 0]}, SKELETON)


def test_euler_round_trip_in_every_order():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for order in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx"):
        angles = euler_from_quaternion(q, order)
        assert np.all(np.abs(angles[:, 1]) <= np.pi / 2 + 1e-12)
        back = quaternion_from_euler(angles, order)
        np.testing.assert_allclose(np.abs(np.sum(q * back, axis=1)), 1, atol=1e-12)
        gimbal = quaternion_from_euler(np.array([[0.4, np.pi / 2, -0.3]]), order)
        again = quaternion_from_euler(euler_from_quaternion(gimbal, order), order)
        assert_same_rotation(gimbal[0], again[0], atol=1e-12)


def test_outside_box_is_outside_with_both_euler_triples():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(2000, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    lo = np.tile(np.radians([-60.0, -40.0, -90.0]), (len(q), 1))
    hi = np.tile(np.radians([90.0, 40.0, 30.0]), (len(q), 1))
    found = outside_box(q, "zyx", lo, hi, 0.01)
    # the rotation itself outside: a rotation inside the box is rebuilt from angles within it
    first = euler_from_quaternion(q, "zyx")
    second = np.stack([first[:, 0] + np.pi, np.pi - first[:, 1], first[:, 2] + np.pi], axis=-1)
    second = np.pi - np.mod(np.pi - second, 2 * np.pi)

    def excess(angles):
        return (np.maximum(lo - angles, 0) + np.maximum(angles - hi, 0)).sum(axis=1)

    expected = np.minimum(excess(first), excess(second)) > 0.01
    assert found.any() and not found.all()
    np.testing.assert_array_equal(found, expected)
