"""Compiling the C kernels (``slcompile/native/*.c``) into the shared library that
:mod:`slcompile.native` loads: run by the wheel's build hook (``tools/hatch_native.py``), or by
hand in a checkout (``python slcompile/native/build.py``).  Standard library only, so that the
build hook can run it before numpy is installed.

The library's name carries a digest of the sources (``_kernels-<digest>.so``): a checkout whose C
has changed never loads a library built from other sources, and building again is a no-op.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
FLAGS = ("-O2", "-std=c99", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra")
"""No fused multiply-adds (``-ffp-contract=off``): a build rounds as the sources say, so that
the same input gives the same bytes on every machine with the same C library."""


def sources(folder: Path = HERE) -> list[Path]:
    """The C files compiled into the library."""
    return sorted(folder.glob("*.c"))


def library_name(folder: Path = HERE) -> str:
    """``_kernels-<digest>.so``: the digest of the C sources, their headers and the flags."""
    digest = hashlib.sha256(" ".join(FLAGS).encode())
    for source in sorted([*folder.glob("*.c"), *folder.glob("*.h")]):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    return f"_kernels-{digest.hexdigest()[:16]}.so"


def build(folder: Path = HERE) -> Path:
    """Compile the sources in ``folder`` into ``folder / library_name()`` (unless it is there),
    removing libraries built from other sources.  Raises RuntimeError when no C compiler runs."""
    import shlex  # only for building: importing the kernels stays cheap
    import subprocess
    import sysconfig
    import tempfile

    target = folder / library_name(folder)
    if target.exists():
        return target
    compiler = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")
    with tempfile.TemporaryDirectory(dir=folder) as work:
        built = Path(work) / target.name
        command = [*compiler, *FLAGS, "-o", str(built), *map(str, sources(folder)), "-lm"]
        try:
            done = subprocess.run(command, capture_output=True, text=True)
        except OSError as exc:
            raise RuntimeError(f"no C compiler ({compiler[0]}): {exc}; install gcc "
                               "(Debian: apt-get install gcc libc6-dev) or set CC") from exc
        if done.returncode:
            raise RuntimeError(f"compiling the kernels failed:\n{shlex.join(command)}\n"
                               f"{done.stderr}")
        os.replace(built, target)  # atomic: a concurrent build never sees half a file
    for stale in folder.glob("_kernels-*.so"):
        if stale != target:
            stale.unlink(missing_ok=True)
    return target


if __name__ == "__main__":
    print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE))
