"""The skeleton of lexicon/skeleton: contract joints and parents, the thesis's facial bones
(Tables 4.6-4.8), tongue, fingertips, left/right symmetry, and the loader's error messages."""

import json
import math
import shutil

import pytest

from conftest import SHARED, shared_file
from slcompile.body import SkeletonDataError, load_skeleton, read_skeleton
from slcompile.resources import data_file

FINGERS = ("index", "middle", "ring", "pinky")

# the output contract's joints and their H-Anim parents (right side; the left mirrors it)
CONTRACT_PARENTS = {
    "HumanoidRoot": None, "sacroiliac": "HumanoidRoot", "vl5": "HumanoidRoot", "vl3": "vl5",
    "vl1": "vl3", "vt10": "vl1", "vt6": "vt10", "vt1": "vt6", "vc4": "vt1", "vc2": "vc4",
    "skullbase": "vc2", "temporomandibular": "skullbase", "r_eyeball_joint": "skullbase",
    "r_sternoclavicular": "vt1", "r_acromioclavicular": "r_sternoclavicular",
    "r_shoulder": "r_acromioclavicular", "r_elbow": "r_shoulder", "r_wrist": "r_elbow",
    "r_thumb1": "r_wrist", "r_thumb2": "r_thumb1", "r_thumb3": "r_thumb2",
    "r_thumb_tip": "r_thumb3",
    "r_hip": "sacroiliac", "r_knee": "r_hip", "r_ankle": "r_knee", "r_subtalar": "r_ankle",
    "r_midtarsal": "r_subtalar", "r_metatarsal": "r_midtarsal",
    "tongue1": "skullbase",
}
for _finger in FINGERS:
    CONTRACT_PARENTS[f"r_{_finger}0"] = "r_wrist"
    for _n in (1, 2, 3):
        CONTRACT_PARENTS[f"r_{_finger}{_n}"] = f"r_{_finger}{_n - 1}"
    CONTRACT_PARENTS[f"r_{_finger}_tip"] = f"r_{_finger}3"

# thesis Tables 4.6-4.8, names lower case with the typos mended (output contract)
TABLE_4_6 = ["chin_bottom", "l_chin_corner", "r_chin_corner", "l_jaw_corner", "r_jaw_corner",
             "lip_mid_inner_low", "l_lip_inner_corner", "r_lip_inner_corner",
             "l_lip_mid_inner_low", "r_lip_mid_inner_low", "lip_mid_outer_low",
             "l_lip_mid_outer_low", "r_lip_mid_outer_low", "l_cheek_center", "r_cheek_center"]
TABLE_4_7 = [
    "l_eyelid_inner_up1", "l_eyelid_inner_up2", "r_eyelid_inner_up1", "r_eyelid_inner_up2",
    "l_eyelid_inner_low", "r_eyelid_inner_low", "l_eyeball_joint", "r_eyeball_joint",
    "l_eye_outer_corner", "r_eye_inner_corner", "l_eyelid_outer_low", "r_eyelid_outer_low",
    "l_eye_inner_corner", "r_eye_outer_corner",
    "l_brow_inner_corner", "r_brow_inner_corner", "l_brow_mid_in", "l_brow_mid_out",
    "r_brow_mid_in", "r_brow_mid_out", "l_brow_outer_corner", "r_brow_outer_corner",
    "l_cheek_bone", "r_cheek_bone", "lip_mid_inner_up", "l_lip_mid_inner_up", "r_lip_mid_inner_up",
    "lip_mid_outer_up", "l_lip_outer_corner", "r_lip_outer_corner", "l_lip_mid_outer_up",
    "r_lip_mid_outer_up", "l_nostril", "r_nostril", "nose_tip", "r_nose_bottom_edge",
    "l_nose_bottom_edge", "r_nose_upper_edge", "l_nose_upper_edge", "nose_bump",
    "l_nose_lower_edge", "r_nose_lower_edge", "nose_edge_middle", "l_ear_top", "r_ear_top",
    "l_ear_back", "r_ear_back", "l_earlobe_bottom", "r_earlobe_bottom", "l_ear_lower_contact",
    "r_ear_lower_contact", "l_cheek_upper", "r_cheek_upper", "forehead_middle", "r_forehead",
    "l_forehead"]
TABLE_4_8 = ["r_side_skull", "l_side_skull", "r_cheek_upper", "l_cheek_upper"]
MENDED = {"l_eyelid_inner_up1": "Leyelid_inner_up1", "l_eyelid_inner_up2": "Lleyelid_inner_up2",
          "l_eyelid_inner_low": "Leyelid_inner_low", "l_eyeball_joint": "Leyeball_joint",
          "l_eye_outer_corner": "Leye_outer_corner", "l_eyelid_outer_low": "Leyelid_outer_low",
          "l_eye_inner_corner": "Leye_inner_corner", "l_ear_top": "L_ear_top"}


def mirror_name(name: str) -> str:
    twins = {"l_": "r_", "r_": "l_"}
    return twins[name[:2]] + name[2:] if name[:2] in twins else name


@pytest.fixture(scope="module")
def skeleton():
    return load_skeleton()


def test_loads_in_topological_order(skeleton):
    """159 joints from HumanoidRoot down, every parent before its children."""
    assert len(skeleton) == 159
    assert skeleton.root.name == "HumanoidRoot"
    position = {name: i for i, name in enumerate(skeleton.names)}
    for joint in skeleton:
        if joint.parent is not None:
            assert position[joint.parent] < position[joint.name], joint.name
    assert load_skeleton() is skeleton  # read once


@pytest.mark.parametrize("side", ["r_", "l_"])
@pytest.mark.parametrize("name", sorted(CONTRACT_PARENTS))
def test_contract_joint_and_parent(skeleton, name, side):
    name_here = name if not name.startswith("r_") else side + name[2:]
    parent = CONTRACT_PARENTS[name]
    if parent is not None and parent.startswith("r_"):
        parent = side + parent[2:]
    assert skeleton[name_here].parent == parent


def test_hanim_loa2_joints_keep_shared_parents_and_centres(skeleton):
    shared = json.loads(shared_file(SHARED / "data" / "hanim_loa2_joints.json").read_text())
    loa2 = [j for j in shared if j["loa"] == 2]
    assert len(loa2) == 71
    for entry in loa2 + [j for j in shared if j["name"] in
                         ("temporomandibular", "l_eyeball_joint", "r_eyeball_joint")]:
        joint = skeleton[entry["name"]]
        assert joint.parent == entry["parent"]
        kept = joint.center if joint.hanim_center is None else joint.hanim_center
        assert kept == pytest.approx(tuple(entry["center"]), abs=1e-9), joint.name
        assert joint.aliases.get("hanim2") == entry["hanim2"]


@pytest.mark.parametrize("name", TABLE_4_6)
def test_table_4_6_bones_are_children_of_temporomandibular(skeleton, name):
    assert skeleton[name].parent == "temporomandibular"
    assert skeleton[name].group == "face"


@pytest.mark.parametrize("name", sorted(set(TABLE_4_7 + TABLE_4_8)))
def test_tables_4_7_and_4_8_bones_are_children_of_skullbase(skeleton, name):
    assert skeleton[name].parent == "skullbase"
    assert skeleton[name].group == "face"


def test_the_face_has_exactly_the_tables_bones(skeleton):
    face = {j.name for j in skeleton if j.group == "face"}
    assert face == set(TABLE_4_6) | set(TABLE_4_7) | set(TABLE_4_8) | {"temporomandibular"}
    assert skeleton["temporomandibular"].parent == "skullbase"


def test_facial_names_are_mended_and_cite_fdp_points(skeleton):
    for name, spelled in MENDED.items():
        assert skeleton[name].thesis_name == spelled
    for joint in skeleton:
        assert joint.name == joint.name.lower() or joint.name == "HumanoidRoot"
    assert skeleton["nose_tip"].fdp == "9.3"
    assert skeleton["r_eye_inner_corner"].fdp == "3.8"
    assert skeleton["l_eye_inner_corner"].fdp == "3.11"
    assert all(skeleton[n].fdp for n in TABLE_4_6 + TABLE_4_7)


def test_tongue_is_a_chain_under_skullbase_from_root_to_tip(skeleton):
    chain = [skeleton[f"tongue{i}"] for i in range(1, 5)]
    assert [j.parent for j in chain] == ["skullbase", "tongue1", "tongue2", "tongue3"]
    zs = [j.center[2] for j in chain]
    assert zs == sorted(zs), "tongue1 is the root (back), tongue4 the tip (front)"
    steps = [math.dist(a.center, b.center) for a, b in zip(chain, chain[1:])]
    assert max(steps) - min(steps) < 1e-3, "placed uniformly"


@pytest.mark.parametrize("side", ["l_", "r_"])
@pytest.mark.parametrize("finger", ["thumb", *FINGERS])
def test_fingertip_end_sites(skeleton, side, finger):
    tip = skeleton[f"{side}{finger}_tip"]
    distal = skeleton[tip.parent]
    assert tip.is_end_site and skeleton.children(tip.name) == ()
    wrist = skeleton[f"{side}wrist"].center
    assert math.dist(tip.center, wrist) > math.dist(distal.center, wrist)


@pytest.mark.parametrize("side", ["l_", "r_"])
@pytest.mark.parametrize("finger", FINGERS)
def test_carpometacarpal_joints_moved_closer_to_the_wrist(skeleton, side, finger):
    """Thesis 4.3.2: index0..pinky0 sit nearer the wrist than in the H-Anim LoA 2 example."""
    cmc = skeleton[f"{side}{finger}0"]
    wrist = skeleton[f"{side}wrist"].center
    assert cmc.hanim_center is not None
    assert math.dist(cmc.center, wrist) < 0.5 * math.dist(cmc.hanim_center, wrist)
    knuckle = skeleton[f"{side}{finger}1"].center
    assert math.dist(cmc.center, wrist) == pytest.approx(0.25 * math.dist(knuckle, wrist),
                                                         abs=1e-4)


def test_left_and_right_mirror(skeleton):
    """Every l_ joint has an r_ twin: mirrored parent, centre (x negated), group and kind."""
    for joint in skeleton:
        twin = skeleton[mirror_name(joint.name)]
        assert twin.parent == (None if joint.parent is None else mirror_name(joint.parent))
        assert (twin.group, twin.kind) == (joint.group, joint.kind)
        if joint.name[:2] in ("l_", "r_"):
            x, y, z = joint.center
            assert twin.center == pytest.approx((-x, y, z), abs=1e-9), joint.name
            assert (x > 0) == joint.name.startswith("l_"), "+x is the avatar's left"
        elif joint.group in ("face", "tongue"):
            assert joint.center[0] == 0.0, joint.name


def test_face_layout_is_plausible(skeleton):
    """Estimated positions keep the face's order from top to bottom and front to back."""
    y = {j.name: j.center[1] for j in skeleton}
    z = {j.name: j.center[2] for j in skeleton}
    column = ["forehead_middle", "l_brow_mid_in", "l_eyeball_joint", "nose_tip",
              "nose_edge_middle", "lip_mid_outer_up", "lip_mid_inner_up", "lip_mid_inner_low",
              "lip_mid_outer_low", "chin_bottom"]
    assert [y[n] for n in column] == sorted((y[n] for n in column), reverse=True)
    assert z["nose_tip"] == max(z[j.name] for j in skeleton if j.group == "face")
    assert z["l_ear_back"] < z["skullbase"] < z["l_eyeball_joint"]
    head = skeleton["skullbase"].center
    for joint in skeleton:
        if joint.group in ("face", "tongue"):
            assert abs(joint.center[0]) < 0.09 and abs(joint.center[1] - head[1]) < 0.12


def test_offset_is_the_translation_from_the_parent(skeleton):
    elbow, shoulder = skeleton["r_elbow"].center, skeleton["r_shoulder"].center
    assert skeleton.offset("r_elbow") == pytest.approx(tuple(e - s for e, s in
                                                             zip(elbow, shoulder)))
    assert skeleton.offset("HumanoidRoot") == skeleton["HumanoidRoot"].center
    with pytest.raises(KeyError, match="no joint 'r_elbo'"):
        skeleton.offset("r_elbo")


def test_derived_values_are_worked_out_once_per_key_and_not_pickled(data_copy):
    import pickle

    import slcompile.pipeline  # noqa: F401  (registers how read-only mappings pickle)
    from slcompile.solve.arm import hand_axes

    skeleton = read_skeleton(*data_copy)
    calls = []
    first = skeleton.derived("key", lambda: calls.append(1) or [1.0])
    assert skeleton.derived("key", lambda: calls.append(1) or [2.0]) is first
    assert skeleton.derived("other", lambda: calls.append(1) or [3.0]) == [3.0]
    assert len(calls) == 2
    finger, palm = hand_axes(skeleton, "right")
    assert hand_axes(skeleton, "right")[0] is finger
    with pytest.raises(ValueError):
        finger[0] = 0.0  # shared, so read-only
    again = pickle.loads(pickle.dumps(skeleton))
    assert again == skeleton
    assert again.derived("key", lambda: [4.0]) == [4.0]
    # a skeleton read anew works its values out anew
    assert read_skeleton(*data_copy).derived("key", lambda: [5.0]) == [5.0]


def test_every_joint_cites_a_source(skeleton):
    assert all(j.source for j in skeleton)
    assert all("Table 4.6" in skeleton[n].source for n in TABLE_4_6)


# --- loader errors name the file and the entry -------------------------------------------------

@pytest.fixture()
def data_copy(tmp_path):
    joints, limits = tmp_path / "joints.json", tmp_path / "limits.json"
    shutil.copy(data_file("lexicon", "skeleton", "joints.json"), joints)
    shutil.copy(data_file("lexicon", "skeleton", "limits.json"), limits)
    return joints, limits


def edit(path, change):
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def joint_entry(data, name):
    return next(j for j in data["joints"] if j["name"] == name)


def limit_entry(data, name):
    return next(e for e in data["limits"] if e["joint"] == name)


def test_the_copied_data_loads(data_copy):
    assert len(read_skeleton(*data_copy)) == 159


@pytest.mark.parametrize("change,message", [
    (lambda d: joint_entry(d, "r_elbow").update(parent="r_shoulderx"),
     r"joints\[\d+\] 'r_elbow': parent 'r_shoulderx' is not a joint"),
    (lambda d: d["joints"].append(dict(joint_entry(d, "r_elbow"))),
     r"joints\[\d+\] 'r_elbow': name used twice"),
    (lambda d: joint_entry(d, "nose_tip").update(center=[0, 1.6]),
     r"'nose_tip': 'center' must be three finite numbers"),
    (lambda d: joint_entry(d, "nose_tip").pop("source"),
     r"'nose_tip': 'source' must cite"),
    (lambda d: joint_entry(d, "nose_tip").update(colour="red"),
     r"'nose_tip': unknown field\(s\) \['colour'\]"),
    (lambda d: joint_entry(d, "vl5").update(parent="vt1"),
     r"do not descend from HumanoidRoot"),
    (lambda d: joint_entry(d, "tongue2").update(parent="r_index_tip"),
     r"'tongue2': parent 'r_index_tip' is an end site"),
])
def test_joint_file_errors(data_copy, change, message):
    joints, limits = data_copy
    edit(joints, change)
    with pytest.raises(SkeletonDataError, match=r"joints\.json.*" + message):
        read_skeleton(joints, limits)


@pytest.mark.parametrize("change,message", [
    (lambda d: limit_entry(d, "l_elbow").update(y=[-84, 71]),
     r"'l_elbow': y \[-84.0, 71.0\] is not the mirror of 'r_elbow', which would be "
     r"\[-71.0, 84.0\]"),
    (lambda d: limit_entry(d, "r_wrist").update(z=[10, 73]),
     r"'r_wrist': z range \[10.0, 73.0\] must contain 0"),
    (lambda d: limit_entry(d, "r_wrist").update(order="zzx"),
     r"'r_wrist': 'order' must be a permutation"),
    (lambda d: limit_entry(d, "r_wrist").update(x=[-200, 33]),
     r"'r_wrist': x must be \[min, max\] degrees"),
    (lambda d: d["free"][0]["joints"].remove("l_knee"),
     r"joints without limits, 'locked' or 'free': \['l_knee'\]"),
    (lambda d: d["free"][0]["joints"].append("r_elbow"),
     r"'r_elbow' is already given in limits\[\d+\]"),
    (lambda d: d["locked"][0]["joints"].append("r_elbw"),
     r"locked\[0\]: 'r_elbw' is not a joint"),
])
def test_limit_file_errors(data_copy, change, message):
    joints, limits = data_copy
    edit(limits, change)
    with pytest.raises(SkeletonDataError, match=r"limits\.json.*" + message):
        read_skeleton(joints, limits)
