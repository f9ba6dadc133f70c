"""What makes an output reusable by ``--resume``: its fingerprint, stored in the file.

A fingerprint is the SHA-256 of the slcompile version, the run's settings (timing, handedness,
avatar, layout) and the input that made the output (each entry's exact source text, format,
number and offset).  It is written into the glTF's ``asset.extras.slcompile`` together with
the entry's report record, so that a resumed run skips an output only when it would write the
same bytes, and still reports the entry as the first run did.  Reading it back takes only the
.glb's JSON chunk.  Temporary files (``.<name>.part``) left by a killed run are removed.
"""

from __future__ import annotations

import hashlib
import json
import struct
from pathlib import Path
from typing import Any, Iterable, Mapping

from slcompile import __version__

PART_SUFFIX = ".part"
EXTRAS_KEY = "slcompile"


def fingerprint(settings: Mapping[str, Any], inputs: Iterable[Mapping[str, Any]]) -> str:
    """The fingerprint of an output made with ``settings`` from ``inputs`` (one mapping per
    entry it holds: JSON-ready, e.g. the entry text, format, number and offset)."""
    payload = {"version": __version__, "settings": dict(settings), "inputs": list(inputs)}
    text = json.dumps(payload, sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def stamped(document: Mapping[str, Any], stamp: Mapping[str, Any]) -> dict:
    """The glTF JSON ``document`` with ``stamp`` (fingerprint and records) in its asset."""
    asset = dict(document.get("asset", {}))
    asset["extras"] = {**asset.get("extras", {}), EXTRAS_KEY: dict(stamp)}
    return {**document, "asset": asset}


def read_stamp(path: Path) -> dict | None:
    """The stamp stored in the .glb at ``path``, or None when there is no readable one."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(20)
            if len(head) < 20:
                return None
            magic, version, total = struct.unpack("<4sII", head[:12])
            length, kind = struct.unpack("<I4s", head[12:20])
            if magic != b"glTF" or kind != b"JSON" or length > total or \
                    path.stat().st_size != total:
                return None  # not a whole .glb
            document = json.loads(handle.read(length))
    except (OSError, ValueError, struct.error):
        return None
    stamp = document.get("asset", {}).get("extras", {}).get(EXTRAS_KEY)
    return stamp if isinstance(stamp, dict) else None


def reusable(path: Path, expected: str) -> dict | None:
    """The stamp of ``path`` when it was made with fingerprint ``expected``, else None."""
    stamp = read_stamp(path)
    return stamp if stamp is not None and stamp.get("fingerprint") == expected else None


def remove_partials(folder: Path) -> int:
    """Delete the temporary ``.<name>.glb.part`` files a killed run left in ``folder``."""
    removed = 0
    if folder.is_dir():
        for partial in folder.glob(f".*.glb{PART_SUFFIX}"):
            partial.unlink(missing_ok=True)
            removed += 1
    return removed


def avatar_key(name_or_path: str) -> str:
    """The avatar as fingerprints know it: a packaged one by name, a file by its content."""
    from slcompile.avatars import AVATARS

    if name_or_path.lower() in AVATARS:
        return name_or_path.lower()
    try:
        return "sha256:" + hashlib.sha256(Path(name_or_path).read_bytes()).hexdigest()
    except OSError:
        return name_or_path
