"""Take docs/preview.png: the preview page of examples/sentence.fsw in headless Chromium, its
first sign paused at mid-sign (the moving symbol highlighted in its SignWriting).

    python tools/preview_screenshot.py [-o docs/preview.png]

Needs what the tests need (``bash tools/test.sh`` installs it): node with tools/npm's
playwright-core, and Debian's chromium.  The page is driven by tools/npm/preview_check.mjs.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "sentence.fsw"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "docs" / "preview.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        page = Path(work) / "sentence.html"
        subprocess.run([sys.executable, "-m", "slcompile", "preview", str(EXAMPLE),
                        "--title", "slcompile preview: examples/sentence.fsw", "-o", str(page)],
                       check=True, cwd=ROOT)
        subprocess.run(["node", str(ROOT / "tools" / "npm" / "preview_check.mjs"), str(page),
                        "--out", work, "--page-shot", str(args.output.resolve())],
                       check=True, cwd=ROOT / "tools" / "npm", stdout=subprocess.DEVNULL)
    print(f"preview_screenshot: {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
