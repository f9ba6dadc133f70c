"""A stroke's samples as they were worked out in numpy before they were written in plain floats
(``slcompile.solve.samples._on_stroke``): the reference that tests/test_samples_plain.py holds
them to.  ``on_stroke`` and ``_interpolate`` are the former ``_on_stroke`` and
``_interpolate``, unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.ir.plan import HandKey, HandPhase
from slcompile.solve.samples import Sample, steady, twist_axis
from slcompile.solve.timing import minimum_jerk


def on_stroke(phase: int, count: int, hand: HandPhase, start: HandKey, lag: float
              ) -> list[Sample]:
    """The former ``_on_stroke``."""
    stroke = hand.stroke
    assert stroke is not None
    passes = stroke.repetition
    fraction = np.arange(1, count + 1) / count
    if lag:  # alternating: the two hands half a pass apart, both ending with the phase
        stretch = 1.0 + 0.5 / passes
        used = np.clip(fraction * stretch - (0.5 / passes if lag > 0 else 0.0), 0.0, 1.0)
    else:
        used = fraction
    position = used * passes
    done = np.minimum(position.astype(int), passes - 1)
    within = position - done if steady(stroke) else minimum_jerk(position - done)
    forward = stroke.closed | (done % 2 == 0)
    s = np.where(forward, within, 1.0 - within)
    offsets = (np.asarray(start.offset, float) + _interpolate(np.asarray(stroke.path, float), s)
               ).tolist()
    curls = _interpolate(np.asarray(stroke.fingers, float)[:, None], s)[:, 0].tolist() \
        if stroke.fingers else [0.0] * count
    turns = _interpolate(np.asarray(stroke.turn, float)[:, None], s)[:, 0].tolist() \
        if stroke.turn else [0.0] * count
    blends = np.minimum(1.0, position) if passes == 1 else used
    key = hand.key
    travels = any(max(along) - min(along) > 1e-6 for along in zip(*stroke.path))
    axis = twist_axis(stroke, start.finger)
    return [Sample(phase=phase, fraction=f, site=start.site, offset=tuple(offset),
                   point=start.point, palm_start=start.palm, finger_start=start.finger,
                   palm=key.palm, finger=key.finger, blend=blend,
                   handshape=key.handshape if u >= 0.5 else start.handshape, curl=curl,
                   turn_axis=axis, turn=turn, turn_toward=stroke.turn_toward,
                   contact=start.contact is not None, stroke=True, travels=travels)
            for f, u, offset, curl, turn, blend in zip(fraction.tolist(), used.tolist(),
                                                        offsets, curls, turns,
                                                        blends.tolist())]


def _interpolate(values: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The former ``_interpolate``."""
    if len(values) == 1:
        return np.repeat(values, len(s), axis=0)
    x = s * (len(values) - 1)
    i = np.minimum(x.astype(int), len(values) - 2)
    t = (x - i)[:, None]
    return values[i] * (1 - t) + values[i + 1] * t
