"""Copy the pinned three.js (tools/npm/node_modules/three, npm three@0.187.0) into
slcompile/preview/vendor/three/ for the preview page, which embeds it (the user has no network
and no npm).

The page loads each file as a module from a blob: URL through an import map, where relative
imports cannot resolve; so the relative imports are rewritten to the bare names the page maps
(each rewrite must match as often as expected, or the script stops: a new three.js needs a look).

    python tools/vendor_three.py    # after `cd tools/npm && npm ci`
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
THREE = ROOT / "tools" / "npm" / "node_modules" / "three"
TARGET = ROOT / "slcompile" / "preview" / "vendor" / "three"
VERSION = "0.187.0"

# vendored name -> (path in the npm package, [(import as written, bare name the page maps,
# how many times it occurs)])
FILES = {
    "three.core.js": ("build/three.core.js", []),
    "three.module.js": ("build/three.module.js", [("'./three.core.js'", "'three/core'", 2)]),
    "GLTFLoader.js": ("examples/jsm/loaders/GLTFLoader.js", [
        ("'../utils/BufferGeometryUtils.js'", "'three/addons/BufferGeometryUtils.js'", 1),
        ("'../utils/SkeletonUtils.js'", "'three/addons/SkeletonUtils.js'", 1)]),
    "OrbitControls.js": ("examples/jsm/controls/OrbitControls.js", []),
    "BufferGeometryUtils.js": ("examples/jsm/utils/BufferGeometryUtils.js", []),
    "SkeletonUtils.js": ("examples/jsm/utils/SkeletonUtils.js", []),
}


def main() -> int:
    version = json.loads((THREE / "package.json").read_text())["version"]
    if version != VERSION:
        print(f"vendor_three: tools/npm has three {version}, expected {VERSION}", file=sys.stderr)
        return 1
    TARGET.mkdir(parents=True, exist_ok=True)
    for name, (source, rewrites) in FILES.items():
        text = (THREE / source).read_text(encoding="utf-8")
        for old, new, count in rewrites:
            if text.count(old) != count:
                print(f"vendor_three: {source}: {old} occurs {text.count(old)} times, not "
                      f"{count}", file=sys.stderr)
                return 1
            text = text.replace(old, new)
        if "</script" in text.lower():  # the page inlines these files in <script> elements
            print(f"vendor_three: {source} contains '</script'", file=sys.stderr)
            return 1
        (TARGET / name).write_text(text, encoding="utf-8", newline="\n")
    shutil.copyfile(THREE / "LICENSE", TARGET / "LICENSE")
    (TARGET / "VERSION").write_text(f"three@{VERSION} (npm), copied by tools/vendor_three.py\n")
    print(f"vendor_three: {len(FILES)} files of three {VERSION} in {TARGET.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
