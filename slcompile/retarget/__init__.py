"""Our animation on the user's own avatar (issue #8; thesis Figure 5.7: one animation
vocabulary, many virtual humans).

:func:`read_target` reads an avatar file (.glb, .vrm, or .gltf with an embedded buffer);
:func:`retarget` moves the clips of a glTF on our skeleton (what ``slcompile compile`` writes)
onto it and returns a :class:`Retargeted`: the avatar's own file with the clips appended as
animations, the recognised rig, and notes that say what could not be mapped.  The parts:
:mod:`.rigs` (recognising the rig by its bones), :mod:`.transfer` (rest-pose alignment and the
world-delta transfer, folding), :mod:`.face` (the face through ARKit blendshapes),
:mod:`.write` (appending the animations), :mod:`.command` (``slcompile retarget``), and
:mod:`.avatar` (``compile --avatar`` with a foreign rig).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slcompile import errors
from slcompile.body.skeleton import load_skeleton
from slcompile.conformance.gltfread import GltfFile, read_document, read_gltf_file
from slcompile.emit.gltf import GltfOutput
from slcompile.errors import Diagnostic
from slcompile.retarget.face import FaceTransfer, plan_face
from slcompile.retarget.rigs import RetargetError, RigMap, recognise
from slcompile.retarget.transfer import plan_transfer, quaternions_xyzw, transfer_clip
from slcompile.retarget.write import RetargetedClip, append_animations

__all__ = ["Retargeted", "RetargetError", "Target", "read_target", "retarget"]


@dataclass(frozen=True, eq=False)
class Target:
    """A foreign avatar: its glTF JSON and buffer, read, and its recognised rig."""

    name: str
    document: dict
    blob: bytes
    gltf: GltfFile
    rig: RigMap


@dataclass(frozen=True, eq=False)
class Retargeted:
    """The avatar file with our clips, and what the transfer reports (notes SW443-SW445)."""

    output: GltfOutput
    rig: RigMap
    notes: tuple[Diagnostic, ...]


def read_target(data: bytes, name: str = "avatar") -> Target:
    """Read and recognise an avatar: RetargetError SW440 (not a readable glTF), SW441 (rig not
    known), SW442 (no hands)."""
    try:
        document, blob = read_document(data)
        buffers = document.get("buffers", [])
        if len(buffers) > 1 or (buffers and data[:4] == b"glTF" and "uri" in buffers[0]):
            raise ValueError("only one buffer, the .glb's own or an embedded one, is read")
        gltf = read_gltf_file(data)
    except (ValueError, KeyError, IndexError, TypeError, UnicodeDecodeError) as exc:
        raise RetargetError(errors.error(
            "SW440", f"{name} is not a glTF 2.0 avatar slcompile can read ({exc})",
            hint="give a .glb, .vrm or a .gltf with its buffer embedded")) from None
    return Target(name, document, blob, gltf, recognise(document))


def retarget(clips: bytes, target: Target) -> Retargeted:
    """Our clips (a .glb on our skeleton) on ``target``.  RetargetError SW446 when ``clips``
    holds no animation on our skeleton."""
    try:
        source = read_gltf_file(clips)
    except (ValueError, KeyError, IndexError) as exc:
        raise RetargetError(errors.error("SW446", f"the clips file cannot be read ({exc})")) \
            from None
    ours = load_skeleton()
    if not source.animations or any(name not in source.index for name in
                                    ("HumanoidRoot", "l_wrist", "r_wrist", "l_shoulder")):
        raise RetargetError(errors.error(
            "SW446", "the clips file has no animations on slcompile's skeleton",
            hint="retarget a file written by `slcompile compile` (on any of our avatars)"))
    face = plan_face(target.document, target.blob, source)
    rig = target.rig
    if face is not None and "temporomandibular" in rig.nodes:  # the jaw goes by jawOpen
        rig = dataclasses.replace(rig, nodes={j: n for j, n in rig.nodes.items()
                                              if j != "temporomandibular"})
    plan = plan_transfer(source, target.gltf, rig)
    result = []
    for animation in source.animations:
        times = animation.key_times.astype(np.float32).astype(np.float64)
        local, root = transfer_clip(plan, source, animation, times)
        rotations = {node: quaternions_xyzw(m).astype(np.float32) for node, m in local.items()}
        translations = None if root is None else (plan.root_node, root.astype(np.float32))
        weights = face.weights(source, animation, times) if face else {}
        result.append(RetargetedClip(animation.name, animation.extras, times, rotations,
                                     translations, weights))
    output = append_animations(target.document, target.blob, result)
    return Retargeted(output, target.rig, _notes(target, ours, face))


def _notes(target: Target, ours, face: FaceTransfer | None) -> tuple[Diagnostic, ...]:
    rig = target.rig
    found = []
    if rig.unmapped:
        found.append(errors.note(
            "SW443", f"{len(rig.unmapped)} bone{'s' * (len(rig.unmapped) != 1)} of the avatar's "
                     f"rig ({rig.short}) not driven (following their parents): "
                     f"{', '.join(rig.unmapped)}"))
    body = [j.name for j in ours if j.name not in rig.nodes and not _is_face(ours, j.name)
            and not j.name.endswith("_tip")]
    if body:
        found.append(errors.note(
            "SW444", f"{len(body)} of our joints have no bone in the rig and are folded into "
                     f"their neighbours: {', '.join(body)}"))
    if face is not None:
        found.append(errors.note("SW445", face.describe()))
    else:
        moving = ["the head"] + [part for joint, part in (("temporomandibular", "the jaw"),
                                                          ("l_eyeball_joint", "the eyes"))
                                 if joint in rig.nodes]
        found.append(errors.note(
            "SW445", "the avatar has no ARKit blendshapes: the face (brows, eyelids, mouth) is "
                     f"not carried; only {' and '.join(moving)} "
                     + ("moves by its bone" if len(moving) == 1 else "move by their bones")))
    return tuple(found)


def _is_face(skeleton, name: str) -> bool:
    """Our facial (FDP) bones and the tongue: everything under skullbase."""
    joint = skeleton[name]
    while joint.parent:
        if joint.parent == "skullbase":
            return True
        joint = skeleton[joint.parent]
    return False


def read_target_file(path: Path | str) -> Target:
    """:func:`read_target` of a file (RetargetError SW440 when it cannot be read)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RetargetError(errors.error("SW440", f"cannot read {path}: {exc.strerror}")) \
            from None
    return read_target(data, name=str(path))
