"""Writing retargeted clips into the user's avatar: :func:`append_animations`.

The avatar's JSON and binary stay as they are (nodes, meshes, skins, materials, extensions such
as ``VRMC_vrm``, its own animations); the clips are appended as new animations whose accessors
and bufferViews come after the existing ones, their data after the existing buffer (laid out by
:class:`slcompile.emit.buffers.BufferBuilder`, so the validator's alignment rules hold).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from slcompile.emit.buffers import BufferBuilder
from slcompile.emit.gltf import GltfOutput


@dataclass(frozen=True, eq=False)
class RetargetedClip:
    """One clip on the target: key ``times`` (T,), local ``rotations`` per node ((T, 4)
    x, y, z, w), the root's ``translations`` (node, (T, 3)) or None, morph ``weights`` per
    mesh node ((T, M)), the source animation's ``extras``."""

    name: str
    extras: Mapping[str, Any]
    times: np.ndarray
    rotations: Mapping[int, np.ndarray]
    translations: tuple[int, np.ndarray] | None
    weights: Mapping[int, np.ndarray]


def append_animations(document: Mapping[str, Any], blob: bytes,
                      clips: list[RetargetedClip]) -> GltfOutput:
    """A copy of the glTF (JSON ``document`` with one buffer, its bytes ``blob``) with
    ``clips`` appended as animations."""
    out = copy.deepcopy(dict(document))
    out.pop("buffers", None)
    buffers = BufferBuilder()
    animations = []
    for clip in clips:
        times = buffers.add(np.asarray(clip.times, dtype=np.float32), accessor_type="SCALAR",
                            view="animation-input", bounds=True)
        channels = []  # (node, path order, path, output accessor)
        if clip.translations is not None:
            node, values = clip.translations
            channels.append((node, 0, "translation",
                             buffers.add(values, accessor_type="VEC3", view="animation-output")))
        for node in sorted(clip.rotations):
            channels.append((node, 1, "rotation",
                             buffers.add(clip.rotations[node], accessor_type="VEC4",
                                         view="animation-output")))
        for node in sorted(clip.weights):
            channels.append((node, 2, "weights",
                             buffers.add(clip.weights[node].reshape(-1),
                                         accessor_type="SCALAR", view="animation-output")))
        channels.sort(key=lambda c: c[:2])
        animations.append({
            "name": clip.name,
            "samplers": [{"input": times, "output": c[3], "interpolation": "LINEAR"}
                         for c in channels],
            "channels": [{"sampler": i, "target": {"node": c[0], "path": c[2]}}
                         for i, c in enumerate(channels)],
            "extras": copy.deepcopy(dict(clip.extras))})
    accessors, views, data = buffers.build()
    base = len(blob) + (-len(blob) % 4)
    view_base = len(out.get("bufferViews", []))
    accessor_base = len(out.get("accessors", []))
    for view in views:
        view["byteOffset"] += base
    for accessor in accessors:
        accessor["bufferView"] += view_base
    for animation in animations:
        for sampler in animation["samplers"]:
            sampler["input"] += accessor_base
            sampler["output"] += accessor_base
    out["bufferViews"] = list(out.get("bufferViews", [])) + views
    out["accessors"] = list(out.get("accessors", [])) + accessors
    out["animations"] = list(out.get("animations", [])) + animations
    return GltfOutput(out, blob + b"\0" * (base - len(blob)) + data)
