"""Timing: how long holds, movements and transitions take, and how speed rises and falls.

Durations follow the kind of segment and the distance: a movement takes ``STROKE_BASE_S`` plus
its path length at ``PATH_SPEED_M_S`` per pass; a transition (from rest, between phases,
between signs) takes at least ``TRANSITION_MIN_S`` and long enough that no joint turns faster
than ``PEAK_DEGREES_S`` and the hand travels at most ``HAND_SPEED_M_S`` on average; holds take
``HOLD_S`` (``TENSE_FACTOR`` longer when tense).  Every duration divides by the sign's speed
(fast > 1, slow < 1) and is a whole number of frames.  Easing: transitions are keyed at
minimum-jerk fractions (Flash and Hogan 1985: s = 10t^3 - 15t^4 + 6t^5), so that speed rises
and falls like a human reach; strokes are sampled the same way within each pass.
"""

from __future__ import annotations

import math

import numpy as np

HOLD_S = 0.16
FINAL_HOLD_S = 0.2
TENSE_FACTOR = 2.0
STROKE_BASE_S = 0.12
PATH_SPEED_M_S = 0.45
TURN_SPEED_DEGREES_S = 320.0
TRANSITION_MIN_S = 0.12
REST_TRANSITION_MIN_S = 0.3
HAND_SPEED_M_S = 1.0
PEAK_DEGREES_S = 900.0
"""The fastest a joint may turn between two keys: well below the 1,500 degrees/s that the
plausibility rule allows, so that easing and rounding stay inside it."""
MAX_SIGN_S = 2.4
"""The longest a sign lasts at its own speed (from its first hold to its last); a longer plan
is played faster, down to what the joint-speed bound allows."""
MIN_SIGN_S = 0.5
"""The shortest a sign lasts (from its first hold to its last): a sign that is only a touch
holds it that long."""
EASE_FRACTIONS = (0.25, 0.5, 0.75)
"""Times (fractions of a transition) of the keys inserted between two poses."""
EASE_PEAK_FACTOR = 1.375
"""The fastest interval of a transition keyed at EASE_FRACTIONS, relative to its average."""


def minimum_jerk(t: np.ndarray | float) -> np.ndarray:
    """Position fraction at time fraction ``t`` (0..1) of a minimum-jerk movement."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, 1.0)
    return t * t * t * (10 - 15 * t + 6 * t * t)


def minimum_jerk_at(t: float) -> float:
    """:func:`minimum_jerk` of one time fraction, as a plain float (the same operations)."""
    t = min(max(t, 0.0), 1.0)
    return t * t * t * (10 - 15 * t + 6 * t * t)


def frames(seconds: float, fps: float, minimum: int = 1) -> int:
    """A duration as a whole number of frames (at least ``minimum``)."""
    return max(minimum, int(math.ceil(seconds * fps - 1e-9)))


def transition_s(max_degrees: float, hand_m: float, speed: float, *, from_rest: bool = False
                 ) -> float:
    """How long a transition takes that turns some joint by ``max_degrees`` and moves a hand by
    ``hand_m``: as long as the distance needs, never so short a joint turns too fast."""
    base = REST_TRANSITION_MIN_S if from_rest else TRANSITION_MIN_S
    wanted = max(base, hand_m / HAND_SPEED_M_S) / speed
    return max(wanted, EASE_PEAK_FACTOR * max_degrees / PEAK_DEGREES_S)


def stroke_s(length_m: float, turn_degrees: float, passes: int, speed: float) -> float:
    """How long a movement of ``passes`` passes over a path takes."""
    per_pass = STROKE_BASE_S + max(length_m / PATH_SPEED_M_S,
                                   turn_degrees / TURN_SPEED_DEGREES_S)
    return passes * per_pass / speed


def hold_s(speed: float, tense: bool, final: bool = False) -> float:
    return (FINAL_HOLD_S if final else HOLD_S) * (TENSE_FACTOR if tense else 1.0) / speed
