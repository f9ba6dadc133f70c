"""A stroke's samples worked out in plain floats (slcompile.solve.samples._on_stroke) against the
numpy form they replaced (tests/reference_samples.py), to the bit (signed zeros too): every
stroke that compiling the dev dictionary's first 800 entries samples, alternating hands,
repeated and closed strokes, finger and turn strokes among them; and the plain minimum-jerk
easing against numpy's."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import reference_samples
from conftest import calls_while_compiling
from slcompile.solve import samples
from slcompile.solve.timing import minimum_jerk, minimum_jerk_at


def test_a_stroke_s_samples_are_the_reference_s_over_the_dictionary():
    calls = calls_while_compiling(samples, "_on_stroke", 800)
    kinds = {"lag": 0, "passes": 0, "closed": 0, "fingers": 0, "turn": 0, "path": 0}
    for phase, args, kwargs, found in calls:
        want = reference_samples.on_stroke(phase, *args, **kwargs)
        assert repr(found) == repr(want)  # repr tells -0.0 from 0.0
        count, hand, start, lag = args
        stroke = hand.stroke
        kinds["lag"] += lag != 0
        kinds["passes"] += stroke.repetition > 1
        kinds["closed"] += bool(stroke.closed)
        kinds["fingers"] += bool(stroke.fingers)
        kinds["turn"] += bool(stroke.turn)
        kinds["path"] += len(stroke.path) > 2
    assert len(calls) > 300 and all(kinds.values()), kinds


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-2.0, max_value=3.0))
def test_the_plain_minimum_jerk_is_numpy_s(t):
    assert repr(minimum_jerk_at(t)) == repr(float(minimum_jerk(np.array([t]))[0]))
