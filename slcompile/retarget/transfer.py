"""Moving our clips onto a foreign rig: rest-pose alignment (:func:`plan_transfer`) and the
world-delta transfer of each clip (:func:`transfer_clip`).

For every target bone ``b`` driven by our joint ``s`` (``rigs.RigMap``), with the target's rest
world rotation ``N_b`` and our rest world rotation ``R0_s`` (the identity for our files):

* **facing**: ``F``, the turn about +Y that puts the target's left arm on +X (VRM 0.x and some
  exports face -Z); everything below happens in that turned frame;
* **alignment**: ``A_b`` turns the target's rest limb bone onto ours: the bone's direction (its
  head to the head of the next driven bone down the chain, e.g. upper arm -> forearm) onto our
  direction between the same joints, with, for the forearm, hand and fingers, the
  across-the-palm direction (index to little knuckle) as the second axis, so that a T-pose or
  A-pose rig gets our arms-down, palms-in rest; bones at the end of a limb take their driven
  parent's ``A``; the trunk, neck, head and clavicles keep theirs (``A_b`` = identity);
* **world delta**: ``Q_b(t) = C(t) · R_s(t) · R0_s^-1 · A_b · N_b``, then the local rotation
  ``parent_world(t)^-1 · Q_b(t)`` (parents first; bones we do not drive keep their rest local
  rotation and follow their parent);
* **folding**: ``C(t)`` turns the bone's direction onto the direction our clip actually has
  between the two joints at time t, so joints the target lacks between them (vl3, vl1, vt6,
  vc2, the acromioclavicular, the metacarpals) add their turn to the bone above them;
* the root (HumanoidRoot's bone) also moves: our root's displacement, scaled by the ratio of
  the two rigs' arm lengths.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from slcompile.conformance.gltfread import Animation, GltfFile
from slcompile.retarget.rigs import FINGERS, RigMap

ROOT = "HumanoidRoot"
HEAD = "skullbase"
LIMBS = ("_shoulder", "_elbow", "_wrist", "_hip", "_knee", "_ankle", "_metatarsal",
         *(f"_{finger}" for finger in FINGERS))
"""The joints whose rest differs between rigs (T-pose, A-pose, arms down) and are aligned;
the trunk, neck, head and clavicles rest upright in every humanoid and are taken as they are
(their segments are short: aligning them to noisy directions would tilt the head)."""
REST = Animation(name="rest", extras={}, channels=())


@dataclass(frozen=True, eq=False)
class BonePlan:
    """How one target node is driven: by ``joint``, aligned by ``align`` (3x3), corrected
    toward ``child`` (our joint at the end of its segment) or not (None)."""

    node: int
    joint: str
    align: np.ndarray
    child: str | None


@dataclass(frozen=True, eq=False)
class TransferPlan:
    """Everything about the two rests that the clips do not change."""

    bones: tuple[BonePlan, ...]
    order: np.ndarray            # every target node, parents first
    parents: np.ndarray
    rest_local: np.ndarray       # (N, 3, 3) target local rest rotations
    rest_world_p: np.ndarray     # (N, 3) target rest world positions
    facing: np.ndarray           # F (3x3)
    source_rest_r: Mapping[str, np.ndarray]
    source_rest_p: Mapping[str, np.ndarray]
    scale: float                 # target arm length / ours
    root_node: int | None

    @property
    def source_joints(self) -> tuple[str, ...]:
        names = {b.joint for b in self.bones} | {b.child for b in self.bones if b.child}
        return tuple(sorted(names))


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotations (..., 3, 3) taking directions a onto b (..., 3)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    v = np.cross(a, b)
    c = np.einsum("...i,...i->...", a, b)
    vx = np.zeros(v.shape[:-1] + (3, 3))
    vx[..., 0, 1], vx[..., 0, 2], vx[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    vx[..., 1, 0], vx[..., 2, 0], vx[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    factor = 1.0 / np.maximum(1.0 + c, 1e-9)
    out = np.eye(3) + vx + np.einsum("...ij,...jk->...ik", vx, vx) * factor[..., None, None]
    opposite = c < -0.999999
    if np.any(opposite):  # half turns: about any axis normal to a
        axis = np.cross(a[opposite], [1.0, 0.0, 0.0])
        weak = np.linalg.norm(axis, axis=-1) < 1e-3
        axis[weak] = np.cross(a[opposite][weak], [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        out[opposite] = 2 * np.einsum("...i,...j->...ij", axis, axis) - np.eye(3)
    return out


def _frame(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray | None:
    d = primary / np.linalg.norm(primary)
    e = secondary - d * np.dot(secondary, d)
    if np.linalg.norm(e) < 0.3 * np.linalg.norm(secondary):
        return None  # the two directions are too close to fix a twist
    e /= np.linalg.norm(e)
    return np.column_stack([d, e, np.cross(d, e)])


def align(target_dir, source_dir, target_across=None, source_across=None) -> np.ndarray:
    """The rotation taking the target's direction onto ours; with the across directions, the
    one that also best matches them (twist about the direction)."""
    if target_across is not None and source_across is not None:
        ft, fs = _frame(target_dir, target_across), _frame(source_dir, source_across)
        if ft is not None and fs is not None:
            return fs @ ft.T
    return rotation_between(np.asarray(target_dir, float), np.asarray(source_dir, float))


def _world(gltf: GltfFile) -> tuple[np.ndarray, np.ndarray]:
    pose = gltf.pose(REST, [0.0])
    n = len(gltf.names)
    rotation = np.stack([pose.rotation(i)[0] for i in range(n)]) if n else np.zeros((0, 3, 3))
    position = np.stack([pose.position(i)[0] for i in range(n)]) if n else np.zeros((0, 3))
    return rotation, position


def _arm_length(position: Mapping[str, np.ndarray]) -> float:
    return float(np.mean([np.linalg.norm(position[f"{s}_elbow"] - position[f"{s}_shoulder"])
                          + np.linalg.norm(position[f"{s}_wrist"] - position[f"{s}_elbow"])
                          for s in "lr"]))


def _chain_child(node: int, joint: str, joint_of: Mapping[int, str],
                 children: Mapping[int, list[int]], source: GltfFile) -> str | None:
    """Our joint at the end of the bone's segment: the nearest driven node below it (the
    midline one where the chain forks at the spine, the middle finger's at the hand)."""
    found, stack = set(), list(children.get(node, ()))
    while stack:
        n = stack.pop()
        if n in joint_of and joint_of[n] != joint:
            found.add(joint_of[n])
        else:
            stack.extend(children.get(n, ()))
    below = {j for j in found if _descends(source, j, joint)
             and not _descends(source, j, HEAD)}  # the jaw and eyes end no segment
    if len(below) > 1:
        below = {j for j in below if not j.startswith(("l_", "r_"))} or \
                {j for j in below if "_middle" in j}
    return min(below) if len(below) == 1 else None


def _descends(source: GltfFile, joint: str, ancestor: str) -> bool:
    node = source.index.get(joint, -1)
    top = source.index[ancestor]
    while node >= 0:
        node = int(source.parents[node])
        if node == top:
            return True
    return False


def plan_transfer(source: GltfFile, target: GltfFile, rig: RigMap) -> TransferPlan:
    """The alignment of ``target``'s rest (a read avatar) with ``source``'s (our skeleton)."""
    s_rot, s_pos = _world(source)
    _, t_pos = _world(target)
    s_rest_r = {name: s_rot[i] for name, i in source.index.items()}
    s_rest_p = {name: s_pos[i] for name, i in source.index.items()}
    first = {joint: nodes[0] for joint, nodes in rig.nodes.items()}
    across_t = np.array(t_pos[first["l_shoulder"]] - t_pos[first["r_shoulder"]])
    across_t[1] = 0.0
    x, _, z = across_t / max(np.linalg.norm(across_t), 1e-12)
    facing = np.array([[x, 0.0, z], [0.0, 1.0, 0.0], [-z, 0.0, x]])  # the turn about +Y
    t_pos_f = t_pos @ facing.T
    joint_of = rig.joint_of()
    children: dict[int, list[int]] = {}
    for i, p in enumerate(target.parents):
        if p >= 0:
            children.setdefault(int(p), []).append(i)
    order = target.ancestors(range(len(target.names)))
    plans: dict[int, BonePlan] = {}

    def across(positions, node_of, side):
        try:
            return positions[node_of(f"{side}_index1")] - positions[node_of(f"{side}_pinky1")]
        except KeyError:
            return None

    for node in order:
        node = int(node)
        if node not in joint_of:
            continue
        joint = joint_of[node]
        child = _chain_child(node, joint, joint_of, children, source)
        side = joint[0] if joint.startswith(("l_", "r_")) else None
        # hands and fingers, and the forearm (so that the palm's twist is the forearm's, not
        # a wrench at the wrist), are aligned by the palm's across direction too
        in_hand = side is not None and (joint.endswith(("_elbow", "_wrist"))
                                        or any(f in joint for f in FINGERS))
        if side is None or not any(part in joint for part in LIMBS):
            matrix = np.eye(3)  # trunk, neck, head, clavicles: upright in every rest pose
        elif child is not None:
            target_dir = t_pos_f[first[child]] - t_pos_f[node]
            source_dir = s_rest_p[child] - s_rest_p[joint]
            ta = across(t_pos_f, lambda j: first[j], side) if in_hand else None
            sa = across(s_rest_p, lambda j: j, side) if in_hand else None
            matrix = align(target_dir, source_dir, ta, sa)
        else:  # the end of a limb: as the driven bone above it
            up = int(target.parents[node])
            while up >= 0 and up not in plans:
                up = int(target.parents[up])
            matrix = plans[up].align if up >= 0 else np.eye(3)
        plans[node] = BonePlan(node, joint, matrix, child)
    target_named = {joint: t_pos_f[nodes[0]] for joint, nodes in rig.nodes.items()}
    rest_local = np.stack([_matrix(q) for q in target.rest_rotation]) if len(target.names) \
        else np.zeros((0, 3, 3))
    return TransferPlan(
        bones=tuple(plans[int(n)] for n in order if int(n) in plans), order=order,
        parents=target.parents, rest_local=rest_local, rest_world_p=t_pos,
        facing=facing, source_rest_r=s_rest_r, source_rest_p=s_rest_p,
        scale=_arm_length(target_named) / _arm_length(s_rest_p),
        root_node=first.get(ROOT))


def transfer_clip(plan: TransferPlan, source: GltfFile, animation: Animation,
                  times: np.ndarray) -> tuple[dict[int, np.ndarray], np.ndarray | None]:
    """The clip on the target at ``times``: local rotations (T, 3, 3) per driven node, and the
    root node's local translations (T, 3) (None without a driven root)."""
    wanted = [source.index[j] for j in plan.source_joints if j in source.index]
    pose = source.pose(animation, times, wanted)
    count = len(times)
    world: dict[int, np.ndarray] = {}
    local: dict[int, np.ndarray] = {}
    bones = {b.node: b for b in plan.bones}
    back = plan.facing.T
    for node in plan.order:
        node = int(node)
        parent = int(plan.parents[node])
        parent_world = world[parent] if parent >= 0 else np.broadcast_to(np.eye(3), (count, 3, 3))
        bone = bones.get(node)
        if bone is None:
            world[node] = parent_world @ plan.rest_local[node]
            continue
        s = source.index[bone.joint]
        delta = pose.rotation(s) @ plan.source_rest_r[bone.joint].T
        target_rest_f = plan.facing @ _rest_world(plan, node)
        q = delta @ (bone.align @ target_rest_f)
        if bone.child is not None:
            c = source.index[bone.child]
            now = pose.position(c) - pose.position(s)
            rest_dir = plan.source_rest_p[bone.child] - plan.source_rest_p[bone.joint]
            q = rotation_between(delta @ rest_dir, now) @ q
        world[node] = back @ q
        local[node] = np.swapaxes(parent_world, -1, -2) @ world[node]
    root = None
    if plan.root_node is not None and ROOT in source.index:
        r = source.index[ROOT]
        moved = (pose.position(r) - plan.source_rest_p[ROOT]) * plan.scale
        position = plan.rest_world_p[plan.root_node] + moved @ back.T
        parent = int(plan.parents[plan.root_node])
        if parent >= 0:
            offset = position - plan.rest_world_p[parent]
            root = np.einsum("tji,tj->ti", world[parent], offset)
        else:
            root = position
    return local, root


def _rest_world(plan: TransferPlan, node: int) -> np.ndarray:
    matrix = np.eye(3)
    while node >= 0:
        matrix = plan.rest_local[node] @ matrix
        node = int(plan.parents[node])
    return matrix


def _matrix(q_xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = q_xyzw / np.linalg.norm(q_xyzw)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quaternions_xyzw(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (T, 4) (x, y, z, w) of rotation matrices (T, 3, 3), each in the
    hemisphere of the one before (the same rotations, no flips for the viewer to slerp)."""
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    q = np.empty((len(m), 4))
    diag = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    case = np.where(trace > diag.max(axis=1), 3, diag.argmax(axis=1))
    for k in range(4):
        sel = case == k
        if not np.any(sel):
            continue
        r = m[sel]
        if k == 3:
            s = np.sqrt(np.maximum(1.0 + trace[sel], 1e-12)) * 2
            q[sel] = np.stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                               (r[:, 1, 0] - r[:, 0, 1]) / s, s / 4], axis=1)
            continue
        i, j, l = k, (k + 1) % 3, (k + 2) % 3
        s = np.sqrt(np.maximum(1.0 + r[:, i, i] - r[:, j, j] - r[:, l, l], 1e-12)) * 2
        part = np.empty((len(r), 4))
        part[:, i] = s / 4
        part[:, j] = (r[:, j, i] + r[:, i, j]) / s
        part[:, l] = (r[:, l, i] + r[:, i, l]) / s
        part[:, 3] = (r[:, l, j] - r[:, j, l]) / s
        q[sel] = part
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1  # a canonical first key
    flips = np.concatenate([[False], np.sum(q[1:] * q[:-1], axis=1) < 0])
    return q * np.where(np.logical_xor.accumulate(flips), -1.0, 1.0)[:, None]
