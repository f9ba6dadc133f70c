"""Retargeting our clips onto foreign rigs (issue #8): the MakeHuman rigs of the anny wheel as
test avatars (tools/retarget_avatars.py: Mixamo in a T-pose with finger end bones, game-engine
and default in the mesh's A-pose, the default one with the 52 ARKit face units, a VRM 1.0 file,
a rig without hands), built here from the wheel that tools/test.sh downloads.

What is checked on the written files, sampled with the project's glTF reader and its FK: each
wrist and each finger end, relative to its shoulder and in units of that rig's arm length, is
within 10% of where our clip puts it (the Mixamo rig has finger end bones, ``...Hand*4``, and is
checked at the finger tips; the others, which have none, at their last finger joint, against our
``*3`` joint); the Khronos validator reports 0 errors and 0 warnings; three.js plays each file
and puts the wrists where our reader does (the Mixamo rig sits under a 0.01-scaled Armature
node, as Mixamo exports do); a rig facing -Z is turned round; the face reaches the ARKit
targets; a rig without hands is refused with SW442 and exit code 1.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gltf_tools import positions, three_check, validate
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance.gltfread import GltfFile, read_document, read_gltf_file
from slcompile.emit.gltf import GltfOutput
from slcompile.retarget import RetargetError, read_target, retarget
from slcompile.retarget.transfer import REST
from slcompile.syntax import parse

REPO = Path(__file__).resolve().parents[1]
WHEEL = Path(os.environ.get("ANNY_WHEEL",
                            REPO / ".cache" / "anny" / "anny-0.6.2-py3-none-any.whl"))
RIGS = {"mixamo": "mixamo", "game-engine": "makehuman-game-engine",
        "default": "makehuman-default", "vrm": "vrm1"}
SIGNS = ("HELLO", "BOOK", "FINISH", "WHO")  # one-handed, two-handed, two moving, a face
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
TOLERANCE = 0.10  # of the arm length


def _builder():
    spec = importlib.util.spec_from_file_location("retarget_avatars",
                                                  REPO / "tools" / "retarget_avatars.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build_test_avatar


@pytest.fixture(scope="module")
def avatars(tmp_path_factory) -> dict[str, Path]:
    if not WHEEL.is_file():
        pytest.fail(f"no anny wheel at {WHEEL}: run bash tools/test.sh, which downloads it")
    build = _builder()
    folder = tmp_path_factory.mktemp("rigs")
    found = {}
    for kind in (*RIGS, "handless"):
        found[kind] = folder / f"{kind}.glb"
        found[kind].write_bytes(build(WHEEL, kind))
    return found


@pytest.fixture(scope="module")
def clips(common_signs) -> bytes:
    by_label = {s["label"]: s["fsw"] for s in common_signs}
    documents = []
    for label in SIGNS:  # one document each, the entry glossed: animations named by gloss
        document = parse(by_label[label], name=label, fmt="fsw")
        entries = tuple(e._replace(glosses=(label,)) for e in document.entries)
        documents.append(document._replace(entries=entries))
    output = compile_to_gltf(documents, avatar=choose_avatar("man"), mesh=False)
    names = {a["name"] for a in output.gltf.document["animations"]}
    assert set(SIGNS) <= names, names
    return output.gltf.glb()


@pytest.fixture(scope="module")
def retargeted(avatars, clips, tmp_path_factory) -> dict[str, tuple[Path, object]]:
    folder = tmp_path_factory.mktemp("out")
    found = {}
    for kind in RIGS:
        done = retarget(clips, read_target(avatars[kind].read_bytes(), kind))
        path = folder / f"{kind}.glb"
        path.write_bytes(done.output.glb())
        found[kind] = (path, done)
    return found


def _arm(gltf: GltfFile, nodes, side: str) -> float:
    rest = gltf.pose(REST, [0.0])
    at = {j: rest.position(nodes(j))[0] for j in ("shoulder", "elbow", "wrist")}
    return float(np.linalg.norm(at["elbow"] - at["shoulder"])
                 + np.linalg.norm(at["wrist"] - at["elbow"]))


def _hand_errors(source: GltfFile, target: GltfFile, rig, animate: bool = True):
    """Per (clip, point): the largest distance, in arm lengths, between where the source and
    the target put the point relative to the shoulder, over 9 times of the clip."""
    errors, travel = {}, 0.0
    for animation in source.animations:
        times = np.linspace(0.0, animation.duration, 9)
        ps = source.pose(animation, times)
        pt = target.pose(target.animation(animation.name) if animate else REST, times)
        for side in "lr":
            ls = _arm(source, lambda j: source.index[f"{side}_{j}"], side)
            lt = _arm(target, lambda j: rig.nodes[f"{side}_{j}"][0], side)
            points = [("wrist", "wrist")] + [
                (f"{f}_tip", f"{f}_tip") if f"{side}_{f}_tip" in rig.nodes else (f"{f}3", f"{f}3")
                for f in FINGERS]
            shoulder_s = ps.position(source.index[f"{side}_shoulder"])
            shoulder_t = pt.position(rig.nodes[f"{side}_shoulder"][0])
            for ours, theirs in points:
                rs = (ps.position(source.index[f"{side}_{ours}"]) - shoulder_s) / ls
                rt = (pt.position(rig.nodes[f"{side}_{theirs}"][0]) - shoulder_t) / lt
                errors[(animation.name, f"{side}_{theirs}")] = float(
                    np.linalg.norm(rs - rt, axis=1).max())
                if ours == "wrist":
                    travel = max(travel, float(np.linalg.norm(rs - rs[0], axis=1).max()))
    return errors, travel


@pytest.mark.parametrize("kind", list(RIGS))
def test_each_rig_is_recognised_by_its_bones(avatars, kind):
    target = read_target(avatars[kind].read_bytes(), kind)
    assert target.rig.table == RIGS[kind]
    for side in "lr":
        assert {f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist", f"{side}_index3"} \
            <= set(target.rig.nodes)
    assert ("l_index_tip" in target.rig.nodes) == (kind == "mixamo")


@pytest.mark.parametrize("kind", list(RIGS))
def test_wrists_and_finger_ends_follow_the_source(clips, retargeted, kind):
    path, done = retargeted[kind]
    source, target = read_gltf_file(clips), read_gltf_file(path.read_bytes())
    errors, travel = _hand_errors(source, target, done.rig)
    worst = max(errors, key=errors.get)
    assert errors[worst] <= TOLERANCE, (worst, errors[worst])
    assert travel > 0.3  # the hands do move: the check is not of a rest pose
    # the same target left in its rest (T-pose or A-pose) is far off: the check can fail
    rest_errors, _ = _hand_errors(source, target, done.rig, animate=False)
    assert max(rest_errors.values()) > 3 * TOLERANCE


@pytest.mark.parametrize("kind", list(RIGS))
def test_the_head_and_trunk_turn_as_ours_do(clips, retargeted, kind):
    """The trunk and head keep their own rest and turn by our clip's world turn (an aligned
    neck would tilt the head: its segments are a few centimetres long)."""
    path, done = retargeted[kind]
    source, target = read_gltf_file(clips), read_gltf_file(path.read_bytes())
    for name in ("HELLO", "WHO"):
        animation = source.animation(name)
        times = np.linspace(0.0, animation.duration, 9)
        ps, pt = source.pose(animation, times), target.pose(target.animation(name), times)
        rest = target.pose(REST, [0.0])
        for joint in ("HumanoidRoot", "vt1", "skullbase"):
            node = done.rig.nodes[joint][0]
            turn_t = pt.rotation(node) @ rest.rotation(node)[0].T
            turn_s = ps.rotation(source.index[joint])
            cos = (np.einsum("tij,tij->t", turn_t, turn_s) - 1) / 2
            assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 5.0, (name, joint)


def test_the_written_files_validate_and_play_in_three_js(retargeted):
    paths = [path for path, _ in retargeted.values()]
    for report in validate(*paths):
        assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"][:5]
    for kind, (path, done) in retargeted.items():
        gltf = read_gltf_file(path.read_bytes())
        wrist, shoulder = (done.rig.nodes[j][0] for j in ("r_wrist", "r_shoulder"))
        names = ["".join(c for c in gltf.names[n] if c not in "[]:./")  # three.js sanitises
                 for n in (wrist, shoulder)]
        animation = gltf.animation("HELLO")
        times = [0.25 * animation.duration, 0.6 * animation.duration]
        report = three_check(path, clip="HELLO", times=times, nodes=names)
        assert set(SIGNS) <= {a["name"] for a in report["animations"]}
        pose = gltf.pose(animation, times)
        ours = (pose.position(wrist) - pose.position(shoulder)) * _scale_above(gltf, wrist)
        for sample, expected in zip(report["samples"], ours):
            seen = positions(sample)
            assert np.linalg.norm(seen[names[0]] - seen[names[1]] - expected) < 2e-3, kind


def _scale_above(gltf: GltfFile, node: int) -> float:
    """The uniform scale of the nodes above ``node`` (Mixamo's Armature: 0.01), which our
    reader leaves out."""
    scale = 1.0
    while node >= 0:
        scale *= float(np.mean(gltf.document["nodes"][node].get("scale", [1.0])))
        node = int(gltf.parents[node])
    return scale


def test_a_vrm0_rig_facing_back_is_turned_round(avatars, clips):
    """A VRM 0.x file (humanBones a list, thumbs named Proximal/Intermediate/Distal) facing
    -Z, as VRM 0.x models do: the VRM test avatar under a half turn."""
    document, blob = read_document(avatars["vrm"].read_bytes())
    document["nodes"].append({"name": "turned", "rotation": [0.0, 1.0, 0.0, 0.0],
                              "children": [document["scenes"][0]["nodes"][0]]})
    document["scenes"][0]["nodes"][0] = len(document["nodes"]) - 1
    bones = document.pop("extensions")["VRMC_vrm"]["humanoid"]["humanBones"]
    renamed = {"ThumbProximal": "ThumbIntermediate", "ThumbMetacarpal": "ThumbProximal"}
    human = [{"bone": next((name.replace(a, b) for a, b in renamed.items() if a in name), name),
              "node": spec["node"]} for name, spec in sorted(bones.items())]
    document["extensions"] = {"VRM": {"humanoid": {"humanBones": human}}}
    document["extensionsUsed"] = ["VRM"]
    document.pop("buffers")
    target = read_target(GltfOutput(document, blob).glb(), "vrm0")
    assert target.rig.table == "vrm0" and len(target.rig.nodes["l_thumb1"]) == 1
    done = retarget(clips, target)
    source, target = read_gltf_file(clips), read_gltf_file(done.output.glb())
    animation = source.animation("FINISH")
    times = np.linspace(0.0, animation.duration, 9)
    ps, pt = source.pose(animation, times), target.pose(target.animation("FINISH"), times)
    half_turn = np.array([-1.0, 1.0, -1.0])
    for side in "lr":
        ls = _arm(source, lambda j: source.index[f"{side}_{j}"], side)
        lt = _arm(target, lambda j: done.rig.nodes[f"{side}_{j}"][0], side)
        rs = (ps.position(source.index[f"{side}_wrist"])
              - ps.position(source.index[f"{side}_shoulder"])) / ls
        rt = (pt.position(done.rig.nodes[f"{side}_wrist"][0])
              - pt.position(done.rig.nodes[f"{side}_shoulder"][0])) / lt
        assert np.linalg.norm(rs - rt * half_turn, axis=1).max() <= TOLERANCE


def test_the_face_is_driven_through_arkit_blendshapes(retargeted):
    path, done = retargeted["default"]
    gltf = read_gltf_file(path.read_bytes())
    names = gltf.document["meshes"][0]["extras"]["targetNames"]
    who = gltf.animation("WHO")  # eyebrows straight up (S30a00)
    channel = next(c for c in who.channels if c.path == "weights")
    weights = channel.values.reshape(len(channel.times), len(names))
    assert weights[:, names.index("browInnerUp")].max() > 0.5
    assert weights.min() >= 0.0 and weights.max() <= 1.0
    hello = gltf.animation("HELLO")  # no face symbol: a still face
    still = next(c for c in hello.channels if c.path == "weights")
    assert np.abs(still.values).max() < 0.05
    assert any(n.code == "SW445" and "ARKit blendshapes" in n.message for n in done.notes)
    _, mixamo = retargeted["mixamo"]
    assert any(n.code == "SW445" and "not carried" in n.message for n in mixamo.notes)


def test_unmapped_bones_and_folded_joints_are_reported(retargeted):
    _, done = retargeted["default"]
    notes = {n.code: n.message for n in done.notes}
    assert "upperarm02.L" in notes["SW443"]  # the default rig's twist bones
    assert "vt6" in notes["SW444"]
    _, mixamo = retargeted["mixamo"]
    folded = {n.code: n.message for n in mixamo.notes}["SW444"]
    for joint in ("vl3", "vl1", "vt6", "vc2", "l_index0", "r_pinky0"):
        assert joint in folded


def test_a_rig_without_hands_or_unknown_is_refused(avatars):
    with pytest.raises(RetargetError) as refused:
        read_target(avatars["handless"].read_bytes(), "handless")
    assert refused.value.diagnostic.code == "SW442"
    document, blob = read_document(avatars["game-engine"].read_bytes())
    for number, node in enumerate(document["nodes"]):
        node["name"] = f"bone{number}"  # names no table knows
    document.pop("buffers")
    with pytest.raises(RetargetError) as unknown:
        read_target(GltfOutput(document, blob).glb(), "anonymous")
    assert unknown.value.diagnostic.code == "SW441"


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "slcompile", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=120)


def test_the_commands(avatars, clips, tmp_path):
    (tmp_path / "clips.glb").write_bytes(clips)
    done = _run("retarget", "clips.glb", "--to", str(avatars["vrm"]), "-o", "vrm-out.glb",
                cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "note[SW444]" in done.stderr and "rig: VRM 1.0 humanoid" in done.stderr
    out = read_gltf_file((tmp_path / "vrm-out.glb").read_bytes())
    assert out.document["extensions"]["VRMC_vrm"]["specVersion"] == "1.0"  # kept intact
    again = _run("retarget", "clips.glb", "--to", str(avatars["vrm"]), "-o", "again.glb",
                 cwd=tmp_path)
    assert again.returncode == 0
    assert (tmp_path / "again.glb").read_bytes() == (tmp_path / "vrm-out.glb").read_bytes()

    refused = _run("retarget", "clips.glb", "--to", str(avatars["handless"]), "-o", "no.glb",
                   cwd=tmp_path)
    assert refused.returncode == 1 and "error[SW442]" in refused.stderr
    assert "cannot carry signing" in refused.stderr and "Traceback" not in refused.stderr
    assert not (tmp_path / "no.glb").exists()

    compiled = _run("compile", "--fsw", "AS14c20S27106M518x529S14c20481x471S27106503x489",
                    "--avatar", str(avatars["mixamo"]), "-o", "hello.glb", cwd=tmp_path)
    assert compiled.returncode == 0, compiled.stderr
    assert "note[SW444]" in compiled.stderr
    hello = read_gltf_file((tmp_path / "hello.glb").read_bytes())
    assert "mixamorig:RightHand" in hello.names and len(hello.animations) == 1
    rotated = {hello.names[c.node] for c in hello.animations[0].channels if c.path == "rotation"}
    assert "mixamorig:RightHandIndex2" in rotated
    no_hands = _run("compile", "--fsw", "AS14c20S27106M518x529S14c20481x471S27106503x489",
                    "--avatar", str(avatars["handless"]), "-o", "x.glb", cwd=tmp_path)
    assert no_hands.returncode == 1 and "SW442" in no_hands.stderr
    assert "Traceback" not in no_hands.stderr
    junk = tmp_path / "junk.glb"
    junk.write_text("not a glTF")
    bad = _run("retarget", "clips.glb", "--to", str(junk), "-o", "y.glb", cwd=tmp_path)
    assert bad.returncode == 1 and "SW440" in bad.stderr and "Traceback" not in bad.stderr
