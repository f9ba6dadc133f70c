"""Recognising a foreign rig by its bones: :func:`recognise` -> :class:`RigMap`.

Owns the name tables (``lexicon/rigs/*.tsv``: H-Anim 200x, HAnim 2.0, VRM 1.0, Mixamo and the
MakeHuman default and game-engine rigs, VRM 0.x; each row our joint, the rig's bone and its
source) and the choice between them: a file with a ``VRMC_vrm`` (VRM 1.0) or ``VRM`` (0.x)
extension is read by its ``humanBones`` (node indices, names aside); otherwise every table is
tried on the node names (Mixamo's after stripping its ``mixamorig:`` namespace, per the table's
``#@ strip`` line) and the one that names the most bones wins.  A rig that cannot sign is
refused here: both hands, each with a wrist and finger bones, are required (SW442).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from typing import Mapping

from slcompile import errors
from slcompile.errors import Diagnostic
from slcompile.resources import data_file

MIN_BONES = 10
"""Fewer matched bones than this and the rig is not recognised (hips, spine, head and the two
arms' three bones already make 9)."""
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
VRM_TABLES = ("vrm0", "vrm1")
"""Tables read through a VRM file's humanBones, never by node names."""


class RetargetError(ValueError):
    """The avatar cannot be retargeted onto; ``diagnostic`` says why (SW440-SW449)."""

    def __init__(self, diagnostic: Diagnostic):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


@dataclass(frozen=True)
class RigTable:
    """One naming convention: ``bones`` maps our joint to the rig's bone names (a joint may
    have several, e.g. MakeHuman's two pelvis bones); ``strip`` is a regular expression taken
    off node names before matching (Mixamo's namespace)."""

    name: str
    title: str
    bones: Mapping[str, tuple[str, ...]]
    strip: str | None = None

    def key(self, node_name: str) -> str:
        return re.sub(self.strip, "", node_name) if self.strip else node_name


@dataclass(frozen=True)
class RigMap:
    """A recognised rig: ``table`` (the convention), ``nodes`` (our joint -> the target's node
    indices), ``unmapped`` (target joint nodes no joint of ours drives, by name)."""

    table: str
    title: str
    nodes: Mapping[str, tuple[int, ...]]
    unmapped: tuple[str, ...]

    @property
    def short(self) -> str:
        """The convention's name, e.g. "Mixamo rig", "VRM 1.0 humanoid"."""
        return _short(self.title)

    def joint_of(self) -> dict[int, str]:
        return {node: joint for joint, found in self.nodes.items() for node in found}


@functools.cache
def rig_tables() -> tuple[RigTable, ...]:
    """Every table of ``lexicon/rigs/``, sorted by file name."""
    tables = []
    for path in sorted(data_file("lexicon", "rigs").glob("*.tsv")):
        lines = path.read_text(encoding="utf-8").splitlines()
        title = lines[0].lstrip("# ").strip() if lines else path.stem
        strip = None
        bones: dict[str, list[str]] = {}
        for line in lines:
            if line.startswith("#@ strip "):
                strip = line[len("#@ strip "):].strip()
            if not line or line.startswith("#") or line.startswith("joint\t"):
                continue
            joint, bone, _source = line.split("\t")
            bones.setdefault(joint, []).append(bone)
        tables.append(RigTable(path.stem, title, {j: tuple(b) for j, b in bones.items()}, strip))
    return tuple(tables)


def skin_joints(document: dict) -> set[int]:
    """The nodes that some skin uses as joints (all nodes when the file has no skin)."""
    found = {j for skin in document.get("skins", []) for j in skin.get("joints", [])}
    return found or set(range(len(document.get("nodes", []))))


def recognise(document: dict) -> RigMap:
    """The rig of a glTF document (its JSON): RetargetError SW441 when no table fits, SW442
    when it has no hands to sign with."""
    nodes = document.get("nodes", [])
    names = [node.get("name", "") for node in nodes]
    joints = skin_joints(document)
    tables = {t.name: t for t in rig_tables()}
    by_bone = _vrm_bones(document, len(nodes))
    if by_bone is not None:
        table = tables[by_bone[0]]
        found = {joint: tuple(by_bone[1][b] for b in bones if b in by_bone[1])
                 for joint, bones in table.bones.items()}
        best = (table, {j: n for j, n in found.items() if n})
    else:
        best = None
        for table in tables.values():
            if table.name in VRM_TABLES:
                continue
            where: dict[str, int] = {}
            for i, name in enumerate(names):
                where.setdefault(table.key(name), i)
            found = {joint: tuple(where[b] for b in bones if b in where)
                     for joint, bones in table.bones.items()}
            found = {j: n for j, n in found.items() if n}
            if best is None or _count(found) > _count(best[1]):
                best = (table, found)
    table, found = best
    if _count(found) < MIN_BONES:
        raise RetargetError(errors.error(
            "SW441", f"the rig is not one slcompile knows: {_count(found)} of its bones match "
                     f"a table (best: {table.title.rstrip('.')})",
            hint="supported: " + "; ".join(t.title.split(" (")[0] for t in tables.values())
                 + "; add a table to lexicon/rigs/"))
    missing = [side for side in ("l", "r")
               if f"{side}_wrist" not in found
               or not any(f"{side}_{f}{k}" in found for f in FINGERS for k in (1, 2, 3))]
    if missing:
        which = "hands" if len(missing) == 2 else \
            {"l": "left", "r": "right"}[missing[0]] + " hand"
        raise RetargetError(errors.error(
            "SW442", f"the avatar's rig ({_short(table.title)}) has no {which} (a wrist bone "
                     "with finger bones): it cannot carry signing",
            hint="use an avatar whose rig has both hands and their fingers"))
    used = {n for found_nodes in found.values() for n in found_nodes}
    unmapped = tuple(names[i] for i in sorted(joints - used))
    return RigMap(table.name, table.title, found, unmapped)


def _vrm_bones(document: dict, count: int) -> tuple[str, dict[str, int]] | None:
    """(table, humanBones name -> node) of a VRM 1.0 (``VRMC_vrm``: a map of ``{node}``) or
    VRM 0.x (``VRM``: a list of ``{bone, node}``) file; None for any other glTF."""
    extensions = document.get("extensions") or {}
    if "VRMC_vrm" in extensions:
        human = ((extensions["VRMC_vrm"] or {}).get("humanoid") or {}).get("humanBones") or {}
        pairs = [(bone, spec.get("node")) for bone, spec in human.items()
                 if isinstance(spec, dict)]
        table = "vrm1"
    elif "VRM" in extensions:
        human = ((extensions["VRM"] or {}).get("humanoid") or {}).get("humanBones") or []
        pairs = [(spec.get("bone"), spec.get("node")) for spec in human
                 if isinstance(spec, dict)]
        table = "vrm0"
    else:
        return None
    return table, {bone: node for bone, node in pairs
                   if isinstance(bone, str) and isinstance(node, int) and 0 <= node < count}


def _short(title: str) -> str:
    return title.split(" (")[0].rstrip(".")


def _count(found: Mapping[str, tuple[int, ...]]) -> int:
    return sum(len(n) for n in found.values())
