"""Draw docs/common-signs-sheet.png: the contact sheet of the 30 common ASL signs of the shared
data (``common_asl_examples_from_sgn4.json``), each row glossed by its label; and its first
``TOP_ROWS`` rows as docs/common-signs-sheet-top.png, for the README.

    /tmp/v/bin/python tools/render_common_signs.py [--data PATH] [-o docs/common-signs-sheet.png]

The same drawing as ``slcompile render`` (front and side, the default key poses, on Man); the
FSW of the data carries no glosses, so the signs are given theirs here.  Prints the time taken.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from slcompile.avatars import load_avatar  # noqa: E402
from slcompile.ir.sign import Document  # noqa: E402
from slcompile.render import SheetOptions, png_bytes, render_sheets  # noqa: E402
from slcompile.syntax import parse  # noqa: E402

SHARED = Path(os.environ.get("SLCOMPILE_SHARED", REPO.parent / "shared"))
DATA = SHARED / "data" / "common_asl_examples_from_sgn4.json"
CELL = 192
COLOURS = 128
"""A palette keeps the committed picture near 1 MB; the shading stays smooth."""
TOP_ROWS = 3


def common_signs_document(path: Path) -> Document:
    """The signs of ``path`` as one FSW document, each entry with its id and label."""
    signs = json.loads(path.read_text(encoding="utf-8"))
    document = parse("\n".join(sign["fsw"] for sign in signs), name=path.name, fmt="fsw")
    if len(document.entries) != len(signs) or document.has_errors:
        raise SystemExit(f"{path}: the signs did not all parse")
    entries = tuple(entry._replace(glosses=(sign["label"],), id=sign["id"])
                    for entry, sign in zip(document.entries, signs))
    return document._replace(entries=entries)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("-o", "--output", type=Path,
                        default=REPO / "docs" / "common-signs-sheet.png")
    parser.add_argument("--cell", type=int, default=CELL)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rendered = render_sheets([common_signs_document(args.data)], load_avatar("man"),
                             SheetOptions(cell=args.cell))
    if rendered.failed or len(rendered.pages) != 1:
        raise SystemExit(f"not drawn: {', '.join(rendered.failed) or 'more than one page'}")
    data = png_bytes(rendered.pages[0].image, colours=COLOURS)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_bytes(data)
    page = rendered.pages[0]
    top = page.image.crop((0, 0, page.image.size[0], page.image.size[1] * TOP_ROWS
                           // len(page.rows)))
    top_path = args.output.with_name(args.output.stem + "-top.png")
    top_path.write_bytes(png_bytes(top, colours=COLOURS))
    print(f"{args.output}: {len(page.rows)} signs, {page.image.size[0]}x{page.image.size[1]} "
          f"px, {len(data):,} bytes, {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
