"""Output file names of a batch: ``<entry number, zero-padded>-<gloss slug>.glb``.

The number is the entry's place among all the inputs of the run (from 1), padded to the width
of the total (at least 5 digits), so names sort in input order and are unique even when glosses
repeat or are missing; the slug is the first gloss (else the entry id) in lower-case ASCII
letters, digits and hyphens, at most ``SLUG_CHARS`` long.  Bundles are ``bundle-001.glb``...
"""

from __future__ import annotations

import re
import unicodedata

from slcompile.ir.sign import Entry

SLUG_CHARS = 40
MIN_DIGITS = 5
AVATAR_FILE = "avatar.glb"
_NOT_SLUG = re.compile(r"[^a-z0-9]+")


def slug(text: str) -> str:
    """``text`` as a file-name-safe ASCII slug ('' when nothing of it is ASCII-spellable)."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    return _NOT_SLUG.sub("-", ascii_text.lower()).strip("-")[:SLUG_CHARS].strip("-")


def digits_for(total: int) -> int:
    return max(MIN_DIGITS, len(str(total)))


def entry_file_name(position: int, entry: Entry, digits: int) -> str:
    """The file of the ``position``-th entry of the run (from 1)."""
    label = ""
    if entry.glosses:
        label = slug(entry.glosses[0])
    if not label and entry.id:
        label = slug(f"id-{entry.id}")
    return f"{position:0{digits}d}-{label or 'entry'}.glb"


def bundle_file_name(part: int) -> str:
    """The ``part``-th bundle (from 1)."""
    return f"bundle-{part:03d}.glb"
