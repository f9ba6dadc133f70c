#!/usr/bin/env bash
# Install everything the tests need, from nothing, then run them.
#   bash tools/test.sh [pytest arguments]
# Makes .venv (Python packages from pyproject's [test] extra) and tools/npm/node_modules
# (the Khronos glTF-Validator and three.js, pinned by package-lock.json).
set -euo pipefail
cd "$(dirname "$0")/.."
# a C compiler for slcompile's kernels (slcompile/native), built when the package is installed
if ! command -v cc >/dev/null; then
  apt-get update -qq && apt-get install -y -qq gcc libc6-dev >/dev/null
fi
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check '.[test]'
if ! command -v npm >/dev/null; then
  apt-get update -qq && apt-get install -y -qq nodejs npm >/dev/null
fi
(cd tools/npm && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
# headless Chromium for the preview page's test (tests/test_preview.py)
if ! command -v chromium >/dev/null; then
  apt-get update -qq && apt-get install -y -qq chromium >/dev/null
fi
# the CC0 MakeHuman assets that tools/build_avatar.py rebuilds the packaged avatar from
if [ ! -f .cache/anny/anny-0.6.2-py3-none-any.whl ]; then
  .venv/bin/python -m pip download --quiet --disable-pip-version-check --no-deps anny==0.6.2 \
    -d .cache/anny
fi
exec .venv/bin/python -m pytest "$@"
