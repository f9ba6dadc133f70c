"""``compile --avatar PATH`` with a foreign rig: :func:`foreign_avatar` -> :class:`ForeignAvatar`.

The signs are solved on our skeleton (the one of our four avatars whose arm-to-stature
proportion is nearest the target's, so that reach and contacts fit its body best) and written
on the target by :func:`slcompile.retarget.retarget`: :meth:`ForeignAvatar.emit` is what
:func:`slcompile.compiler.compile_to_gltf` calls, :meth:`ForeignAvatar.retargeted` also gives
the notes on what could not be mapped.  With ``--no-mesh`` the file is our skeleton alone, as
for our own avatars (the target is not written then).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from slcompile.avatars import AVATARS, Avatar, load_avatar
from slcompile.emit.gltf import GltfOutput, emit_gltf
from slcompile.errors import Diagnostic
from slcompile.ir.pose import Clip
from slcompile.retarget import Target, read_target_file, retarget
from slcompile.retarget.transfer import REST


@dataclass(frozen=True, eq=False)
class ForeignAvatar(Avatar):
    """One of our avatars to solve on (``skeleton``, ``mesh``, ``morphs``) and the user's
    avatar to write on (``target``)."""

    target: Target | None = None

    def retargeted(self, clips: Iterable[Clip] = ()) -> tuple[GltfOutput, tuple[Diagnostic, ...]]:
        """The clips on the target, and the notes (SW443-SW445)."""
        ours = emit_gltf(self.skeleton, clips)
        done = retarget(ours.glb(), self.target)
        return done.output, done.notes

    def emit(self, clips: Iterable[Clip] = ()) -> GltfOutput:
        return self.retargeted(clips)[0]


def foreign_avatar(path: Path | str) -> ForeignAvatar:
    """The avatar file at ``path`` with its rig recognised (RetargetError SW440-SW442)."""
    target = read_target_file(path)
    ours = load_avatar(_nearest_preset(target))
    return ForeignAvatar(name=Path(path).stem, skeleton=ours.skeleton, mesh=ours.mesh,
                         morphs=ours.morphs, target=target)


def _proportion(positions: dict[str, np.ndarray]) -> float:
    arm = np.linalg.norm(positions["l_elbow"] - positions["l_shoulder"]) + \
        np.linalg.norm(positions["l_wrist"] - positions["l_elbow"])
    height = positions["l_shoulder"][1] - min(positions["l_ankle"][1], positions["r_ankle"][1])
    return float(arm / height) if height > 0 else 0.0


def _nearest_preset(target: Target) -> str:
    needed = ("l_shoulder", "l_elbow", "l_wrist", "l_ankle", "r_ankle")
    if not all(j in target.rig.nodes for j in needed):
        return "man"
    pose = target.gltf.pose(REST, [0.0], [target.rig.nodes[j][0] for j in needed])
    theirs = _proportion({j: pose.position(target.rig.nodes[j][0])[0] for j in needed})
    best = []
    for name in sorted(AVATARS):
        skeleton = load_avatar(name).skeleton
        ours = _proportion({j: np.array(skeleton[j].center) for j in needed})
        best.append((abs(ours - theirs), name))
    return min(best)[1]
