"""The face through the target's ARKit blendshapes: :func:`plan_face` -> :class:`FaceTransfer`.

Our clips move the face with the thesis's facial (FDP) bones and the jaw; a foreign avatar has
no such bones but often has the 52 ARKit blendshapes (VRM, Ready Player Me, MakeHuman's face
units).  On our own avatar both exist on one mesh (``slcompile/avatars/man.glb``: the FDP skin
weights and the 52 ARKit targets of the same CC0 MakeHuman face), so the blendshape weights that
reproduce a face pose are found there: at every key time, the displacement of the face's
vertices that the clip's face bones cause (relative to the head, by linear blend skinning) is
matched, in least squares with every weight in 0..1, by a mix of the 52 targets' displacements
(projected coordinate descent, vectorised over the times).  Those weights drive the target
meshes' targets of the same names; the others keep their default weights.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from slcompile.avatars import load_avatar
from slcompile.conformance.gltfread import Animation, GltfFile

HEAD = "skullbase"
NOT_FACE = ("l_eyeball_joint", "r_eyeball_joint")  # the eyes turn by their own bones
SWEEPS = 60
MIN_SHARED = 10
"""A mesh needs this many of the 52 ARKit names to be driven."""


@dataclass(frozen=True, eq=False)
class FaceBasis:
    """Our avatar's face: the vertices moved by face bones (rest positions (V, 3)), their
    weights over those bones (V, B), the bones, and the ARKit targets' displacements there."""

    bones: tuple[str, ...]
    rest: np.ndarray
    weights: np.ndarray
    names: tuple[str, ...]
    deltas: np.ndarray    # (3V, 52)
    gram: np.ndarray      # (52, 52)
    rows: tuple[np.ndarray, ...]  # per bone, the vertices it weighs


@functools.cache
def face_basis() -> FaceBasis:
    avatar = load_avatar("man")
    skeleton = avatar.skeleton
    face = [j.name for j in skeleton if _under(skeleton, j.name) and j.name not in NOT_FACE]
    column = {name: i for i, name in enumerate(skeleton.names)}
    dense = np.zeros((len(avatar.mesh.positions), len(face)))
    for slot in range(4):
        for k, name in enumerate(face):
            hit = avatar.mesh.joints[:, slot] == column[name]
            dense[hit, k] += avatar.mesh.weights[hit, slot]
    moved = np.flatnonzero(dense.sum(axis=1) > 1e-6)
    names = tuple(m.name for m in avatar.morphs)
    deltas = np.zeros((len(moved), 3, len(names)))
    where = np.full(len(avatar.mesh.positions), -1)
    where[moved] = np.arange(len(moved))
    for k, morph in enumerate(avatar.morphs):
        rows = where[morph.indices]
        keep = rows >= 0
        deltas[rows[keep], :, k] = morph.deltas[keep]
    flat = deltas.reshape(-1, len(names))
    weights = dense[moved]
    rows = tuple(np.flatnonzero(weights[:, k] > 0) for k in range(len(face)))
    return FaceBasis(tuple(face), avatar.mesh.positions[moved], weights, names, flat,
                     flat.T @ flat, rows)


def _under(skeleton, name: str) -> bool:
    joint = skeleton[name]
    while joint.parent:
        if joint.parent == HEAD:
            return True
        joint = skeleton[joint.parent]
    return False


@dataclass(frozen=True, eq=False)
class FaceTransfer:
    """The target's mesh nodes to drive: node -> (its targets' names, default weights)."""

    basis: FaceBasis
    meshes: dict[int, tuple[tuple[str, ...], np.ndarray]]

    def describe(self) -> str:
        shared = sorted({n for names, _ in self.meshes.values() for n in names
                         if n in self.basis.names})
        return (f"the face is driven through {len(shared)} ARKit blendshapes of "
                f"{len(self.meshes)} mesh node(s) (fitted to our face bones' motion); the "
                "rig's jaw bone, if any, is left to jawOpen")

    def weights(self, source: GltfFile, animation: Animation, times: np.ndarray
                ) -> dict[int, np.ndarray]:
        """Per mesh node, its morph weights (T, M) at ``times``."""
        ours = fit_weights(self.basis, source, animation, times)   # (T, 52)
        column = {n: i for i, n in enumerate(self.basis.names)}
        out = {}
        for node, (names, defaults) in self.meshes.items():
            values = np.tile(defaults, (len(times), 1))
            for m, name in enumerate(names):
                if name in column:
                    values[:, m] = ours[:, column[name]]
            out[node] = values.astype(np.float32)
        return out


def plan_face(document: dict, blob: bytes, source: GltfFile) -> FaceTransfer | None:
    """The face transfer onto the target's meshes with ARKit targets (None when none has
    them, or the clips have no face bones)."""
    basis = face_basis()
    if not all(b in source.index for b in basis.bones):
        return None
    meshes = document.get("meshes", [])
    found = {}
    for i, node in enumerate(document.get("nodes", [])):
        if "mesh" not in node or node["mesh"] >= len(meshes):
            continue
        mesh = meshes[node["mesh"]]
        names = tuple((mesh.get("extras") or {}).get("targetNames") or ())
        count = len((mesh.get("primitives") or [{}])[0].get("targets") or [])
        if not count or len(names) != count:
            continue
        if len(set(names) & set(basis.names)) >= MIN_SHARED:
            defaults = np.array(mesh.get("weights") or [0.0] * count, dtype=np.float64)
            found[i] = (names, defaults)
    return FaceTransfer(basis, found) if found else None


def fit_weights(basis: FaceBasis, source: GltfFile, animation: Animation,
                times: np.ndarray) -> np.ndarray:
    """The ARKit weights (T, 52) in 0..1 whose displacement best matches the face bones'."""
    nodes = [source.index[b] for b in basis.bones] + [source.index[HEAD]]
    pose = source.pose(animation, times, nodes)
    rest = source.pose(Animation("rest", {}, ()), [0.0], nodes)
    head_r, head_p = pose.rotation(source.index[HEAD]), pose.position(source.index[HEAD])
    head_r0, head_p0 = rest.rotation(source.index[HEAD])[0], rest.position(source.index[HEAD])[0]
    displaced = np.zeros((len(times),) + basis.rest.shape)
    for k, bone in enumerate(basis.bones):
        node = source.index[bone]
        # the bone's motion relative to the head, taken back into the head's rest frame
        r = np.einsum("tji,tjk->tik", head_r, pose.rotation(node))
        p = np.einsum("tji,tj->ti", head_r, pose.position(node) - head_p)
        r = head_r0 @ r
        p = p @ head_r0.T + head_p0
        r0, p0 = rest.rotation(node)[0], rest.position(node)[0]
        rows = basis.rows[k]                          # the vertices this bone moves
        local = basis.rest[rows] - p0
        moved = np.einsum("tij,vj->tvi", r @ r0.T, local) + p[:, None, :]
        displaced[:, rows] += basis.weights[rows, k][None, :, None] * \
            (moved - basis.rest[rows][None])
    wanted = displaced.reshape(len(times), -1)
    target = wanted @ basis.deltas                    # (T, 52)
    gram = basis.gram
    w = np.zeros_like(target)
    diagonal = np.maximum(np.diag(gram), 1e-12)
    for _ in range(SWEEPS):
        for k in range(len(diagonal)):
            step = (target[:, k] - w @ gram[:, k]) / diagonal[k]
            w[:, k] = np.clip(w[:, k] + step, 0.0, 1.0)
    return w

