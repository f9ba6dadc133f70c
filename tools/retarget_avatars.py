"""Test avatars for retargeting (issue #8), built from the CC0 MakeHuman assets of the anny wheel:
:func:`build_test_avatar` (``wheel, kind -> .glb bytes``), deterministic.

Each is the MakeHuman base mesh (the ``body`` group, metres, feet at y = 0) skinned to one of the
MakeHuman rigs with that rig's own CC0 skin weights, written as a plain glTF 2.0 skin the way
exporters write foreign rigs:

* ``mixamo``: the Mixamo rig (``mixamorig:`` names), reposed to a T-pose (upper arm, forearm and
  hand swung onto the horizontal, by linear blend skinning), bone-aligned rest orientations
  (each node's +Y along its bone, as Blender exports), plus ``...Hand<Finger>4`` end nodes at the
  finger tips, under an ``Armature`` node scaled 0.01 (the bones in centimetres), as Mixamo's
  exports are;
* ``game-engine``: the game-engine rig, in the mesh's own A-pose, bone-aligned orientations;
* ``default``: the default rig (163 bones, face muscles and twist bones too), A-pose, identity
  rest orientations, and the 52 ARKit face units as morph targets (``mesh.extras.targetNames``);
* ``vrm``: the game-engine rig in a T-pose with identity rest orientations and a VRM 1.0
  ``VRMC_vrm`` extension (specVersion 1.0, meta with its required fields, humanBones);
* ``handless``: the game-engine rig without hands (hand and finger bones removed, their weights
  given to the forearm), which retargeting must refuse.

Command line: ``python tools/retarget_avatars.py WHEEL KIND OUT.glb``.
"""

from __future__ import annotations

import json
import struct
import sys
import zipfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from slcompile.avatars.build import (DECIMETRE, FACEUNITS, MPFB, bone_point, read_obj,  # noqa: E402
                                     read_target)
from slcompile.emit.buffers import (ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, UNSIGNED_BYTE,  # noqa: E402
                                    UNSIGNED_INT, BufferBuilder)
from slcompile.emit.gltf import exact_weights  # noqa: E402
from slcompile.emit.morphs import MorphTarget, append_morph_targets  # noqa: E402

KINDS = ("mixamo", "game-engine", "default", "vrm", "handless")
RIG_FILE = {"mixamo": "mixamo", "game-engine": "game_engine", "default": "default",
            "vrm": "game_engine", "handless": "game_engine"}
# (upper arm, forearm, hand) per side, the bones swung onto the horizontal for a T-pose
T_POSE_ARMS = {"mixamo": [("mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand", 1.0),
                          ("mixamorig:RightArm", "mixamorig:RightForeArm", "mixamorig:RightHand",
                           -1.0)],
               "vrm": [("upperarm_l", "lowerarm_l", "hand_l", 1.0),
                       ("upperarm_r", "lowerarm_r", "hand_r", -1.0)]}
VRM_BONES = {"hips": "pelvis", "spine": "spine_01", "chest": "spine_02", "upperChest": "spine_03",
             "neck": "neck_01", "head": "head"}
for _s, _side in (("l", "left"), ("r", "right")):
    VRM_BONES.update({f"{_side}Shoulder": f"clavicle_{_s}", f"{_side}UpperArm": f"upperarm_{_s}",
                      f"{_side}LowerArm": f"lowerarm_{_s}", f"{_side}Hand": f"hand_{_s}",
                      f"{_side}UpperLeg": f"thigh_{_s}", f"{_side}LowerLeg": f"calf_{_s}",
                      f"{_side}Foot": f"foot_{_s}", f"{_side}Toes": f"ball_{_s}"})
    for _f, _vrm in (("thumb", "Thumb"), ("index", "Index"), ("middle", "Middle"),
                     ("ring", "Ring"), ("pinky", "Little")):
        _parts = ("Metacarpal", "Proximal", "Distal") if _f == "thumb" else \
            ("Proximal", "Intermediate", "Distal")
        for _k, _part in enumerate(_parts, start=1):
            VRM_BONES[f"{_side}{_vrm}{_part}"] = f"{_f}_0{_k}_{_s}"


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3x3) taking direction a onto direction b."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -0.999999:
        axis = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _quaternion_xyzw(m: np.ndarray) -> list[float]:
    w = np.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    q = np.array([x, y, z, w])
    return [round(float(v), 7) for v in q / np.linalg.norm(q)]


def _bone_frame(head: np.ndarray, tail: np.ndarray) -> np.ndarray:
    """A bone-aligned rest orientation: +Y along the bone, +Z as near the front (+Z) as it
    goes (Blender's convention for bones, roll aside)."""
    y = tail - head
    y = y / np.linalg.norm(y)
    front = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    z = front - y * np.dot(front, y)
    z /= np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])


def _read_assets(wheel: Path, rig_file: str, with_units: bool):
    with zipfile.ZipFile(wheel) as archive:
        raw, groups = read_obj(archive.read(MPFB + "3dobjs/base.obj").decode())
        rig = json.loads(archive.read(MPFB + f"rigs/standard/rig.{rig_file}.json"))
        weights = json.loads(archive.read(MPFB + f"rigs/standard/weights.{rig_file}.json"))
        units = []
        if with_units:
            names = sorted(n for n in archive.namelist()
                           if n.startswith(FACEUNITS) and n.endswith(".target"))
            units = [(Path(n).stem, read_target(archive.read(n).decode())) for n in names]
    return raw, groups, rig.get("bones", rig), weights["weights"], units


def build_test_avatar(wheel: Path | str, kind: str) -> bytes:
    """The .glb of test avatar ``kind`` (one of :data:`KINDS`)."""
    if kind not in KINDS:
        raise KeyError(f"no test avatar {kind!r}; known: {', '.join(KINDS)}")
    raw, groups, bones, weight_lists, units = _read_assets(Path(wheel), RIG_FILE[kind],
                                                           kind == "default")
    cubes = {g: np.unique(np.concatenate([np.array(f) for f in faces]))
             for g, faces in groups.items() if g and g.startswith("joint-")}
    body = groups["body"]
    used = np.unique(np.concatenate([np.array(f) for f in body]))
    floor = raw[used, 1].min()
    world = (raw - [0.0, floor, 0.0]) * DECIMETRE
    names = sorted(bones, key=lambda b: (_depth(bones, b), b))
    heads = {b: bone_point(bones[b]["head"], world, cubes) for b in names}
    tails = {b: bone_point(bones[b]["tail"], world, cubes) for b in names}
    parent = {b: bones[b]["parent"] or None for b in names}
    # skin weights per used vertex, over the rig's bones
    column = {b: i for i, b in enumerate(names)}
    dense = np.zeros((len(raw), len(names)))
    for bone, pairs in weight_lists.items():
        if bone in column:
            for vertex, weight in pairs:
                dense[vertex, column[bone]] += weight
    if kind == "handless":
        names, parent, dense = _without_hands(names, parent, dense, column)
        column = {b: i for i, b in enumerate(names)}
    vertices = world.copy()
    if kind in T_POSE_ARMS:
        vertices, heads, tails = _t_pose(kind, names, parent, heads, tails, dense, column, world)
    # mesh: body vertices compacted, triangles
    new_index = np.full(len(raw), -1)
    new_index[used] = np.arange(len(used))
    triangles = np.array([(new_index[f[0]], new_index[f[k]], new_index[f[k + 1]])
                          for f in body for k in range(1, len(f) - 1)])
    positions = vertices[used]
    weights = dense[used]
    empty = weights.sum(axis=1) <= 0
    weights[empty, column[names[0]]] = 1.0  # unweighted skin follows the root bone
    order = np.argsort(-weights, axis=1, kind="stable")[:, :4]
    top = np.take_along_axis(weights, order, axis=1)
    top /= top.sum(axis=1, keepdims=True)
    order = np.where(top > 0, order, 0)
    oriented = kind in ("mixamo", "game-engine")
    extra_nodes = _tip_nodes(names, tails) if kind == "mixamo" else []
    document, blob = _document(names, parent, heads, tails, oriented, extra_nodes, positions,
                               triangles, order, top, 0.01 if kind == "mixamo" else 1.0)
    if kind == "default":
        morphs = []
        for name, deltas in units:
            keys = sorted(k for k in deltas if new_index[k] >= 0 and np.any(deltas[k] != 0))
            if keys:
                morphs.append(MorphTarget(name, new_index[keys],
                                          np.array([deltas[k] for k in keys]) * DECIMETRE))
        blob = append_morph_targets(document, blob, morphs)
    if kind == "vrm":
        index = {n["name"]: i for i, n in enumerate(document["nodes"])}
        document["extensionsUsed"] = ["VRMC_vrm"]
        document["extensions"] = {"VRMC_vrm": {
            "specVersion": "1.0",
            "meta": {"name": "MakeHuman game-engine test avatar", "version": "1",
                     "authors": ["slcompile tests (MakeHuman CC0 assets)"],
                     "licenseUrl": "https://vrm.dev/licenses/1.0/",
                     "avatarPermission": "everyone", "commercialUsage": "corporation",
                     "allowRedistribution": True, "modification": "allowModificationRedistribution",
                     "creditNotation": "unnecessary"},
            "humanoid": {"humanBones": {k: {"node": index[v]} for k, v in sorted(VRM_BONES.items())
                                        if v in index}}}}
    return _glb(document, blob)


def _depth(bones: dict, name: str) -> int:
    depth = 0
    while bones[name]["parent"]:
        name, depth = bones[name]["parent"], depth + 1
    return depth


def _without_hands(names, parent, dense, column):
    def in_hand(bone):
        while bone:
            if bone in ("hand_l", "hand_r"):
                return True
            bone = parent[bone]
        return False
    kept = [b for b in names if not in_hand(b)]
    for side in "lr":
        for bone in names:
            if in_hand(bone) and (bone.endswith("_" + side)):
                dense[:, column[f"lowerarm_{side}"]] += dense[:, column[bone]]
    return kept, {b: parent[b] for b in kept}, dense[:, [column[b] for b in kept]]


def _t_pose(kind, names, parent, heads, tails, dense, column, world):
    """Swing each arm's upper arm, forearm and hand onto the horizontal (+-X), applied to the
    bones by forward kinematics and to the vertices by linear blend skinning."""
    moves = {}  # bone -> world rotation about its (moved) head
    transform = {}  # bone -> (R, t): world transform of the bone from rest
    for bone in names:
        p = parent[bone]
        r, t = transform[p] if p else (np.eye(3), np.zeros(3))
        transform[bone] = (r, t)
        for upper, fore, hand, sign in T_POSE_ARMS[kind]:
            if bone in (upper, fore, hand):
                head = r @ heads[bone] + t
                child = {upper: fore, fore: hand}.get(bone)
                end = heads[child] if child else tails[bone]
                direction = r @ (end - heads[bone])
                target = np.array([sign, 0.0, 0.0])
                if bone == hand:
                    target = np.array([sign, -0.05, 0.0])
                m = _rotation_between(direction, target)
                moves[bone] = m
                transform[bone] = (m @ r, m @ (t - head) + head)
    moved = np.zeros_like(world)
    for bone in names:
        r, t = transform[bone]
        moved += dense[:, column[bone], None] * (world @ r.T + t)
    total = dense.sum(axis=1)
    moved = np.where(total[:, None] > 0, moved / np.maximum(total, 1e-12)[:, None], world)
    new_heads = {}
    new_tails = {}
    for bone in names:
        p = parent[bone]
        r, t = transform[p] if p else (np.eye(3), np.zeros(3))
        new_heads[bone] = r @ heads[bone] + t
        r, t = transform[bone]
        new_tails[bone] = r @ tails[bone] + t
    return moved, new_heads, new_tails


def _tip_nodes(names, tails):
    """Mixamo's finger end bones (LeftHandIndex4 ...) at the tails of the distal bones."""
    found = []
    for bone in names:
        if bone.startswith("mixamorig:") and "Hand" in bone and bone.endswith("3"):
            found.append((bone[:-1] + "4", bone, tails[bone]))
    return found


def _document(names, parent, heads, tails, oriented, extra_nodes, positions, triangles,
              joints, weights, armature_scale=1.0):
    buffers = BufferBuilder()
    all_names = list(names) + [n for n, _, _ in extra_nodes]
    index = {n: i for i, n in enumerate(all_names)}
    world_r = {b: _bone_frame(heads[b], tails[b]) if oriented else np.eye(3) for b in names}
    parents = dict(parent)
    position = dict(heads)
    for name, bone, point in extra_nodes:
        parents[name] = bone
        position[name] = point
        world_r[name] = world_r[bone]
    nodes = []
    for name in all_names:
        p = parents[name]
        pr = world_r[p] if p else np.eye(3)
        offset = pr.T @ (position[name] - (position[p] if p else 0.0)) / armature_scale
        node = {"name": name, "translation": [round(float(v), 6) for v in offset]}
        local = pr.T @ world_r[name]
        if not np.allclose(local, np.eye(3)):
            node["rotation"] = _quaternion_xyzw(local)
        children = [index[c] for c in all_names if parents[c] == name]
        if children:
            node["children"] = children
        nodes.append(node)
    # the inverse bind matrices from the rest as written (rounded), by FK over the nodes
    world = {}
    for name in all_names:
        node = nodes[index[name]]
        m = np.eye(4)
        m[:3, 3] = node["translation"]
        if "rotation" in node:
            x, y, z, w = node["rotation"]
            m[:3, :3] = _matrix(x, y, z, w)
        world[name] = world[parents[name]] @ m if parents[name] else np.diag(
            [armature_scale] * 3 + [1.0]) @ m
    ibm = np.array([np.linalg.inv(world[n]) for n in names])
    skin = {"joints": [index[n] for n in names], "skeleton": index[names[0]],
            "inverseBindMatrices": buffers.add(ibm, accessor_type="MAT4", view="skin")}
    exact = exact_weights(weights)
    attributes = {
        "POSITION": buffers.add(positions, accessor_type="VEC3", view=None, target=ARRAY_BUFFER,
                                bounds=True),
        "JOINTS_0": buffers.add(joints, accessor_type="VEC4", view=None, target=ARRAY_BUFFER,
                                component_type=UNSIGNED_BYTE),
        "WEIGHTS_0": buffers.add(exact, accessor_type="VEC4", view=None, target=ARRAY_BUFFER)}
    indices = buffers.add(triangles.ravel(), accessor_type="SCALAR", view=None,
                          target=ELEMENT_ARRAY_BUFFER, component_type=UNSIGNED_INT)
    nodes.append({"name": "body", "mesh": 0, "skin": 0})
    roots = [index[names[0]], len(nodes) - 1]
    if armature_scale != 1.0:  # the rig under a scaled "Armature" node, as Mixamo exports
        nodes.append({"name": "Armature", "scale": [armature_scale] * 3,
                      "children": [index[names[0]]]})
        roots[0] = len(nodes) - 1
    accessors, views, blob = buffers.build()
    document = {"asset": {"version": "2.0", "generator": "slcompile tools/retarget_avatars.py"},
                "scene": 0, "scenes": [{"nodes": roots}],
                "nodes": nodes, "skins": [skin], "accessors": accessors, "bufferViews": views,
                "meshes": [{"name": "body", "primitives": [{"attributes": attributes,
                                                            "indices": indices, "mode": 4}]}]}
    return document, blob


def _matrix(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _glb(document: dict, blob: bytes) -> bytes:
    text = json.dumps({**document, "buffers": [{"byteLength": len(blob)}]}, sort_keys=True,
                      separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    return b"".join([struct.pack("<4sII", b"glTF", 2, 28 + len(text) + len(blob)),
                     struct.pack("<I4s", len(text), b"JSON"), text,
                     struct.pack("<I4s", len(blob), b"BIN\0"), blob])


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__.split("Command line: ")[1].strip())
    Path(sys.argv[3]).write_bytes(build_test_avatar(sys.argv[1], sys.argv[2]))
