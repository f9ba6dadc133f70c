"""What a solved sign keeps of its keys as it was worked out in numpy before it moved to C
(``slcompile/native/keys.c``): the reference that tests/test_native_keys.py holds the C
kernels to.  ``moving_joints`` is the former test in ``slcompile.solve.motion._finish``,
``kept_keys`` the former one in ``keyed_groups``, unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.solve.quaternions import all_of_four, any_of_four


def moving_joints(dense: np.ndarray, tolerance: float) -> np.ndarray:
    first = dense[0]
    return any_of_four((dense.max(axis=0) - first > tolerance)
                       | (first - dense.min(axis=0) > tolerance))


def kept_keys(rotations: np.ndarray, tolerance: float) -> np.ndarray:
    still = all_of_four(np.abs(rotations[:, 1:] - rotations[:, :-1]) < tolerance)
    keep = np.ones(rotations.shape[:2], bool)
    keep[:, 1:-1] = ~(still[:, :-1] & still[:, 1:])
    return keep
