"""The key poses of a contact sheet: which times of a clip are drawn, and the avatar's skinned
mesh at those times.

The poses are sampled from the compiled file itself (read back by
:mod:`slcompile.conformance.gltfread`, whose sampler and forward kinematics a viewer's agree
with), so a sheet shows what a glTF player shows.  Owns :func:`key_times` (the segment
boundaries, thinned or padded to N), :class:`KeyPose` (a time with the segment it ends) and
:func:`skinned_vertices` (linear blend skinning of the avatar mesh, vectorised over the times).
"""

from __future__ import annotations

from typing import Mapping, NamedTuple, Sequence

import numpy as np

from slcompile.avatars import Avatar
from slcompile.conformance.gltfread import Animation, GltfFile

DEFAULT_FRAME_CAP = 6
"""The most key poses a row gets when ``--frames`` is not given."""


class KeyPose(NamedTuple):
    """A time to draw and what happens there: the segment it ends (``ended``: its kind and the
    indices of the sign's symbols it realises), or, for a padded pose, the segment it falls in
    (``ended`` false)."""

    time_s: float
    kind: str
    symbols: tuple[int, ...]
    ended: bool


def segment_boundaries(segments: Sequence[Mapping]) -> list[KeyPose]:
    """The poses worth drawing: the end of every segment that realises symbols of the sign
    (a hold's end shows its handshape and place, a movement's end where it went), in time
    order.  Transitions are left out (the first ends where the first hold begins, the last at
    rest).  Where no segment names a symbol (signs from the keyframe lexicon), the ends of the
    holds and movements; failing those, of every segment but a final return to rest."""
    realising = ([s for s in segments if s["symbols"]]
                 or [s for s in segments if s["kind"] != "transition"]
                 or list(segments[:-1] if len(segments) > 1 else segments))
    poses: list[KeyPose] = []
    for segment in realising:
        pose = KeyPose(round(float(segment["t1"]), 6), str(segment["kind"]),
                       tuple(int(i) for i in segment["symbols"]), True)
        if poses and poses[-1].time_s == pose.time_s:
            poses[-1] = pose
        else:
            poses.append(pose)
    return poses


def key_times(segments: Sequence[Mapping], duration_s: float, count: int) -> list[KeyPose]:
    """``count`` poses of a clip: its :func:`segment_boundaries`, ``count`` of them picked
    evenly (the first and last kept) when there are more, padded when there are fewer with
    the midpoints of the longest gaps between the start of the first drawn segment and the
    poses (a clip without segments: its end, then padded from its start)."""
    boundaries = segment_boundaries(segments)
    start = 0.0
    if boundaries:
        first = next(s for s in segments if round(float(s["t1"]), 6) == boundaries[0].time_s)
        start = float(first["t0"])
    else:
        boundaries = [KeyPose(round(duration_s, 6), "hold", (), True)]
    if len(boundaries) >= count:
        picks = np.linspace(0, len(boundaries) - 1, count) if count > 1 else [0]
        return [boundaries[int(round(p))] for p in picks]
    poses = list(boundaries)
    while len(poses) < count:
        edges = [start] + [p.time_s for p in poses]
        gap = int(np.argmax(np.diff(edges)))  # the first of the longest gaps
        middle = round((edges[gap] + edges[gap + 1]) / 2, 6)
        within = poses[gap]
        poses.insert(gap, KeyPose(middle, within.kind, within.symbols, False))
    return poses


def joint_transforms(gltf: GltfFile, animation: Animation, names: Sequence[str],
                     times: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (J, T, 3, 3) and positions (J, T, 3) of the joints ``names`` at
    ``times``, by the reader's forward kinematics."""
    nodes = [gltf.index[name] for name in names]
    pose = gltf.pose(animation, np.asarray(times, dtype=np.float64), nodes)
    columns = [pose.column[node] for node in nodes]
    rotations = np.moveaxis(pose.rotation_planes[:, :, columns], (0, 1), (-2, -1))
    positions = np.moveaxis(pose.position_planes[:, columns], 0, -1)
    return rotations, positions


def skinned_vertices(avatar: Avatar, rotations: np.ndarray, positions: np.ndarray
                     ) -> np.ndarray:
    """The mesh's vertices (T, V, 3) at T poses given by every skeleton joint's world rotation
    (J, T, 3, 3) and position (J, T, 3), in skeleton order.  Every joint rests with the
    identity orientation (the output contract), so its skinning transform takes a vertex v to
    R (v - centre) + p; influences are blended by the mesh's weights."""
    mesh = avatar.mesh
    centres = np.array([joint.center for joint in avatar.skeleton])
    # skin[j, t] maps rest space to posed space: R v + (p - R c)
    shift = positions - np.einsum("jtab,jb->jta", rotations, centres)
    moved = np.zeros((rotations.shape[1], len(mesh.positions), 3))
    for k in range(mesh.joints.shape[1]):
        weight = mesh.weights[:, k]
        used = weight > 0
        joint = mesh.joints[used, k]
        rest = mesh.positions[used]
        posed = np.einsum("vtab,vb->tva", rotations[joint], rest) + shift[joint].transpose(1, 0, 2)
        moved[:, used] += weight[used, None] * posed
    return moved
