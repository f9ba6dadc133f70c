"""Batch compilation (``slcompile batch``): every entry of the inputs to its own .glb (plus
the avatar once) or to bundles, with a JSON-lines report, progress, atomic writes and
``--resume``.

Modules: :mod:`~slcompile.batch.runner` (the run: workers, signals, the report's order),
:mod:`~slcompile.batch.reading` (the inputs read in steps and cut into tasks),
:mod:`~slcompile.batch.work` (one task: compile, name, write), :mod:`~slcompile.batch.naming`
(file names), :mod:`~slcompile.batch.report` (records and the report file),
:mod:`~slcompile.batch.resume` (fingerprints stored in the outputs) and
:mod:`~slcompile.batch.progress` (the progress bar).
"""

from slcompile.batch.runner import BUNDLE_ENTRIES, Summary, run_batch

__all__ = ["BUNDLE_ENTRIES", "Summary", "run_batch"]
