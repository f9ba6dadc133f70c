"""Which keys a solved sign keeps, as it was worked out in numpy before it moved to C
(``slcompile/native/keys.c``): the reference that tests/test_native_keys.py holds the C
kernel to.  ``kept_keys`` is the former test in ``slcompile.solve.motion.keyed_groups``,
unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.solve.quaternions import all_of_four


def kept_keys(rotations: np.ndarray, tolerance: float) -> np.ndarray:
    still = all_of_four(np.abs(rotations[:, 1:] - rotations[:, :-1]) < tolerance)
    keep = np.ones(rotations.shape[:2], bool)
    keep[:, 1:-1] = ~(still[:, :-1] & still[:, 1:])
    return keep
