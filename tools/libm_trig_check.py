"""Whether the compiler's output depends on numpy's own inverse trigonometry (issue #6).

    python tools/libm_trig_check.py [--dictionary PATH] [--entries N]

numpy has vectorised arccos, arcsin, arctan, arctan2 and hypot of its own, which differ from
the C library's in the last bit for some inputs (of random ones here: arccos 9%, arcsin and
arctan2 8%, hypot and arctan under 1%); its sin, cos and sqrt agree with the C library's to the
bit.  The compiled kernels (``slcompile/native``) use the C library, so moving more of the
solver into them changes those results.  This compiles the dev dictionary (or its first N
entries) to one .glb twice, each in a fresh process and one worker (nothing worked out by
one is kept for the other), the second time with each of those numpy functions replaced by
the C library's (``math``, element by element), and prints the two files' SHA-256 and how
many calls were replaced.  Equal hashes say that no output byte depends on which of the two
computes them.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from compile import spml_subset  # noqa: E402  (bench/compile.py)

from slcompile.compiler import CompileOptions, choose_avatar, compile_to_file  # noqa: E402
from slcompile.syntax import parse  # noqa: E402

DICTIONARY = REPO.parent / "shared" / "data" / "sgn4-dictionary-us.dev.spml"
LIBM = {"arccos": (math.acos, 1), "arcsin": (math.asin, 1), "arctan": (math.atan, 1),
        "arctan2": (math.atan2, 2), "hypot": (math.hypot, 2)}


def _nan_outside(function):
    """The C library's function with numpy's answer outside its domain (NaN, no error)."""
    def safe(*values: float) -> float:
        try:
            return function(*values)
        except ValueError:
            return math.nan
    return safe


def _with_libm(calls: list[int]) -> None:
    """numpy's inverse trigonometry replaced, for the rest of this process, by the C
    library's, each call counted in ``calls[0]``."""
    for name, (function, arity) in LIBM.items():
        numpy_own = getattr(np, name)
        each = np.frompyfunc(_nan_outside(function), arity, 1)

        def libm(*args, _each=each, _own=numpy_own, **keywords):
            if keywords:  # out= or where=: numpy's own (the compiler passes neither)
                return _own(*args, **keywords)
            calls[0] += 1
            result = _each(*[np.asarray(a, float) for a in args])
            return np.asarray(result, float) if isinstance(result, np.ndarray) \
                else np.float64(result)
        setattr(np, name, libm)


def _compiled(text: str) -> bytes:
    out = io.BytesIO()
    compile_to_file([parse(text)], out, avatar=choose_avatar("man"), mesh=False,
                    options=CompileOptions(jobs=1))
    return out.getvalue()


def compile_once(path: Path, entries: int, libm: bool) -> str:
    """Compile in this process (with the C library's functions if ``libm``): the .glb's
    SHA-256 (16 digits), its size and the calls replaced, as one line."""
    text = path.read_text(encoding="utf-8")
    if entries:
        text = spml_subset(text, entries)
    calls = [0]
    if libm:
        _with_libm(calls)
    data = _compiled(text)
    return f"{hashlib.sha256(data).hexdigest()[:16]} {len(data)} {calls[0]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dictionary", type=Path, default=DICTIONARY)
    parser.add_argument("--entries", type=int, default=0, help="Only the first N (0: all).")
    parser.add_argument("--one", choices=("numpy", "libm"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:  # one of the two compiles, in its own process
        print(compile_once(args.dictionary, args.entries, args.one == "libm"))
        return
    found = {}
    for kind in ("numpy", "libm"):
        line = subprocess.run([sys.executable, __file__, "--dictionary", str(args.dictionary),
                               "--entries", str(args.entries), "--one", kind],
                              check=True, capture_output=True, text=True).stdout.split()
        found[kind] = line
        label = "numpy's" if kind == "numpy" else "the C library's"
        print(f"with {label} inverse trigonometry: {int(line[1]):,} bytes, SHA-256 {line[0]}")
    print(f"{int(found['libm'][2]):,} calls replaced; the output is "
          + ("the same" if found["numpy"][:2] == found["libm"][:2] else "NOT the same"))


if __name__ == "__main__":
    main()
