"""Stage 4, solve: hands kept out of the torso between keys (via poses, :mod:`.clearance`),
and joint speeds bounded along the way the densified keys take (:func:`motion._slowed`).
Ways between random arm poses around the chest, checked by forward kinematics of their own;
signs of the dev dictionary whose shoulder turned too fast, judged by the conformance checker
on the compiled file."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.body import load_skeleton
from slcompile.body.limits import apply_limits
from slcompile.compiler import body_model, choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.pipeline import check
from slcompile.resolve import resolve
from slcompile.solve import motion
from slcompile.solve.arms import ARM_JOINTS, hand_orientations, solve_arms
from slcompile.solve.body import BodyModel
from slcompile.solve import clearance
from slcompile.solve.clearance import TorsoClearance
from slcompile.solve.interpolate import PoseInterpolator
from slcompile.solve.kinematics import forward_kinematics
from slcompile.solve.quaternions import angles_between
from slcompile.syntax import parse

SKELETON = load_skeleton()
RIGHT_ARM = tuple("r_" + j for j in ARM_JOINTS)
AFRICAN = "AS1f710S2e300S2f900S33200M527x558S33200482x482S2f900495x524S2e300488x531S1f710507x505"
"""A way between two of its poses goes through the chest (dev dictionary; JOY, here before, no
longer needs a via since its first hold moves a little so that its palm reads as written)."""
BEARD = ("M531x560S2ff00482x483S15410516x497S15418469x497S21100516x524S21100470x524"
         "S2880d506x540S28815473x540")
"""Dev dictionary, BEARD: both hands come down from the ears to under the chin, each way there
through the top of the chest; a via that moved out only the arm deeper in left the other
hand in the chest."""
TOO_FAST = {  # a stroke's Euler-angle way turned the shoulder at 2,600 and 4,500 degrees/s;
    # not slowed, the shoulder of ISSUES (dev dictionary) turns at 1,900 degrees/s (DAYDREAM
    # and BACK, here before, no longer turn that fast: DAYDREAM touches with its hand turned,
    # BACK's flipped stroke chooses its elbow afresh, stroke_path.unflipped_runs)
    "issues": "AS11010S11018S26726S2df06S2df1eS2fb00S2df06S2df1eS2fb00S2df06S2df1eS2fb00"
              "M577x533S11010455x506S11018424x506S26726496x510S2fb00547x467S2fb00495x468"
              "S2fb00440x468S2df06450x477S2df06557x477S2df06504x478S2df1e423x476S2df1e477x477"
              "S2df1e530x477",
}


def plausibility_problems(fsw: str) -> list[str]:
    output = compile_to_gltf([parse(fsw, fmt="fsw")], avatar=choose_avatar("man"), mesh=False)
    result = judge(output.gltf.glb(), only=["plausibility"])["plausibility"]
    return [f.measured for f in result.failures]


def plan_of(fsw: str, name: str = "sign"):
    document = parse(fsw, fmt="fsw")
    return resolve(document.entries[0].items[0], check(document).readings[(1, 0)], name=name)


def random_arm_poses(count: int, seed: int) -> np.ndarray:
    """Right-arm poses (count, 4, 4) solved for wrists around the chest (some behind its
    front), hands turned every way."""
    rng = np.random.default_rng(seed)
    targets = np.column_stack([rng.uniform(-0.35, 0.25, count), rng.uniform(1.0, 1.5, count),
                               rng.uniform(-0.05, 0.35, count)])
    hands = hand_orientations(SKELETON, "right", rng.normal(size=(count, 3)),
                              rng.normal(size=(count, 3)))
    solved = solve_arms(SKELETON, "right", targets, hands)
    return np.stack([solved.rotations[j] for j in RIGHT_ARM], axis=1)


def hand_in_torso(body: BodyModel, pose: np.ndarray) -> float:
    """How deep (metres) the right hand's deepest joint is in the body's torso, by forward
    kinematics of its own (not the module's)."""
    below, seen = [], {"r_wrist"}
    for name in SKELETON.names:
        if SKELETON[name].parent in seen:
            seen.add(name)
            below.append(name)
    posed = forward_kinematics(SKELETON, dict(zip(RIGHT_ARM, pose)), joints=below)
    points = np.array([posed.position(n) for n in ["r_wrist", *below]])
    ahead = points[:, 2] > SKELETON["vt6"].center[2]  # torso_exit counts the back as inside
    return float(body.torso_exit(points[ahead], margin=0.0).max(initial=0.0))


def test_a_way_through_the_torso_gets_a_via_outside_it_within_the_limits():
    keys = random_arm_poses(400, seed=3)
    clearance = TorsoClearance(SKELETON, RIGHT_ARM)
    vias = clearance.vias(keys, np.ones(len(keys) - 1, bool), np.ones(len(keys) - 1, bool),
                          PoseInterpolator(SKELETON, RIGHT_ARM))
    assert len(vias) >= 5
    body = BodyModel(SKELETON)
    outside = 0
    for via in vias:
        assert 0 < via.fraction < 1 and via.depth > 0
        for column, joint in enumerate(RIGHT_ARM):  # solved by the arm solver: in its limits
            clamped, _ = apply_limits({joint: via.pose[column][None]}, SKELETON)
            assert np.degrees(angles_between(clamped[joint][0], via.pose[column])) < 0.01
        outside += hand_in_torso(body, via.pose) == 0.0
    assert outside >= 0.8 * len(vias)  # a few cannot get out within the limits
    # an interval whose keys are both inside the torso is the reaching's, not a via's
    inside = [hand_in_torso(body, k) > 0.02 for k in keys]
    assert not any(inside[v.interval] and inside[v.interval + 1] for v in vias)


@pytest.mark.parametrize("name", sorted(TOO_FAST))
def test_no_joint_turns_faster_than_the_bound_along_a_stroke(name, monkeypatch):
    assert plausibility_problems(TOO_FAST[name]) == []
    monkeypatch.setattr(motion, "_slowed", lambda laid, dense, frames, where, added:
                        (laid, dense, frames, where))
    assert any(p.startswith("speed") for p in plausibility_problems(TOO_FAST[name]))


def test_a_via_moves_out_every_hand_that_is_in_the_torso_there():
    assert plausibility_problems(BEARD) == []


def test_a_via_is_solved_within_the_limits_and_moves_the_time_after_it(monkeypatch):
    seen = []
    real = motion._with_vias

    def recording(laid, vias, clearance, fps):
        seen.append((laid, vias))
        return real(laid, vias, clearance, fps)

    monkeypatch.setattr(motion, "_with_vias", recording)
    solved = motion.solve_plans([plan_of(AFRICAN)], BodyModel(SKELETON))[0]
    assert seen, "african's way between two poses needs a via"
    laid, vias = seen[0]
    for via in vias:
        assert 0 < via.fraction < 1 and via.depth > 0
        for j in ARM_JOINTS:
            column = laid.joints.index("r_" + j)
            clamped, _ = apply_limits({"r_" + j: via.pose[column][None]}, SKELETON)
            assert np.degrees(angles_between(clamped["r_" + j][0], via.pose[column])) < 0.01
    # the segments still tile the clip, and its keys go forward in time
    segments = solved.segments
    assert all(a["t1"] == b["t0"] for a, b in zip(segments, segments[1:]))
    assert np.isclose(segments[-1]["t1"], solved.times[-1])
    assert np.all(np.diff(solved.times) > 0)
    assert segments[-1]["t1"] * 30.0 >= laid.end  # a way round takes no less time


def test_the_same_plans_give_the_same_keys_with_vias():
    plan = plan_of(AFRICAN)
    first, second = (motion.solve_plans([plan], BodyModel(SKELETON))[0] for _ in range(2))
    assert np.array_equal(first.rotations, second.rotations)
    assert np.array_equal(first.times, second.times)


SWING = ("AS17d21S15a56S20e00S22f00S18521M522x540S15a56495x528S20e00478x528S17d21488x505"
         "S22f00493x487S18521493x461")
"""Dev dictionary, SWEDEN: in one step of its stroke the Man's right arm swings round and its
hand goes 2.5 cm into the chest and out again between the step's midpoint and its keys (the
sign that showed it first, 11 cm deep, is now read with its flat hand as the other hand)."""


def deepest_hand_point(body: BodyModel, solved) -> float:
    """How deep (metres) any point of the right hand goes into the torso at the solved
    sign's keys, by forward kinematics of every keyed joint."""
    below, seen = [], {"r_wrist"}
    for name in body.skeleton.names:
        if body.skeleton[name].parent in seen:
            seen.add(name)
            below.append(name)
    posed = forward_kinematics(body.skeleton, dict(zip(solved.joints, solved.rotations)),
                               joints=["r_wrist", *below])
    points = np.stack([posed.positions[n] for n in ["r_wrist", *below]], axis=1)
    ahead = points[..., 2] > body.skeleton["vt6"].center[2]  # torso_exit counts the back too
    return float(np.where(ahead, body.torso_exit(points, margin=0.0), 0.0).max())


def test_a_stroke_step_the_arm_swings_round_in_is_followed_at_more_fractions(monkeypatch):
    body = body_model(choose_avatar("man"))
    followed = motion.solve_plans([plan_of(SWING)], body)[0]
    assert deepest_hand_point(body, followed) < 0.005
    monkeypatch.setattr(clearance, "STROKE_STEP_RADIANS", np.inf)  # the midpoint alone
    assert deepest_hand_point(body, motion.solve_plans([plan_of(SWING)], body)[0]) > 0.02
