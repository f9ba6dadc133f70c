"""What a solved sign's keys tell, as it was worked out in numpy before it moved to C
(``slcompile/native/keys.c``): the references that tests/test_native_keys.py holds the C
kernels to.  ``kept_keys`` is the former test in ``slcompile.solve.motion.keyed_groups``,
``nearest_dots`` the former first line of ``frames_to_add``, unchanged."""

from __future__ import annotations

import numpy as np

from slcompile.solve.quaternions import all_of_four


def kept_keys(rotations: np.ndarray, tolerance: float) -> np.ndarray:
    still = all_of_four(np.abs(rotations[:, 1:] - rotations[:, :-1]) < tolerance)
    keep = np.ones(rotations.shape[:2], bool)
    keep[:, 1:-1] = ~(still[:, :-1] & still[:, 1:])
    return keep


def nearest_dots(dense: np.ndarray) -> np.ndarray:
    return np.abs(np.einsum("kji,kji->kj", dense[:-1], dense[1:])).min(axis=1)
