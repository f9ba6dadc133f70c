"""Compiling with worker processes (``--jobs``): the very bytes one process writes.

The workers send back each clip made ready for the file (:func:`slcompile.emit.animation.
staged_animation`), the main process only places it; the last part of each worker is cut
finer (:func:`slcompile.pipeline._finer_tail`); the garbage collector is kept off the objects
made before the workers start, and given them back after (unless the caller froze some).  Real data: 1,200 dev dictionary
entries (3 parts: the cut tail has parts of 128 and of 44), and a text with its sentence."""

from __future__ import annotations

import gc
import io

import pytest

from conftest import DEV_DICTIONARY, shared_file
from slcompile.compiler import choose_avatar, compile_to_file
from slcompile.ir.sign import Sign
from slcompile.pipeline import PART_ENTRIES, TAIL_CUTS, CompileOptions, _finer_tail, _parts
from slcompile.syntax import parse

ENTRIES = 1200
TEXT = ("AS14c20S27106M518x529S14c20481x471S27106503x489 "
        "AS15a00S26500S2ff00M535x535S26500521x497S2ff00482x482S15a00495x508 "
        "S38800464x496 AS20320S23004M513x518S20320493x481S23004488x500")


@pytest.fixture(scope="module")
def dictionary():
    document = parse(shared_file(DEV_DICTIONARY).read_text(encoding="utf-8"),
                     name=DEV_DICTIONARY.name)
    return document._replace(entries=document.entries[:ENTRIES])


def _file(documents, jobs: int) -> bytes:
    out = io.BytesIO()
    done = compile_to_file(documents, out, avatar=choose_avatar("man"), mesh=False,
                           options=CompileOptions(jobs=jobs))
    assert done.size == len(out.getvalue()) > 0
    return out.getvalue()


def test_workers_write_the_bytes_of_one_process(dictionary):
    alone = _file([dictionary], 1)
    assert _file([dictionary], 2) == alone
    assert _file([dictionary], 3) == alone
    assert gc.get_freeze_count() == 0, "the collector has every object back"


def test_objects_the_caller_froze_stay_frozen(dictionary):
    few = [dictionary._replace(entries=dictionary.entries[start:start + 20])
           for start in (0, 20)]  # two parts: worker processes
    assert len(_parts(few)) == 2
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        assert _file(few, 2) == _file(few, 1)
        assert gc.get_freeze_count() == frozen
    finally:
        gc.unfreeze()


def test_a_text_and_its_sentence_from_workers_are_the_bytes_of_one_process(dictionary):
    text = parse(TEXT, fmt="fsw")
    few = dictionary._replace(entries=dictionary.entries[:40])
    assert _file([few, text], 2) == _file([few, text], 1)


def test_the_last_part_of_each_worker_is_cut_finer(dictionary):
    parts = _parts([dictionary])
    count = len(dictionary.entries)
    sizes = [PART_ENTRIES] * (count // PART_ENTRIES) + [count % PART_ENTRIES]
    assert [len(p.entries) for p in parts] == sizes and len(sizes) >= 2 and sizes[-1]

    def pieces(size):  # a part cut in TAIL_CUTS: pieces of the same size, the last smaller
        step = -(-size // TAIL_CUTS)
        return [step] * (size // step) + ([size % step] if size % step else [])

    cut = _finer_tail(parts, 2)
    assert [len(p.entries) for p in cut] == sizes[:-2] + pieces(sizes[-2]) + pieces(sizes[-1])
    assert [e for p in cut for e in p.entries] == list(dictionary.entries)
    assert all((e.number, i) in p.names for p in cut for e in p.entries
               for i, item in enumerate(e.items) if isinstance(item, Sign))
    empty = dictionary._replace(entries=())
    assert [len(p.entries) for p in _finer_tail(_parts([empty]), 2)] == [0]
