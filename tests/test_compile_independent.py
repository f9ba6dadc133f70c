"""A sign's clip is a function of the sign and the options alone: the same bytes whatever else
is compiled with it, in whatever order (the solver works on batches of many signs' rows at
once, so a sum or a branch over a whole batch would let one sign's rounding reach another's
keys: a dictionary's HELLO would then differ from HELLO compiled alone, and a resumed batch
run from an uninterrupted one).  Real data: the first 400 dev dictionary entries."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import DEV_DICTIONARY, shared_file
from slcompile.compiler import choose_avatar
from slcompile.ir.pose import Clip
from slcompile.pipeline import CompileOptions, compile_documents
from slcompile.solve.body import BodyModel
from slcompile.syntax import parse

ENTRIES = 400


@pytest.fixture(scope="module")
def compile_entries():
    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    document = parse(text, name=DEV_DICTIONARY.name)
    body = BodyModel(choose_avatar("man").skeleton)

    def compiled(entries) -> dict[str, tuple]:
        clips = compile_documents([document._replace(entries=tuple(entries))], body,
                                  CompileOptions(jobs=1)).clips
        return {clip.extras["entry"]: _content(clip) for clip in clips}

    return document.entries[:ENTRIES], compiled


def _content(clip: Clip) -> tuple:
    """Everything of a clip but its name (made unique in its file, so it depends on the order)."""
    tracks = tuple((tuple(t.joints), t.path, t.times_s.tobytes(), t.values.tobytes())
                   if hasattr(t, "values") else repr(t) for t in clip.tracks)
    return tracks, repr(sorted(clip.extras.items()))


def test_a_signs_clip_is_the_same_in_any_order(compile_entries):
    entries, compiled = compile_entries
    in_order = compiled(entries)
    assert len(in_order) > 0.95 * ENTRIES
    backwards = compiled(entries[::-1])
    interleaved = compiled(entries[1::2] + entries[::2])
    assert in_order.keys() == backwards.keys() == interleaved.keys()
    differ = [entry for entry in in_order
              if not in_order[entry] == backwards[entry] == interleaved[entry]]
    assert not differ, f"{len(differ)} clips depend on their neighbours, e.g. {differ[:5]}"


def test_a_sign_compiled_alone_is_the_same_as_in_a_dictionary(compile_entries):
    entries, compiled = compile_entries
    in_order = compiled(entries)
    for entry in entries[::25]:
        for found, content in compiled([entry]).items():
            assert content == in_order[found], f"entry {found} differs when compiled alone"


def test_the_content_compared_tells_clips_apart(compile_entries):
    """The comparison above is not vacuous: two different signs' clips differ under it, and a
    clip differs from itself with one key changed."""
    entries, compiled = compile_entries
    first, second = list(compiled(entries[:2]).values())
    assert first != second
    tracks, extras = first
    joints, path, times, values = tracks[0]
    nudged = np.frombuffer(values).copy()
    nudged[0] = np.nextafter(nudged[0], 2.0)
    assert ((((joints, path, times, nudged.tobytes()),) + tracks[1:]), extras) != first
