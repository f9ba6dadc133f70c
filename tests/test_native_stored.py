"""The C form of the emitter's rotation storing (slcompile/native/stored.c) against the numpy
form it replaced: the same bytes."""

import numpy as np
import pytest

from slcompile import native
from slcompile.emit.animation import _stored


def _numpy_stored(values: list[np.ndarray]) -> bytes:
    """The former numpy body of slcompile.emit.animation._stored for rotations."""
    q = np.concatenate([v.transpose(2, 0, 1).reshape(4, -1) for v in values], axis=1)
    q /= np.sqrt((q * q).sum(axis=0))
    lengths = np.repeat([v.shape[1] for v in values], [v.shape[0] for v in values])
    starts = np.cumsum(lengths) - lengths
    flips = np.zeros(q.shape[1], bool)
    flips[1:] = (q[:, 1:] * q[:, :-1]).sum(axis=0) < 0
    flips[starts] = False
    odd = np.logical_xor.accumulate(flips)
    odd ^= np.repeat(odd[starts], lengths)
    stored = np.empty((q.shape[1], 4), "<f4")
    stored[:, :3], stored[:, 3] = q[1:].T, q[0]
    stored[odd] *= -1
    return stored.tobytes()


def _tracks(rng, shapes):
    tracks = []
    for joints, keys in shapes:
        v = rng.normal(size=(joints, keys, 4))
        v /= np.linalg.norm(v, axis=-1, keepdims=True)
        v *= rng.uniform(0.9995, 1.0005, (joints, keys, 1))  # within the IR's unit tolerance
        v[:, ::3] *= -1  # hemisphere changes to undo
        tracks.append(v)
    return tracks


@pytest.mark.parametrize("shapes", [[(1, 1)], [(3, 7)], [(5, 2), (1, 9), (4, 30)],
                                    [(2, 0), (3, 4)]])
def test_the_c_rotations_stored_are_the_numpy_bytes(shapes):
    rng = np.random.default_rng(len(shapes) * 10 + shapes[0][1])
    tracks = _tracks(rng, shapes)
    data = _stored("rotation", tracks)
    assert data == _numpy_stored(tracks)
    assert len(data) == 16 * sum(j * k for j, k in shapes)
    stored = np.frombuffer(data, "<f4").reshape(-1, 4)
    np.testing.assert_allclose(np.linalg.norm(stored, axis=1), 1.0, atol=1e-6)


def test_stored_rotations_refuses_what_is_not_rows_of_quaternions():
    with pytest.raises(ValueError, match="shapes"):
        native.stored_rotations([np.zeros((2, 3, 3))])
