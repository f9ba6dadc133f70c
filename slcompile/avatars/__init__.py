"""Prebuilt avatars shipped as package data: :func:`load_avatar`.

``man.glb``, ``bigman.glb``, ``woman.glb`` and ``boy.glb`` are the four bodies of the thesis
(5.1.1; the default is "Man"), with norm hands and no subdivision, built by
:func:`slcompile.avatars.build.build_avatar` (front end ``tools/build_avatar.py``) from the CC0
MakeHuman assets of the anny 0.6.2 wheel (presets: ``lexicon/avatars/presets.tsv``; mapping:
``lexicon/avatars/makehuman-map.tsv``).  Each holds our skeleton fitted to the mesh (every joint
at rest with the identity rotation, as the output contract says), one skinned mesh (body, eyes,
teeth, tongue) in that rest pose, and the 52 ARKit face units as sparse morph targets.
:func:`load_avatar` reads it back into the emitter's types, so that compiled signs are written on
the avatar with :meth:`Avatar.emit`.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from slcompile.body.skeleton import Skeleton, load_skeleton
from slcompile.conformance.gltfread import accessor, read_glb  # one glTF reader
from slcompile.emit.gltf import GltfOutput, emit_gltf
from slcompile.emit.mesh import SkinnedMesh
from slcompile.emit.morphs import MorphTarget
from slcompile.ir.pose import Clip

_HERE = Path(__file__).resolve().parent
AVATARS = {name: _HERE / f"{name}.glb" for name in ("man", "bigman", "woman", "boy")}
"""The prebuilt presets (thesis 5.1.1; ``lexicon/avatars/presets.tsv``), norm hands, level 0."""


@dataclass(frozen=True, eq=False)
class Avatar:
    """A body: its fitted skeleton, its skinned mesh and its face morph targets."""

    name: str
    skeleton: Skeleton
    mesh: SkinnedMesh
    morphs: tuple[MorphTarget, ...]
    memo: dict = field(default_factory=dict, repr=False, compare=False)
    """What later stages work out once per body and keep with it (the compiler's body model
    with its hand poses): not part of the avatar's data."""

    def emit(self, clips: Iterable[Clip] = ()) -> GltfOutput:
        """The glTF of ``clips`` played on this avatar."""
        return emit_gltf(self.skeleton, clips, mesh=self.mesh, morphs=self.morphs)


@functools.cache
def load_avatar(name: str = "man") -> Avatar:
    """The packaged avatar ``name`` (KeyError naming the known ones otherwise)."""
    key = name.lower()
    if key not in AVATARS:
        raise KeyError(f"no avatar {name!r}; known: {sorted(AVATARS)}")
    return read_avatar(AVATARS[key], name=key)


def read_avatar(path: Path, *, name: str) -> Avatar:
    """Read a .glb written by :func:`slcompile.avatars.build.build_avatar`."""
    document, blob = read_glb(path.read_bytes())
    default = load_skeleton()
    nodes = {node["name"]: node for node in document["nodes"]}
    centres: dict[str, np.ndarray] = {}
    for joint in default:  # topological: parents first
        offset = np.array(nodes[joint.name].get("translation", [0.0, 0.0, 0.0]))
        centres[joint.name] = offset + (centres[joint.parent] if joint.parent else 0.0)
    skeleton = Skeleton(
        joints=tuple(dataclasses.replace(j, center=tuple(float(c) for c in centres[j.name]))
                     for j in default),
        limits=default.limits, free=default.free, frames=default.frames)
    gmesh = document["meshes"][0]
    primitive = gmesh["primitives"][0]
    attributes = primitive["attributes"]

    def get(index):
        return accessor(document, blob, index)
    mesh = SkinnedMesh(name=gmesh["name"], positions=get(attributes["POSITION"]),
                       indices=get(primitive["indices"]).ravel(),
                       joints=get(attributes["JOINTS_0"]), weights=get(attributes["WEIGHTS_0"]),
                       normals=get(attributes["NORMAL"]) if "NORMAL" in attributes else None)
    morphs = []
    for target_name, target in zip(gmesh.get("extras", {}).get("targetNames", []),
                                   primitive.get("targets", [])):
        sparse = document["accessors"][target["POSITION"]]["sparse"]
        indices = _view(document, blob, sparse["indices"], sparse["count"], 1)
        values = _view(document, blob, sparse["values"], sparse["count"], 3, 5126)
        morphs.append(MorphTarget(target_name, indices.ravel(), values))
    return Avatar(name, skeleton, mesh, tuple(morphs))


_COMPONENTS = {5126: "<f4", 5121: "u1", 5123: "<u2", 5125: "<u4"}


def _view(document: dict, blob: bytes, part: dict, count: int, width: int,
          component: int | None = None) -> np.ndarray:
    view = document["bufferViews"][part["bufferView"]]
    dtype = _COMPONENTS[component or part["componentType"]]
    start = view.get("byteOffset", 0) + part.get("byteOffset", 0)
    values = np.frombuffer(blob, dtype=dtype, count=count * width, offset=start)
    return values.reshape(count, width).astype(np.float64 if dtype == "<f4" else np.int64)
