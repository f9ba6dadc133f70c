"""The conformance checker (slcompile.conformance) on synthetic files: clips made by hand (the arm
posed with the solver's solve_arm, which tests may use), written with the emitter, judged from
the bytes.  Each rule is shown to pass what the writing asks for and to fail what it does not;
the reader's sampler and forward kinematics are checked against slerp and the skeleton."""

from __future__ import annotations

import json
import math
import struct

import numpy as np
import pytest

from slcompile.body import load_skeleton
from slcompile.conformance import Judge, format_report, judge, merge_reports
from slcompile.conformance.gltfread import (
    accessor,
    read_glb,
    read_gltf_file,
    sample_keys,
    slerp,
)
from slcompile.conformance.rules import Body, SignView, read_sign
from slcompile.emit.gltf import emit_gltf
from slcompile.ir.pose import Clip, Track, TranslationTrack
from slcompile.lexicon.nonmanual import load_nonmanual
from slcompile.lexicon.sites import load_sites
from slcompile.solve.arm import hand_pose, solve_arm
from slcompile.solve.kinematics import forward_kinematics

SK = load_skeleton()
IDENTITY = (1.0, 0.0, 0.0, 0.0)
HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
HELLO_WHITE = HELLO.replace("S14c20", "S14c00")   # the same, palm toward the signer


# --- building clips ------------------------------------------------------------------------------

def seg(t0, t1, kind, symbols=(), hands=None, contacts=None):
    out = {"t0": t0, "t1": t1, "kind": kind, "symbols": list(symbols)}
    if hands:
        out["hands"] = hands
    if contacts:
        out["contacts"] = contacts
    return out


def make_clip(name, keys, source, segments, *, translations=None):
    """``keys``: [(time, {joint: (w, x, y, z)})], joints missing from a key hold the rest."""
    times = [t for t, _ in keys]
    joints = sorted({j for _, pose in keys for j in pose})
    tracks = [Track(j, times, [tuple(np.asarray(pose.get(j, IDENTITY), float)) for _, pose in keys])
              for j in joints]
    for joint, (ts, values) in (translations or {}).items():
        tracks.append(TranslationTrack(joint, ts, values))
    if not tracks:
        tracks = [Track("r_shoulder", (0.0, times[-1] if times[-1] > 0 else 1.0),
                        (IDENTITY, IDENTITY))]
    return Clip(name, tuple(tracks), {"source": source, "segments": segments, "clamped": 0})


def glb(*clips):
    return emit_gltf(SK, clips).glb()


def arm(target, palm, finger, side="right", shape="S14c"):
    solution = solve_arm(SK, side, target, palm, finger)
    return {**solution.rotations, **hand_pose(shape, side, SK).rotations}


HELLO_START = arm((-0.2, 1.45, 0.3), (0, 0, 1), (0, 1, 0))
HELLO_SEGMENTS = [seg(0.0, 0.3, "transition"),
                  seg(0.3, 0.6, "hold", [0], {"right": [0]}),
                  seg(0.6, 1.2, "move", [0, 1], {"right": [0, 1]})]


def hello(name="hello", source=HELLO, end=(-0.3, 1.45, 0.3), segments=HELLO_SEGMENTS):
    finish = arm(end, (0, 0, 1), (0, 1, 0))
    return make_clip(name, [(0.0, HELLO_START), (0.3, HELLO_START), (0.6, HELLO_START),
                            (1.2, finish)], source, segments)


def rest(name="rest", source=HELLO, segments=HELLO_SEGMENTS, duration=1.2):
    return make_clip(name, [(0.0, {}), (duration, {})], source, segments)


def result(report, rule):
    r = report[rule]
    return r.judged, r.passed


def view_of(clip):
    file = read_gltf_file(glb(clip))
    animation = file.animations[0]
    return SignView(Body.of(file), animation, read_sign(animation.extras["source"]))


# --- the reader ----------------------------------------------------------------------------------

def test_rest_pose_fk_matches_the_skeleton():
    file = read_gltf_file(glb(rest()))
    pose = file.pose(file.animations[0], [0.0, 0.7])
    for joint in SK:
        node = file.index[joint.name]
        np.testing.assert_allclose(pose.position(node), [joint.center] * 2, atol=1e-9)
        np.testing.assert_allclose(pose.rotation(node), [np.eye(3)] * 2, atol=1e-12)


def test_posed_fk_matches_the_solvers_kinematics():
    file = read_gltf_file(glb(hello()))
    pose = file.pose(file.animations[0], [0.45])
    expected = forward_kinematics(SK, HELLO_START)
    for name in ("r_wrist", "r_middle1", "r_index_tip", "r_thumb_tip", "l_wrist"):
        np.testing.assert_allclose(pose.position(file.index[name])[0], expected.positions[name],
                                   atol=1e-6)


def test_rest_palms_face_the_thighs():
    view = view_of(rest())
    cols = view.at([0.5])
    right_finger, right_palm = view.hand_axes("right", cols)
    left_finger, left_palm = view.hand_axes("left", cols)
    assert right_palm[0][0] > 0.99 and left_palm[0][0] < -0.99     # +X and -X: toward the body
    assert right_finger[0][1] < -0.99 and left_finger[0][1] < -0.99  # fingers down


def test_sampler_slerps_lerps_and_steps():
    half = math.radians(90) / 2
    q90 = (math.cos(half), math.sin(half), 0.0, 0.0)
    clip = Clip("s", (Track("r_shoulder", (0.0, 1.0), (IDENTITY, q90)),
                      Track("l_shoulder", (0.0, 1.0), (IDENTITY, q90), "STEP"),
                      TranslationTrack("HumanoidRoot", (0.0, 2.0), ((0, 1, 0), (0.2, 1, 0.4)))),
                {"source": HELLO, "segments": [], "clamped": 0})
    file = read_gltf_file(glb(clip))
    animation = file.animations[0]
    rotation, translation = file.local(animation, np.array([0.5, 1.0, 3.0]))
    quarter = math.radians(45) / 2
    np.testing.assert_allclose(rotation[file.index["r_shoulder"], 0],
                               [math.sin(quarter), 0, 0, math.cos(quarter)], atol=1e-6)
    np.testing.assert_allclose(rotation[file.index["l_shoulder"], 0], [0, 0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(rotation[file.index["l_shoulder"], 1],
                               [math.sin(half), 0, 0, math.cos(half)], atol=1e-6)
    np.testing.assert_allclose(translation[file.index["HumanoidRoot"]],
                               [[0.05, 1, 0.1], [0.1, 1, 0.2], [0.2, 1, 0.4]], atol=1e-6)
    # slerp against the closed form for two arbitrary unit quaternions, both hemispheres
    rng = np.random.default_rng(3)
    a, b = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
    for u in (0.0, 0.3, 1.0):
        theta = math.acos(abs(float(a @ b)))
        bb = b if a @ b >= 0 else -b
        want = (math.sin((1 - u) * theta) * a + math.sin(u * theta) * bb) / math.sin(theta)
        np.testing.assert_allclose(slerp(a, b, np.array(u)), want, atol=1e-12)
    keys = np.array([[[0, 0, 0, 1], [0, 0, 0, 1]]], float)
    assert sample_keys(np.array([0.0, 1.0]), keys, "LINEAR", np.array([0.5]),
                       rotation=True).shape == (1, 1, 4)


def test_accessors_in_shared_views_read_back():
    still = {"r_elbow": IDENTITY}
    clips = [make_clip("a", [(0.0, still), (0.5, still)], HELLO, []),
             make_clip("b", [(0.0, {}), (0.25, {"r_wrist": (0.6, 0.8, 0, 0)}), (0.75, {})],
                       HELLO, [])]
    data = glb(*clips)
    document, blob = read_glb(data)
    assert any(a.get("byteOffset", 0) for a in document["accessors"])  # really shared views
    file = read_gltf_file(data)
    channel = file.animation("b").channel(file.index["r_wrist"], "rotation")
    np.testing.assert_allclose(channel.times, [0, 0.25, 0.75], atol=1e-7)
    np.testing.assert_allclose(channel.values[1], [0.8, 0, 0, 0.6], atol=1e-7)  # x, y, z, w
    ibm = accessor(document, blob, document["skins"][0]["inverseBindMatrices"])
    np.testing.assert_allclose(ibm[0][:3, 3], -np.array(SK.root.center), atol=1e-6)


# --- hands: palm, fingers, handshape, location ---------------------------------------------------

def test_hello_passes_palm_fingers_and_handshape():
    report = judge(glb(hello()))
    assert not report.errors
    assert result(report, "palm") == (1, 1)
    assert result(report, "fingers") == (1, 1)
    assert result(report, "handshape") == (1, 1)
    assert result(report, "timing") == (1, 1)
    assert result(report, "plausibility") == (1, 1), format_report(report)


def test_a_gltf_with_an_embedded_buffer_is_judged_the_same():
    as_text = emit_gltf(SK, [hello()]).gltf().encode("utf-8")
    one, other = judge(as_text), judge(glb(hello()))
    assert {n: result(one, n) for n in one.rules} == {n: result(other, n) for n in other.rules}


def test_the_wrong_fill_fails_palm():
    report = judge(glb(hello(source=HELLO_WHITE)))
    assert result(report, "palm") == (1, 0)
    assert result(report, "fingers") == (1, 1)
    failure = report["palm"].failures[0]
    assert failure.symbol == 0 and failure.key == "S14c00"
    assert "toward the signer" in failure.expected


def test_rest_pose_fails_palm_and_fingers_for_hello():
    report = judge(glb(rest()))
    assert result(report, "palm") == (1, 0)
    assert result(report, "fingers") == (1, 0)


def test_side_view_palm_passes_at_rest():
    sign = "M518x529S14c10481x471"     # fill 1: the palm seen from the side, fingers... up
    report = judge(glb(rest(source=sign, segments=[seg(0.2, 0.8, "hold", [0], {"right": [0]})])))
    assert result(report, "palm") == (1, 1)      # at rest the palm faces +X: sideways


def test_side_view_with_the_fingers_across_wants_the_palm_up_or_down():
    sign = "M518x529S14c12481x471"     # fill 1, rotation 2: fingers toward the signer's left
    segments = [seg(0.0, 1.0, "hold", [0], {"right": [0]})]
    down = arm((0.0, 1.2, 0.3), (0, -1, 0), (1, 0, 0))
    toward = arm((0.0, 1.2, 0.3), (0, 0, -1), (1, 0, 0))
    report = judge(glb(make_clip("down", [(0.0, down), (1.0, down)], sign, segments),
                       make_clip("toward", [(0.0, toward), (1.0, toward)], sign, segments)))
    assert result(report, "fingers") == (2, 2)
    assert result(report, "palm") == (2, 1)
    assert report["palm"].failures[0].animation == "toward"


def test_fist_passes_and_flat_hand_fails_handshape():
    fist = "M518x529S20320481x471"
    pose = arm((-0.2, 1.45, 0.3), (0, 0, 1), (0, 1, 0), shape="S203")
    segments = [seg(0.0, 1.0, "hold", [0], {"right": [0]})]
    closed = make_clip("fist", [(0.0, pose), (1.0, pose)], fist, segments)
    flat = make_clip("flat", [(0.0, HELLO_START), (1.0, HELLO_START)], fist, segments)
    report = judge(glb(closed, flat))
    assert result(report, "handshape") == (2, 1)
    assert report["handshape"].failures[0].animation == "flat"


def test_the_lexicons_own_handshapes_pass_the_curl_thresholds():
    from slcompile.conformance.rules import CURL_LIMITS, _finger_states, finger_curls
    from slcompile.lexicon.handshapes import load_handshapes

    keys = [k for k in load_handshapes() if _finger_states(k)]
    for side in ("right", "left"):
        poses = [(float(i), hand_pose(k, side, SK).rotations) for i, k in enumerate(keys)]
        view = view_of(make_clip("shapes", poses, HELLO, []))
        curls = finger_curls(view, side, view.at([t for t, _ in poses]))
        for i, key in enumerate(keys):
            for finger, state in _finger_states(key).items():
                low, high = CURL_LIMITS[state]
                curl = curls[finger][i]
                assert (low is None or curl >= low) and (high is None or curl <= high), (
                    key, side, finger, state, curl)


def test_location_beside_the_head():
    # a hand drawn left of the head circle on the page: the avatar's +X (its left) side
    sign = "M540x540S2ff00482x483S14c10440x490"
    segments = [seg(0.0, 1.0, "hold", [1], {"left": [1]})]
    left = rest("left", sign, segments)
    right = rest("right", sign, [seg(0.0, 1.0, "hold", [1], {"right": [1]})])
    report = judge(glb(left, right))
    assert result(report, "location") == (2, 1)
    assert report["location"].failures[0].animation == "right"


@pytest.mark.parametrize("head", ["S30007", "S33b00", "S2ff00"])
def test_a_face_symbol_draws_the_head_a_hand_is_judged_against(head):
    # face symbols draw the head circle with their feature (the head's 36 x 35 box)
    sign = f"M540x540{head}482x483S14c10440x490"
    left = rest("left", sign, [seg(0.0, 1.0, "hold", [1], {"left": [1]})])
    right = rest("right", sign, [seg(0.0, 1.0, "hold", [1], {"right": [1]})])
    report = judge(glb(left, right))
    assert result(report, "location") == (2, 1)


def test_a_head_movement_is_not_a_head_circle():
    # its arrow widens the glyph past the head's box: the hands are judged against no head
    sign = "M540x550S30100482x483S14c10440x490"
    left = rest("left", sign, [seg(0.0, 1.0, "hold", [1], {"left": [1]})])
    assert result(judge(glb(left)), "location") == (0, 0)


def test_location_against_the_nearest_of_two_heads():
    # a row of two faces (a compound): the hand written left of the second face is left of
    # the head, although it is right of the first one on the page
    sign = "M640x540S2ff00382x483S2ff00582x483S14c10540x490"
    left = rest("left", sign, [seg(0.0, 1.0, "hold", [2], {"left": [2]})])
    right = rest("right", sign, [seg(0.0, 1.0, "hold", [2], {"right": [2]})])
    report = judge(glb(left, right))
    assert result(report, "location") == (2, 1)
    assert report["location"].failures[0].animation == "right"

# --- movement ------------------------------------------------------------------------------------

def test_movement_without_motion_fails():
    report = judge(glb(hello(end=(-0.2, 1.45, 0.3))))
    assert result(report, "movement") == (1, 0)
    assert "travels" in report["movement"].failures[0].measured


def test_movement_direction_follows_the_arrow():
    good = hello("good", end=(-0.3, 1.45, 0.3))      # S27106: toward the signer's right, -X
    wrong = hello("wrong", end=(-0.1, 1.45, 0.3))
    report = judge(glb(good, wrong))
    assert result(report, "movement") == (2, 1)
    assert report["movement"].failures[0].animation == "wrong"
    assert "off arrow" in report["movement"].failures[0].measured


def test_a_wall_curve_stays_in_the_wall():
    sign = "M530x530S14c20481x471S28e00500x500"      # S28e: half-circle curve, wall plane
    segments = [seg(0.0, 0.4, "hold", [0], {"right": [0]}),
                seg(0.4, 1.4, "move", [0, 1], {"right": [0, 1]})]
    centre = np.array([-0.2, 1.35, 0.3])

    def path(name, offsets):
        keys = [(0.0, arm(centre + offsets[0], (0, 0, 1), (0, 1, 0)))]
        keys += [(0.4 + i * 0.25, arm(centre + o, (0, 0, 1), (0, 1, 0)))
                 for i, o in enumerate(offsets)]
        return make_clip(name, keys, sign, segments)

    angles = np.linspace(0, math.pi, 5)
    arc = [0.08 * np.array([math.cos(a), math.sin(a), 0.0]) for a in angles]
    poke = [np.array([0.0, 0.0, 0.04 * i]) for i in range(5)]  # straight out of the wall
    report = judge(glb(path("arc", arc), path("poke", poke)), only=["movement"])
    assert result(report, "movement") == (2, 1)
    failure = report["movement"].failures[0]
    assert failure.animation == "poke" and "leaves its plane" in failure.measured


def test_a_twist_must_turn_the_hand():
    from slcompile.lexicon.movements import MovementTemplate, load_movements

    twist = next(k for k, t in load_movements().items()
                 if isinstance(t, MovementTemplate) and t.path == "rotation" and t.plane == "wall")
    sign = f"M530x530S14c20481x471{twist}00500x500"
    segments = [seg(0.0, 0.4, "hold", [0], {"right": [0]}),
                seg(0.4, 1.0, "move", [0, 1], {"right": [0, 1]})]
    turned = arm((-0.2, 1.45, 0.3), (-1, 0, 0), (0, 1, 0))
    still = make_clip("still", [(0.0, HELLO_START), (1.0, HELLO_START)], sign, segments)
    turns = make_clip("turns", [(0.0, HELLO_START), (0.4, HELLO_START), (1.0, turned)], sign,
                      segments)
    report = judge(glb(still, turns), only=["movement"])
    assert result(report, "movement") == (2, 1)
    assert report["movement"].failures[0].animation == "still"


# --- contact -------------------------------------------------------------------------------------

def _touching(distance):
    """The right palm centre ``distance`` metres in front of the chest site."""
    chest = np.array(load_sites()["chest"].position)
    goal = chest + np.array([0.0, 0.0, distance])
    target = goal + np.array([-0.05, 0.0, 0.1])
    for _ in range(4):
        pose = arm(target, (0, 0, -1), (0, 1, 0))
        points = forward_kinematics(SK, pose).positions
        palm = (points["r_wrist"] + points["r_middle1"]) / 2
        target = target + (goal - palm)
    return pose


@pytest.mark.parametrize("distance, passes", [(0.01, True), (0.10, False)])
def test_contact_distance(distance, passes):
    sign = "M530x530S14c20481x471S20500490x500"
    pose = _touching(distance)
    segments = [seg(0.0, 1.0, "hold", [0, 1], {"right": [0, 1]}, {"right": "chest"})]
    report = judge(glb(make_clip("touch", [(0.0, pose), (1.0, pose)], sign, segments)),
                   only=["contact"])
    assert result(report, "contact") == (1, int(passes))


@pytest.mark.parametrize("gap, passes", [(0.02, True), (0.30, False)])
def test_contact_with_the_other_hand(gap, passes):
    sign = "M530x530S14c20481x471S14c28510x471S20500495x500"
    right = arm((-gap / 2, 1.2, 0.3), (1, 0, 0), (0, 1, 0))
    left = arm((gap / 2, 1.2, 0.3), (-1, 0, 0), (0, 1, 0), side="left")
    pose = {**right, **left}
    segments = [seg(0.0, 1.0, "hold", [0, 1, 2], {"right": [0, 2], "left": [1]},
                    {"right": "other_hand"})]
    report = judge(glb(make_clip("clap", [(0.0, pose), (1.0, pose)], sign, segments)),
                   only=["contact"])
    assert result(report, "contact") == (1, int(passes))


def test_contact_without_a_site_fails():
    sign = "M530x530S14c20481x471S20500490x500"
    report = judge(glb(rest(source=sign, segments=[seg(0.0, 1.0, "hold", [0, 1])])),
                   only=["contact"])
    assert result(report, "contact") == (1, 0)


# --- face ----------------------------------------------------------------------------------------

def _brow_clip(name, fraction):
    key = "S30a00"                                   # eyebrows straight up
    pose = load_nonmanual()["S30a"].resolve("0", "0")
    translations = {}
    for bone, offset in pose.bones.items():
        rest_t = np.array(SK.offset(bone))
        translations[bone] = ((0.0, 0.5, 1.0),
                              (tuple(rest_t), tuple(rest_t + fraction * np.array(offset)),
                               tuple(rest_t)))
    return make_clip(name, [(0.0, {}), (1.0, {})], f"M530x530{key}482x483",
                     [seg(0.0, 1.0, "hold", [0])], translations=translations)


def test_face_bones_must_reach_half_the_lexicon_offset():
    report = judge(glb(_brow_clip("raised", 1.0), _brow_clip("faint", 0.3)), only=["face"])
    assert result(report, "face") == (2, 1)
    assert report["face"].failures[0].animation == "faint"


def test_face_reset_passes_at_rest():
    sign = "M540x540S33b00482x483"   # mouth closed neutral: every offset zero, a reset
    report = judge(glb(rest(source=sign, segments=[seg(0.0, 1.0, "hold", [0])])), only=["face"])
    assert result(report, "face") == (1, 1)


def test_face_morph_only_poses_are_counted_not_judged(monkeypatch):
    import dataclasses

    from slcompile.conformance import rules

    lexicon = dict(load_nonmanual())   # the lexicon has no morph-only face pose today: make one
    lexicon["S30a"] = dataclasses.replace(lexicon["S30a"], bones=(), joints=())
    monkeypatch.setattr(rules, "load_nonmanual", lambda: lexicon)
    report = judge(glb(_brow_clip("raised", 1.0)), only=["face"])
    assert result(report, "face") == (0, 0)
    assert report["face"].skipped == {"morph_only": 1}


# --- plausibility --------------------------------------------------------------------------------

def _bent(joint, axis, degrees):
    half = math.radians(degrees) / 2
    q = [math.cos(half), 0.0, 0.0, 0.0]
    q[1 + "xyz".index(axis)] = math.sin(half)
    return {joint: tuple(q)}


def test_plausibility_limits_and_speed():
    fine = make_clip("fine", [(0.0, {}), (1.0, _bent("r_elbow", "x", -60))], HELLO, [])
    beyond = make_clip("beyond", [(0.0, {}), (1.0, _bent("r_elbow", "x", 40))], HELLO, [])
    fast = make_clip("fast", [(0.0, {}), (0.02, _bent("r_shoulder", "x", -60)),
                              (1.0, _bent("r_shoulder", "x", -60))], HELLO, [])
    report = judge(glb(fine, beyond, fast), only=["plausibility"])
    assert result(report, "plausibility") == (3, 1)
    messages = {f.animation: f.measured for f in report["plausibility"].failures}
    assert "limits: r_elbow" in messages["beyond"]
    assert "speed: r_shoulder" in messages["fast"]
    assert report["plausibility"].failed_by == {"limits": 1, "speed": 1}


def test_plausibility_hand_in_the_torso():
    inside = arm((0.0, 1.25, 0.0), (0, 0, 1), (0, 1, 0))
    clip = make_clip("inside", [(0.0, inside), (1.0, inside)], HELLO, [])
    report = judge(glb(clip), only=["plausibility"])
    assert result(report, "plausibility") == (1, 0)
    assert "torso" in report["plausibility"].failures[0].measured


def _patch_first_rotation(data, change):
    """The .glb with the first key of the first rotation sampler changed by ``change``."""
    document, blob = read_glb(data)
    animation = document["animations"][0]
    channel = next(c for c in animation["channels"] if c["target"]["path"] == "rotation")
    acc = document["accessors"][animation["samplers"][channel["sampler"]]["output"]]
    view = document["bufferViews"][acc["bufferView"]]
    at = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    values = list(struct.unpack_from("<4f", blob, at))
    blob = bytearray(blob)
    struct.pack_into("<4f", blob, at, *change(values))
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    length = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join([struct.pack("<4sII", b"glTF", 2, length),
                     struct.pack("<I4s", len(text), b"JSON"), text,
                     struct.pack("<I4s", len(blob), b"BIN\0"), bytes(blob)])


def test_plausibility_nan_and_unit_quaternions():
    data = glb(make_clip("p", [(0.0, {}), (1.0, _bent("r_elbow", "x", -30))], HELLO, []))
    assert result(judge(data, only=["plausibility"]), "plausibility") == (1, 1)
    nan = _patch_first_rotation(data, lambda q: [float("nan")] + q[1:])
    report = judge(nan, only=["plausibility"])
    assert result(report, "plausibility") == (1, 0)
    assert "nan" in report["plausibility"].failures[0].measured
    long = _patch_first_rotation(data, lambda q: [2 * c for c in q])
    report = judge(long, only=["plausibility"])
    assert result(report, "plausibility") == (1, 0)
    assert "unit" in report["plausibility"].failures[0].measured


# --- realisation, timing, the report -------------------------------------------------------------

def test_a_symbol_no_segment_lists_is_not_realised():
    segments = [seg(0.0, 0.3, "transition"), seg(0.3, 1.2, "hold", [1], {"right": [1]})]
    report = judge(glb(hello(segments=segments)))
    for rule in ("palm", "fingers", "handshape"):
        assert report[rule].not_realised == 1 and result(report, rule) == (1, 0)
    assert report["movement"].judged == 1 and report["movement"].passed == 0


def test_timing():
    short = rest("short", segments=[seg(0.0, 0.1, "transition"), seg(0.1, 0.3, "hold", [0])])
    good = rest("good")
    slow = "AS14c20S2f700M518x529S14c20481x471S2f700490x510"   # a dynamics symbol
    dynamic = rest("dynamic", source=slow, segments=[seg(0.0, 0.2, "hold", [0])])
    report = judge(glb(short, good, dynamic), only=["timing"])
    assert result(report, "timing") == (2, 1)
    assert report["timing"].skipped == {"dynamics": 1}


def test_sentence_is_judged_for_plausibility_only():
    # the text's clip is told by its extras.signs, not by its name: a sign glossed
    # "sentence" takes that name and the text's clip becomes "sentence-2"
    text = Clip("sentence-2", (Track("r_elbow", (0.0, 1.0), (IDENTITY, IDENTITY)),),
                {"source": HELLO, "signs": [{"name": "sentence", "source": HELLO}],
                 "segments": [], "clamped": 0})
    report = judge(glb(rest("sentence"), text))
    assert report.sentences == 1
    assert result(report, "plausibility") == (2, 2)
    assert result(report, "palm") == (1, 0)            # the sign, at rest: palm wrong
    assert all(r.judged <= 1 for name, r in report.rules.items() if name != "plausibility")


def test_only_and_the_report_table():
    report = judge(glb(hello()), only=["palm", "timing"])
    assert list(report.rules) == ["palm", "timing"]
    with pytest.raises(ValueError, match="unknown rule"):
        judge(glb(hello()), only=["palms"])
    table = format_report(judge(glb(hello(), rest())))
    assert "palm" in table and "plausibility" in table and "not realised" in table
    assert "rest #0 S14c20" in table     # a failure example


def test_judge_batches_many_files_into_one_report():
    files = [glb(hello(f"h{i}")) for i in range(3)] + [glb(rest())]
    together = Judge()
    for data in files:
        together.add(data)
    total = together.report()
    merged = merge_reports(judge(data) for data in files)
    assert total.animations == merged.animations == 4
    for name in total.rules:
        assert result(total, name) == result(merged, name)
    assert result(total, "palm") == (4, 3)


def test_the_checker_does_not_import_the_stages_it_judges():
    import ast
    from pathlib import Path

    import slcompile.conformance as package

    for path in Path(package.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                assert not name.startswith(("slcompile.solve", "slcompile.resolve",
                                            "slcompile.analyse")), f"{path.name} imports {name}"
