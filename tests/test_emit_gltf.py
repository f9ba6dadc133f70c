"""The glTF writer: the skeleton and clips as glTF 2.0 that the Khronos validator passes with 0
errors and 0 warnings, that three.js loads and plays to the poses an independent forward
kinematics computes, with the structure and extras of the output contract, byte for byte the
same on every run."""

from __future__ import annotations

import base64
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gltf_tools import (
    REPO, accessor, node, positions, read_glb, read_gltf, three_check, validate,
)
from slcompile.body import load_skeleton
from slcompile.emit import GltfOutput, SkinnedMesh, bone_mesh, emit_gltf, write_glb, write_gltf
from slcompile.emit.buffers import FLOAT, UNSIGNED_BYTE, BufferBuilder
from slcompile.emit.gltf import exact_weights
from slcompile.ir.pose import Clip, ClipError, JointKeys, Track, TranslationTrack

SKELETON = load_skeleton()
IDENTITY_WXYZ = (1.0, 0.0, 0.0, 0.0)
X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
TOLERANCE_M = 1e-3  # the brief's 1 mm; the observed differences are float32 rounding (~1e-7)


def q_wxyz(axis, degrees):
    """The unit quaternion (w, x, y, z) of a turn about ``axis``."""
    half = math.radians(degrees) / 2
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (math.cos(half), *(math.sin(half) * axis))


ROOT_REST = SKELETON.offset("HumanoidRoot")
ROOT_END = (ROOT_REST[0], ROOT_REST[1], ROOT_REST[2] + 0.05)

EXTRAS = {
    "source": "M518x529S14c20481x471S27106503x489",
    "gloss": "TEST-RAISE",
    "entry": "1234",
    "segments": [
        {"t0": 0.0, "t1": 0.4, "kind": "transition", "symbols": []},
        {"t0": 0.4, "t1": 1.0, "kind": "move", "symbols": [0, 1]},
    ],
    "clamped": 3,
}


def arm_clip() -> Clip:
    """Raise the right arm 90 degrees sideways (shoulder z -90, abduction), bend the elbow
    (x -80, flexion), flex the wrist and curl the index finger (z +, flexion); move the root
    5 cm forward."""
    three = (0.0, 0.4, 1.0)
    return Clip("raise-arm", (
        Track("r_shoulder", three, (IDENTITY_WXYZ, q_wxyz(Z, -45), q_wxyz(Z, -90))),
        Track("r_elbow", three, (IDENTITY_WXYZ, q_wxyz(X, -30), q_wxyz(X, -80))),
        Track("r_wrist", three, (IDENTITY_WXYZ, IDENTITY_WXYZ, q_wxyz((1, 0, 1), 35))),
        Track("r_index1", (0.0, 1.0), (IDENTITY_WXYZ, q_wxyz(Z, 60))),
        Track("r_index2", (0.0, 1.0), (IDENTITY_WXYZ, q_wxyz(Z, 70))),
        Track("r_index3", (0.0, 1.0), (IDENTITY_WXYZ, q_wxyz(Z, 40))),
        TranslationTrack("HumanoidRoot", (0.0, 1.0), (ROOT_REST, ROOT_END)),
    ), EXTRAS)


def step_clip() -> Clip:
    return Clip("step-wrist", (
        Track("r_wrist", (0.0, 0.5, 1.0), (IDENTITY_WXYZ, q_wxyz(X, 40), q_wxyz(Z, -50)),
              interpolation="STEP"),
    ), {"source": "M508x515S10000493x485", "segments": [], "clamped": 0})


CLIPS = (arm_clip(), step_clip())
MESH = bone_mesh(SKELETON)


def build_outputs() -> dict[str, bytes]:
    """Every file the tests look at, as bytes (also run in a subprocess for determinism)."""
    bare = emit_gltf(SKELETON, CLIPS)
    bones = emit_gltf(SKELETON, CLIPS, mesh=MESH)
    return {
        "skeleton.glb": bare.glb(), "skeleton.gltf": bare.gltf().encode(),
        "bones.glb": bones.glb(), "bones.gltf": bones.gltf().encode(),
        "rest.glb": write_glb(SKELETON), "rest.gltf": write_gltf(SKELETON).encode(),
    }


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("gltf")
    paths = {}
    for name, data in build_outputs().items():
        paths[name] = folder / name
        paths[name].write_bytes(data)
    return paths


def load(path: Path) -> tuple[dict, bytes]:
    if path.suffix == ".glb":
        return read_glb(path.read_bytes())
    return read_gltf(path.read_text(encoding="utf-8"))


# --- independent forward kinematics ----------------------------------------------------------

def matrix_wxyz(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def slerp_wxyz(a, b, u):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    dot = a @ b
    if dot < 0:
        b, dot = -b, -dot
    if dot > 0.9995:
        q = a + u * (b - a)
        return q / np.linalg.norm(q)
    angle = math.acos(dot)
    return (math.sin((1 - u) * angle) * a + math.sin(u * angle) * b) / math.sin(angle)


def value_at(track, t):
    """A track's value at time t, LINEAR (slerp / lerp) or STEP, clamped at the ends."""
    times = np.array(track.times_s)
    values = np.array(track.rotations_wxyz if isinstance(track, Track) else track.translations_m)
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right")) - 1
    if track.interpolation == "STEP":
        return values[k]
    u = (t - times[k]) / (times[k + 1] - times[k])
    if isinstance(track, Track):
        return slerp_wxyz(values[k], values[k + 1], u)
    return values[k] + u * (values[k + 1] - values[k])


def pose(clip: Clip | None, t: float) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World rotation matrices and positions of every joint, from the skeleton's centres and the
    clip's keys at time t (None: the rest pose)."""
    local = {}
    root = np.array(SKELETON.root.center)
    for track in (clip.tracks if clip else ()):
        if isinstance(track, Track):
            local[track.joint] = matrix_wxyz(value_at(track, t))
        else:
            root = value_at(track, t)
    world_r, world_p = {}, {}
    for joint in SKELETON:
        r = local.get(joint.name, np.eye(3))
        if joint.parent is None:
            world_r[joint.name], world_p[joint.name] = r, root
            continue
        offset = np.array(joint.center) - np.array(SKELETON[joint.parent].center)
        world_p[joint.name] = world_p[joint.parent] + world_r[joint.parent] @ offset
        world_r[joint.name] = world_r[joint.parent] @ r
    return world_r, world_p


def skinned_vertices(world_r, world_p) -> np.ndarray:
    """The stick mesh's vertices moved rigidly with their (single) joint."""
    names = SKELETON.names
    out = np.empty_like(MESH.positions)
    for i, (vertex, j) in enumerate(zip(MESH.positions, MESH.joints[:, 0])):
        joint = SKELETON[names[j]]
        out[i] = world_r[joint.name] @ (vertex - np.array(joint.center)) + world_p[joint.name]
    return out


# --- the Khronos validator -------------------------------------------------------------------

def test_validator_reports_no_errors_and_no_warnings(files):
    reports = {Path(r["file"]).name: r for r in validate(*files.values())}
    assert set(reports) == set(files)
    for name, report in reports.items():
        assert (report["numErrors"], report["numWarnings"]) == (0, 0), (name, report["messages"])
        assert report["info"]["hasSkins"] is True
    # with a mesh there is nothing at all to report; without one, only that the skin is not
    # attached to a mesh (an information, not a warning)
    for name in ("bones.glb", "bones.gltf"):
        assert reports[name]["messages"] == []
        assert reports[name]["info"]["totalVertexCount"] == len(MESH.positions)
    for name in ("skeleton.glb", "skeleton.gltf", "rest.glb", "rest.gltf"):
        assert [(m["code"], m["pointer"]) for m in reports[name]["messages"]] == [
            ("UNUSED_OBJECT", "/skins/0")]
    assert reports["skeleton.glb"]["info"]["animationCount"] == 2


def test_validator_output_reports_a_broken_file(tmp_path):
    # the harness itself: an invalid file gives errors, not a silent pass
    document, blob = read_glb(write_glb(SKELETON, CLIPS))
    document["animations"][0]["samplers"][0]["interpolation"] = "CUBIC"
    document["accessors"][document["animations"][0]["samplers"][0]["input"]].pop("min")
    broken = tmp_path / "broken.gltf"
    document["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                     + base64.b64encode(blob).decode())
    broken.write_text(json.dumps(document))
    (report,) = validate(broken)
    codes = {m["code"] for m in report["messages"]}
    assert report["numErrors"] > 0 and "ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS" in codes


# --- three.js --------------------------------------------------------------------------------

ARM_TIMES = (0.0, 0.2, 0.4, 0.7, 1.0)


@pytest.fixture(scope="module")
def arm_samples(files) -> dict[str, dict]:
    results = {}
    for name in ("skeleton.glb", "skeleton.gltf", "bones.glb", "bones.gltf"):
        results[name] = three_check(files[name], clip="raise-arm", times=(*ARM_TIMES[:-1], "end"),
                                    vertices=name.startswith("bones"))
    return results


@pytest.mark.parametrize("name", ["skeleton.glb", "skeleton.gltf", "bones.glb", "bones.gltf",
                                  "rest.glb"])
def test_three_loads_the_rest_pose_at_the_skeletons_centres(files, name):
    report = three_check(files[name])
    (sample,) = report["samples"]
    found = positions(sample)
    for joint in SKELETON:
        assert np.allclose(found[joint.name], joint.center, atol=1e-6), joint.name
    expected_clips = [] if name.startswith("rest") else ["raise-arm", "step-wrist"]
    assert [a["name"] for a in report["animations"]] == expected_clips
    if name.startswith("bones"):
        (mesh,) = report["skinnedMeshes"]
        assert mesh["bones"] == list(SKELETON.names)
        assert mesh["vertexCount"] == len(MESH.positions)


def test_three_sees_the_clips_tracks(arm_samples):
    (arm, step) = arm_samples["skeleton.glb"]["animations"]
    assert arm["duration"] == pytest.approx(1.0)
    assert arm["tracks"] == ["HumanoidRoot.position", "r_shoulder.quaternion",
                             "r_elbow.quaternion", "r_wrist.quaternion", "r_index1.quaternion",
                             "r_index2.quaternion", "r_index3.quaternion"]
    assert step["tracks"] == ["r_wrist.quaternion"]


@pytest.mark.parametrize("name", ["skeleton.glb", "skeleton.gltf", "bones.glb", "bones.gltf"])
def test_three_plays_the_clip_to_where_forward_kinematics_puts_the_joints(arm_samples, name):
    clip = CLIPS[0]
    samples = arm_samples[name]["samples"]
    assert [s["time"] for s in samples] == pytest.approx(ARM_TIMES)
    for sample in samples:
        _, expected = pose(clip, sample["time"])
        found = positions(sample)
        for joint in SKELETON:
            error = np.linalg.norm(found[joint.name] - expected[joint.name])
            assert error < TOLERANCE_M, (sample["time"], joint.name, error)
    # at time 0 the clip is the rest pose; at its end the arm is up and the finger curled
    first, last = positions(samples[0]), positions(samples[-1])
    for joint in SKELETON:
        assert np.allclose(first[joint.name], joint.center, atol=1e-6), joint.name
    shoulder, wrist = last["r_shoulder"], last["r_wrist"]
    assert wrist[0] < shoulder[0] - 0.25  # out to the avatar's right (-X)
    assert np.linalg.norm(last["r_index_tip"] - np.array(SKELETON["r_index_tip"].center)) > 0.3


@pytest.mark.parametrize("name", ["bones.glb", "bones.gltf"])
def test_three_skins_the_stick_figure_with_the_joints(arm_samples, name):
    clip = CLIPS[0]
    for sample in arm_samples[name]["samples"]:
        found = np.array(sample["vertices"]["bones"])
        expected = skinned_vertices(*pose(clip, sample["time"]))
        assert np.abs(found - expected).max() < TOLERANCE_M, sample["time"]


def test_three_holds_step_keys(files):
    clip = CLIPS[1]
    report = three_check(files["bones.glb"], clip="step-wrist", times=(0.25, 0.5, 0.75, "end"),
                         nodes=["r_wrist", "r_middle_tip"])
    for sample in report["samples"]:
        world_r, world_p = pose(clip, sample["time"])
        found = sample["nodes"]["r_middle_tip"]["position"]
        assert np.allclose(found, world_p["r_middle_tip"], atol=TOLERANCE_M), sample["time"]
    at_quarter, at_three_quarters = report["samples"][0], report["samples"][2]
    assert np.allclose(at_quarter["nodes"]["r_middle_tip"]["position"],
                       SKELETON["r_middle_tip"].center, atol=1e-6)  # still the first key
    assert not np.allclose(at_three_quarters["nodes"]["r_middle_tip"]["position"],
                           SKELETON["r_middle_tip"].center, atol=1e-3)


# --- structure and extras (the output contract) ----------------------------------------------

CONTRACT_JOINTS = (
    "HumanoidRoot sacroiliac vl5 vl3 vl1 vt10 vt6 vt1 vc4 vc2 skullbase temporomandibular "
    "l_eyeball_joint r_eyeball_joint chin_bottom l_lip_inner_corner l_brow_inner_corner "
    "l_eyelid_inner_up1 nose_tip l_eyelid_inner_low l_ear_top tongue1 tongue2 tongue3 tongue4"
).split() + [
    f"{side}_{name}" for side in "lr" for name in (
        "sternoclavicular acromioclavicular shoulder elbow wrist thumb1 thumb2 thumb3 "
        "hip knee ankle subtalar midtarsal metatarsal "
        "thumb_tip index_tip middle_tip ring_tip pinky_tip".split()
        + [f"{finger}{k}" for finger in ("index", "middle", "ring", "pinky") for k in range(4)])
]


@pytest.mark.parametrize("name", ["skeleton.glb", "bones.gltf"])
def test_nodes_are_the_joints_with_their_offsets_and_one_skin(files, name):
    document, blob = load(files[name])
    nodes = document["nodes"]
    joint_nodes = nodes[:len(SKELETON)]
    assert [n["name"] for n in joint_nodes] == list(SKELETON.names)
    assert set(CONTRACT_JOINTS) <= set(SKELETON.names)
    assert len({n["name"] for n in nodes}) == len(nodes)
    for joint, node_ in zip(SKELETON, joint_nodes):
        assert node_["translation"] == list(SKELETON.offset(joint.name))
        assert not {"rotation", "scale", "matrix", "mesh", "skin"} & set(node_)
        assert [nodes[c]["name"] for c in node_.get("children", [])] == list(
            SKELETON.children(joint.name))
    (skin,) = document["skins"]
    assert skin["joints"] == list(range(len(SKELETON)))
    assert nodes[skin["skeleton"]]["name"] == "HumanoidRoot"
    ibm = accessor(document, blob, skin["inverseBindMatrices"])
    for joint, matrix in zip(SKELETON, ibm):
        expected = np.eye(4)
        expected[:3, 3] = -np.array(joint.center)
        assert np.allclose(matrix, expected, atol=1e-7), joint.name
    scene = document["scenes"][document["scene"]]
    if name.startswith("bones"):
        mesh_node = nodes[len(SKELETON)]
        assert mesh_node == {"name": "bones", "mesh": 0, "skin": 0}
        assert scene["nodes"] == [0, len(SKELETON)]
    else:
        assert len(nodes) == len(SKELETON) and scene["nodes"] == [0]
        assert "meshes" not in document


@pytest.mark.parametrize("name", ["skeleton.glb", "skeleton.gltf"])
def test_animations_carry_the_extras_and_linear_samplers_with_bounded_times(files, name):
    document, blob = load(files[name])
    arm, step = document["animations"]
    assert (arm["name"], step["name"]) == ("raise-arm", "step-wrist")
    assert arm["extras"] == json.loads(json.dumps(EXTRAS))
    assert step["extras"] == {"source": "M508x515S10000493x485", "segments": [], "clamped": 0}
    assert {s["interpolation"] for s in arm["samplers"]} == {"LINEAR"}
    assert {s["interpolation"] for s in step["samplers"]} == {"STEP"}
    clip = CLIPS[0]
    tracks = {(t.joint, t.path): t for t in clip.tracks}
    for channel in arm["channels"]:
        sampler = arm["samplers"][channel["sampler"]]
        target = (document["nodes"][channel["target"]["node"]]["name"], channel["target"]["path"])
        track = tracks.pop(target)
        times_acc = document["accessors"][sampler["input"]]
        times = accessor(document, blob, sampler["input"])[:, 0]
        assert times_acc["min"] == [0.0] and times_acc["max"] == [times[-1]]
        assert times.tolist() == pytest.approx(track.times_s) and np.all(np.diff(times) > 0)
        values = accessor(document, blob, sampler["output"])
        if target[1] == "rotation":  # glTF x, y, z, w from our w, x, y, z
            expected_xyzw = np.array(track.rotations_wxyz)[:, [1, 2, 3, 0]]
            assert np.allclose(values, expected_xyzw, atol=1e-7)
        else:
            assert np.allclose(values, track.translations_m, atol=1e-7)
    assert not tracks  # every track was written
    # the three tracks keyed at (0, 0.4, 1) share one input accessor
    shared = {s["input"] for s in arm["samplers"][1:4]}
    assert len(shared) == 1


def test_output_bytes_are_identical_on_every_run(files):
    again = build_outputs()
    for name, path in files.items():
        assert again[name] == path.read_bytes(), name
    # and in fresh interpreters with other hash seeds
    script = ("import hashlib, test_emit_gltf as t; "
              "print({k: hashlib.sha256(v).hexdigest() for k, v in t.build_outputs().items()})")
    here = {k: hashlib.sha256(v).hexdigest() for k, v in again.items()}
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed,
                   PYTHONPATH=os.pathsep.join([str(REPO / "tests"), str(REPO)]))
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              env=env, cwd=REPO, timeout=120)
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip() == repr(here)


def test_save_chooses_the_format_by_extension(tmp_path):
    output = emit_gltf(SKELETON, CLIPS[:1])
    assert isinstance(output, GltfOutput)
    assert output.save(tmp_path / "a.glb").read_bytes() == output.glb()
    assert output.save(tmp_path / "a.gltf").read_text() == output.gltf()
    with pytest.raises(ValueError, match=".glb or .gltf"):
        output.save(tmp_path / "a.obj")


# --- what the clips and the emitter refuse ---------------------------------------------------

def _track(**changes):
    fields = {"joint": "r_elbow", "times_s": (0.0, 1.0),
              "rotations_wxyz": (IDENTITY_WXYZ, q_wxyz(X, -30))} | changes
    return Track(**fields)


@pytest.mark.parametrize("changes, message", [
    ({"times_s": (0.1, 1.0)}, "first key must be at time 0"),
    ({"times_s": (0.0, 0.0)}, "strictly increase"),
    ({"times_s": (0.0, math.nan)}, "finite"),
    ({"times_s": ()}, "at least one key"),
    ({"rotations_wxyz": (IDENTITY_WXYZ,)}, "1 values for 2 times"),
    ({"rotations_wxyz": (IDENTITY_WXYZ, (1.0, 1.0, 0.0, 0.0))}, "not a unit quaternion"),
    ({"interpolation": "CUBICSPLINE"}, "interpolation must be one of"),
])
def test_tracks_refuse_what_the_contract_forbids(changes, message):
    with pytest.raises(ClipError, match=message):
        _track(**changes)


IDENTITY_ROWS = np.tile(IDENTITY_WXYZ, (2, 2, 1))


@pytest.mark.parametrize("changes, message", [
    ({"times_s": (0.1, 1.0)}, "first key must be at time 0"),
    ({"times_s": (0.0, 0.0)}, "strictly increase"),
    ({"times_s": (0.0, math.nan)}, "finite"),
    ({"times_s": (0.0, math.inf)}, "finite"),
    ({"times_s": (0.0, math.inf, math.inf), "values": np.tile(IDENTITY_WXYZ, (2, 3, 1))},
     "finite"),
    ({"times_s": ()}, "at least one key"),
    ({"values": IDENTITY_ROWS[:, :1]}, "shape"),
    ({"values": IDENTITY_ROWS * math.nan}, "finite"),
    ({"values": IDENTITY_ROWS * 1.01}, "unit quaternions"),
    ({"values": np.full((2, 2, 3), math.inf), "path": "translation"}, "finite"),
    ({"path": "scale"}, "rotation or translation"),
    ({"joints": ("r_elbow", "r_elbow")}, "listed twice"),
])
def test_joint_keys_refuse_what_the_contract_forbids(changes, message):
    fields = {"joints": ("r_elbow", "r_wrist"), "times_s": (0.0, 1.0),
              "values": IDENTITY_ROWS} | changes
    with pytest.raises(ClipError, match=message):
        JointKeys(**fields)


def test_joint_keys_split_into_groups_are_those_made_one_by_one():
    rng = np.random.default_rng(3)
    values = rng.normal(size=(3, 5, 4))
    values /= np.linalg.norm(values, axis=-1, keepdims=True)
    joints, times = ("r_elbow", "r_wrist", "l_elbow"), np.array([0.0, 0.2, 0.5, 0.7, 1.0])
    keys = JointKeys(joints, times, values)
    masks = [np.array([1, 0, 1, 0, 1], bool), np.ones(5, bool)]
    groups = keys.split([[0, 2], [1]], masks)
    for group, rows, mask in zip(groups, [[0, 2], [1]], masks):
        alone = JointKeys(tuple(joints[r] for r in rows), times[mask], values[rows][:, mask])
        assert group.joints == alone.joints and group.path == alone.path
        assert np.array_equal(group.times_s, alone.times_s)
        assert np.array_equal(group.values, alone.values)
        assert not group.values.flags.writeable and not group.times_s.flags.writeable
    with pytest.raises(ClipError, match="from the first"):
        keys.split([[0]], [np.array([0, 1, 1, 1, 1], bool)])
    with pytest.raises(ClipError, match="two groups"):
        keys.split([[0, 1], [1, 2]], masks)


@pytest.mark.parametrize("extras, message", [
    ({"segments": [], "clamped": 0}, "lack \\['source'\\]"),
    ({"source": "M1", "segments": [], "clamped": -1}, "'clamped' must be a count"),
    ({"source": "M1", "segments": [], "clamped": True}, "'clamped' must be a count"),
    ({"source": "M1", "segments": [{"t0": 0, "t1": 1, "kind": "wave", "symbols": []}],
      "clamped": 0}, "'kind' must be one of"),
    ({"source": "M1", "segments": [{"t0": 0, "t1": 9, "kind": "move", "symbols": []}],
      "clamped": 0}, "duration"),
    ({"source": "M1", "segments": [{"t0": 0.5, "t1": 1, "kind": "move", "symbols": []},
                                   {"t0": 0, "t1": 0.5, "kind": "hold", "symbols": []}],
      "clamped": 0}, "time order"),
    ({"source": "M1", "segments": [], "clamped": 0, "x": float("nan")}, "JSON"),
    ({"source": "M1", "segments": [], "clamped": 0, "x": [1.0, math.inf]}, "JSON"),
    ({"source": "M1", "segments": [], "clamped": 0, "x": {"y": -math.inf}}, "JSON"),
    ({"source": "M1", "segments": [], "clamped": 0, "x": ({"y": (math.nan,)},)}, "JSON"),
])
def test_clips_refuse_extras_that_break_the_contract(extras, message):
    with pytest.raises(ClipError, match=message):
        Clip("c", (_track(),), extras)


def test_clips_refuse_duplicate_tracks_and_the_emitter_unknown_joints_and_names():
    extras = {"source": "M1", "segments": [], "clamped": 0}
    with pytest.raises(ClipError, match="two rotation tracks"):
        Clip("c", (_track(), _track()), extras)
    with pytest.raises(ClipError, match="no joint"):
        emit_gltf(SKELETON, [Clip("c", (_track(joint="r_tail"),), extras)])
    with pytest.raises(ClipError, match="used twice"):
        emit_gltf(SKELETON, [Clip("c", (_track(),), extras)] * 2)
    with pytest.raises(ClipError, match="float32"):
        emit_gltf(SKELETON, [Clip("c", (_track(times_s=(0.0, 1.0, 1.0 + 1e-9),
                                               rotations_wxyz=(IDENTITY_WXYZ,) * 3),), extras)])


def test_clip_values_are_frozen_and_extras_deep_copied():
    segments = [{"t0": 0.0, "t1": 1.0, "kind": "move", "symbols": [0]}]
    clip = Clip("c", [_track(times_s=np.array([0.0, 1.0]))],
                {"source": "M1", "segments": segments, "clamped": np.int64(2)})
    segments[0]["kind"] = "hold"
    assert clip.extras["segments"][0]["kind"] == "move"
    assert clip.extras["clamped"] == 2 and type(clip.extras["clamped"]) is int
    assert clip.tracks[0].times_s == (0.0, 1.0) and isinstance(clip.tracks, tuple)
    with pytest.raises(TypeError):
        clip.extras["clamped"] = 5


# --- properties of the writer (Python only) --------------------------------------------------

unit_quaternions = st.tuples(*[st.floats(-1, 1)] * 4).filter(
    lambda q: sum(c * c for c in q) > 0.01).map(
    lambda q: tuple(c / math.sqrt(sum(v * v for v in q)) for c in q))


@settings(max_examples=40)
@given(st.lists(st.floats(0.01, 1.0), min_size=0, max_size=8),
       st.lists(unit_quaternions, min_size=9, max_size=9))
def test_rotations_read_back_as_written_in_one_hemisphere(steps, quats):
    times = np.concatenate([[0.0], np.cumsum(steps)])
    q_in = quats[:len(times)]
    clip = Clip("p", (Track("r_wrist", times, q_in),),
                {"source": "M1", "segments": [], "clamped": 0})
    document, blob = read_glb(write_glb(SKELETON, [clip]))
    (sampler,) = document["animations"][0]["samplers"]
    t_out = accessor(document, blob, sampler["input"])[:, 0]
    q_xyzw = accessor(document, blob, sampler["output"]).astype(float)
    assert np.allclose(t_out, times, atol=1e-6)
    assert document["accessors"][sampler["input"]]["max"] == [float(t_out[-1])]
    q_expected = np.array(q_in)[:, [1, 2, 3, 0]]
    same = np.abs(np.sum(q_xyzw * q_expected, axis=1))  # equal up to sign
    assert np.allclose(same, 1, atol=1e-6)
    assert np.all(np.sum(q_xyzw[1:] * q_xyzw[:-1], axis=1) >= 0)
    assert np.allclose(np.linalg.norm(q_xyzw, axis=1), 1, atol=1e-6)


@given(st.lists(st.floats(1e-3, 1.0), min_size=1, max_size=4))
def test_weights_sum_as_the_validator_requires(raw):
    weights = np.zeros((1, 4))
    weights[0, :len(raw)] = sorted(raw, reverse=True)
    weights /= weights.sum()
    exact = exact_weights(weights)[0]
    total = np.float32(0)
    for w in exact:
        total = np.float32(total + w)
    n = int((exact > 0).sum())
    assert abs(float(total) - 1) <= 0.0039216 * (((n + 1) >> 1) - 1)


def test_a_mesh_with_two_influences_passes_the_validator(tmp_path):
    rng = np.random.default_rng(5)
    count = len(MESH.positions)
    first = rng.uniform(0.5, 1.0, count)
    weights = np.column_stack([first, 1 - first, np.zeros((count, 2))])
    joints = MESH.joints.copy()
    joints[:, 1] = (joints[:, 0] + 1) % len(SKELETON)
    swap = joints[:, 1] == joints[:, 0]
    assert not swap.any()
    mesh = SkinnedMesh("blend", MESH.positions, MESH.indices, joints, weights,
                       normals=MESH.positions - MESH.positions.mean(axis=0))
    path = emit_gltf(SKELETON, CLIPS, mesh=mesh).save(tmp_path / "blend.glb")
    (report,) = validate(path)
    assert (report["numErrors"], report["numWarnings"]) == (0, 0), report["messages"]


def test_skinned_mesh_refuses_bad_weights():
    positions_ = np.zeros((3, 3))
    joints = np.zeros((3, 4), dtype=int)
    good = np.array([[1.0, 0, 0, 0]] * 3)
    with pytest.raises(ValueError, match="sum to 1"):
        SkinnedMesh("m", positions_, [0, 1, 2], joints, good * 0.5)
    with pytest.raises(ValueError, match="descending"):
        SkinnedMesh("m", positions_, [0, 1, 2], joints, good[:, ::-1])
    with pytest.raises(ValueError, match="zero-weight slot"):
        SkinnedMesh("m", positions_, [0, 1, 2], joints + np.array([0, 1, 0, 0]), good)
    with pytest.raises(ValueError, match="out of range"):
        SkinnedMesh("m", positions_, [0, 1, 3], joints, good)


def test_stick_figure_faces_point_outwards():
    p, tri = MESH.positions, MESH.indices.reshape(-1, 3)
    for bone in range(len(tri) // 8):
        faces = tri[bone * 8:(bone + 1) * 8]
        centre = p[faces].reshape(-1, 3).mean(axis=0)
        a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
        normals = np.cross(b - a, c - a)
        assert np.all(np.sum(normals * ((a + b + c) / 3 - centre), axis=1) > 0)


def test_buffer_builder_aligns_shares_views_and_deduplicates():
    builder = BufferBuilder()
    first = builder.add(np.array([1, 2, 3]), accessor_type="SCALAR",
                        component_type=UNSIGNED_BYTE, view="shared")
    second = builder.add(np.array([[0.5, 1.5]]), accessor_type="VEC2", view="shared",
                         bounds=True)
    again = builder.add(np.array([[0.5, 1.5]]), accessor_type="VEC2", view="shared",
                        bounds=True)
    own = builder.add(np.array([[0.0, 1.0, 2.0]]), accessor_type="VEC3", view=None,
                      target=34962, bounds=True)
    matrix = np.arange(16.0).reshape(1, 4, 4)
    mat = builder.add(matrix, accessor_type="MAT4", view="shared")
    assert again == second and len(builder) == 4
    accessors, views, blob = builder.build()
    assert [a["byteOffset"] for a in accessors] == [0, 4, 0, 12]
    assert [a["bufferView"] for a in accessors] == [0, 0, 1, 0]
    assert accessors[second]["min"] == [0.5, 1.5] and accessors[own]["max"] == [0.0, 1.0, 2.0]
    assert "min" not in accessors[first] and "target" not in views[0]
    assert views[1]["target"] == 34962
    assert all(v["byteOffset"] % 4 == 0 for v in views) and len(blob) % 4 == 0
    start = views[0]["byteOffset"] + accessors[mat]["byteOffset"]
    stored = np.frombuffer(blob, "<f4", 16, start).reshape(4, 4)
    assert np.array_equal(stored.T, matrix[0])  # column-major
    with pytest.raises(ValueError, match="shape"):
        builder.add(np.zeros((2, 3)), accessor_type="VEC4", view=None)
    with pytest.raises(ValueError, match="fit"):
        builder.add(np.array([300]), accessor_type="SCALAR", component_type=UNSIGNED_BYTE,
                    view=None)
    assert FLOAT == 5126


def test_missing_npm_tools_fail_rather_than_skip(tmp_path):
    with pytest.raises(pytest.fail.Exception, match="tools/test.sh"):
        node(tmp_path)
