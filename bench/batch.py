"""Benchmark of ``slcompile batch`` (issue #6's targets), printed, never asserted.

Measures, each in a fresh ``slcompile batch`` process on this machine:

* throughput over the dev dictionary (or its first ``--entries``) with ``--jobs 1`` and
  ``--jobs 2``: seconds and entries/s (the issue's target: the dev dictionary in at most 10 s
  with ``--jobs 2`` on 2 cores, shared with issue #5's solver work), with nothing sampled
  meanwhile (reading the processes' memory maps every 50 ms took the workers' cores for 0.9
  s of a 12 s run);
* peak memory with ``--jobs 2`` as the input grows from 1,000 to 10,000 entries: the largest
  resident set (VmHWM) of the main process and of any worker, and the peak of the tree's
  proportional set size (PSS, sampled every 50 ms: pages the forked workers share with the
  main process counted once in all, which is the memory the run really takes).  The target:
  flat, at most 300 MB.

The runs start as an installed slcompile does: the package's bytecode is compiled first (pip
compiles it on install; a checkout run with PYTHONDONTWRITEBYTECODE set would compile every
module at each start, 0.1 s of the main process's). The interpreter is printed, as its build
moves the figures (pyenv's default build, configured without --enable-optimizations, took 3 to
12% longer over the batch than Debian's CPython 3.11 here, 7% over six pairs of runs taken in
turns), and so is a machine reference: a fixed workload of the batch's kind (small numpy calls,
the C library's trigonometry, interpreted code) timed in this process before the first run and
after the last, with each throughput run's seconds as a multiple of it, to help compare runs
made as a shared machine's speed moves (here one sign's compile took 30% longer from one hour
to the next).

Run: ``python bench/batch.py [--dictionary PATH] [--entries N] [--memory 1000,10000]``.
"""

from __future__ import annotations

import argparse
import compileall
import math
import os
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy as np

from compile import spml_subset  # bench/compile.py, beside this script

ROOT = Path(__file__).resolve().parents[1]
DICTIONARY = ROOT.parent / "shared" / "data" / "sgn4-dictionary-us.dev.spml"
SAMPLE_S = 0.05


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as handle:
            return [int(p) for p in handle.read().split()]
    except OSError:
        return []


def _status_kb(pid: int, field: str) -> int:
    try:
        with open(f"/proc/{pid}/status") as handle:
            for line in handle:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def _pss_kb(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/smaps_rollup") as handle:
            for line in handle:
                if line.startswith("Pss:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def run_batch(path: Path, jobs: int, out_dir: Path, sample: bool = True) -> dict:
    """One ``slcompile batch`` run: seconds, CPU seconds of all its processes, entries and,
    with ``sample``, peaks (kB) of main, a worker, the sum."""
    command = [sys.executable, "-m", "slcompile", "batch", str(path), "-o", str(out_dir),
               "--jobs", str(jobs), "--quiet", "--report", str(out_dir / "report.jsonl")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    started, before = time.perf_counter(), os.times()
    process = subprocess.Popen(command, env=env, stderr=subprocess.PIPE, text=True)
    main_peak = worker_peak = total_peak = 0
    errors = process.communicate()[1] if not sample else None
    while process.poll() is None:
        workers = _children(process.pid)
        main_peak = max(main_peak, _status_kb(process.pid, "VmHWM"))
        worker_peak = max([worker_peak] + [_status_kb(w, "VmHWM") for w in workers])
        total_peak = max(total_peak, _pss_kb(process.pid) + sum(_pss_kb(w) for w in workers))
        time.sleep(SAMPLE_S)
    seconds = time.perf_counter() - started
    after = os.times()  # the run's processes, waited for, add to this one's children
    cpu = (after.children_user + after.children_system
           - before.children_user - before.children_system)
    summary = (errors if errors is not None else process.stderr.read()).strip().splitlines()
    entries = sum(1 for _ in open(out_dir / "report.jsonl"))
    return {"seconds": seconds, "cpu": cpu, "entries": entries, "main_kb": main_peak,
            "worker_kb": worker_peak, "total_kb": total_peak,
            "summary": summary[-1] if summary else ""}


def reference_seconds(repeats: int = 5) -> float:
    """The best of ``repeats`` timings of a fixed workload of the batch's kind: the machine's
    speed now, not slcompile's (none of its code runs)."""
    rows = np.random.default_rng(0).normal(size=(64, 4))
    best = math.inf
    for _ in range(repeats):
        started, total, seen = time.perf_counter(), 0.0, {}
        for i in range(20_000):
            row = rows[i % 64]
            norm = float(np.sqrt(row @ row))
            total += math.atan2(row[1], row[0]) + math.sin(norm) * math.cos(norm)
            seen[i % 97] = (seen.get(i % 97, 0.0) + total) / 2
        best = min(best, time.perf_counter() - started)
    return best


def interpreter() -> str:
    """The running Python: version, path and whether its configure arguments asked for
    profile-guided optimisation."""
    optimised = "--enable-optimizations" in (sysconfig.get_config_var("CONFIG_ARGS") or "")
    return (f"Python {sys.version.split()[0]} at {sys.executable}"
            + (" (built with --enable-optimizations)" if optimised else ""))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dictionary", type=Path, default=DICTIONARY)
    parser.add_argument("--entries", type=int, default=0,
                        help="Time only the first N entries (0: all).")
    parser.add_argument("--memory", default="1000,10000",
                        help="Entry counts for the memory runs (comma-separated; '' for none).")
    args = parser.parse_args()
    text = args.dictionary.read_text(encoding="utf-8")
    print(interpreter())
    compileall.compile_dir(ROOT / "slcompile", quiet=1)
    reference = reference_seconds()
    print(f"machine reference before the runs: {reference * 1e3:.0f} ms")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        timed = args.dictionary
        if args.entries:
            timed = folder / f"first-{args.entries}.spml"
            timed.write_text(spml_subset(text, args.entries), encoding="utf-8")
        print(f"throughput on {timed.name}:")
        timings = {}
        for jobs in (1, 2):
            result = timings[jobs] = run_batch(timed, jobs, folder / f"out-j{jobs}",
                                               sample=False)
            print(f"  --jobs {jobs}: {result['entries']} report lines in "
                  f"{result['seconds']:.1f} s, {result['entries'] / result['seconds']:.0f} "
                  f"entries/s, CPU {result['cpu']:.1f} s  ({result['summary']})")
        counts = [int(c) for c in args.memory.split(",") if c.strip()]
        if counts:
            print("peak memory with --jobs 2 (MB): main, largest worker (VmHWM), "
                  "the whole tree (PSS)")
        for count in counts:
            subset = folder / f"memory-{count}.spml"
            subset.write_text(spml_subset(text, count), encoding="utf-8")
            result = run_batch(subset, 2, folder / f"memory-{count}")
            print(f"  {count:>6} entries: {result['main_kb'] / 1024:6.0f} "
                  f"{result['worker_kb'] / 1024:6.0f} {result['total_kb'] / 1024:6.0f}   "
                  f"({result['seconds']:.1f} s)")
    after = reference_seconds()
    print(f"machine reference after the runs: {after * 1e3:.0f} ms; the throughput runs in "
          "units of the references' mean: " + ", ".join(
              f"--jobs {jobs} {result['seconds'] / ((reference + after) / 2):.0f}"
              for jobs, result in timings.items()))


if __name__ == "__main__":
    main()
