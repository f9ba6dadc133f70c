"""Packing typed arrays into one glTF buffer: :class:`BufferBuilder`.

Owns the binary layout and nothing else: each :meth:`BufferBuilder.add` appends a little-endian
array and returns its accessor index; :meth:`BufferBuilder.build` lays everything out once
(trimesh's shape: append, deduplicate, then build the views).  Layout rules, each of which the
Khronos validator checks:

* Accessors added under the same ``view`` name share one bufferView (animation inputs, outputs,
  inverse bind matrices: no ``byteStride``, no ``target``); ``view=None`` gives the accessor its
  own bufferView, with the ``target`` given (vertex attributes and indices, which may not share
  a view without a stride).
* Every bufferView and every accessor inside a view starts on a 4-byte boundary.
* ``bounds=True`` writes ``min``/``max`` (required for POSITION and animation inputs), computed
  from the values as stored, so that they match the validator's own reading exactly.
* Identical data added twice (same bytes, type, view and options) gives the same accessor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

DTYPES = {FLOAT: "<f4", UNSIGNED_BYTE: "u1", UNSIGNED_SHORT: "<u2", UNSIGNED_INT: "<u4"}
SHAPES = {"SCALAR": (), "VEC2": (2,), "VEC3": (3,), "VEC4": (4,), "MAT4": (4, 4)}
ALIGNMENT = 4


def _pad(size: int) -> int:
    return -size % ALIGNMENT


@dataclass(frozen=True, slots=True)
class _Chunk:
    view: str | None
    offset: int  # within its view
    data: bytes
    count: int
    accessor_type: str
    component_type: int
    normalized: bool
    minimum: tuple | None
    maximum: tuple | None
    target: int | None


def pack(values: np.ndarray, accessor_type: str, component_type: int = FLOAT) -> np.ndarray:
    """``values`` (shape ``(count, *SHAPES[accessor_type])``, count >= 1) as the contiguous
    little-endian array glTF stores (MAT4 given row-major, stored column-major); ValueError
    for a wrong shape or values the component type cannot hold."""
    shape = SHAPES[accessor_type]
    array = np.asarray(values)
    if array.ndim != 1 + len(shape) or array.shape[1:] != shape or len(array) == 0:
        raise ValueError(f"{accessor_type} accessor needs shape (count, *{shape}) with "
                         f"count >= 1, got {array.shape}")
    typed = np.ascontiguousarray(array, dtype=DTYPES[component_type])
    if component_type != FLOAT and not np.array_equal(typed, array):
        raise ValueError(f"values do not fit component type {component_type}")
    if accessor_type == "MAT4":
        typed = np.ascontiguousarray(typed.transpose(0, 2, 1))  # column-major
    return typed


def bounds_of(typed: np.ndarray) -> tuple[tuple, tuple]:
    """Per-component ``min`` and ``max`` of a packed array, as stored (what the validator
    reads)."""
    flat = typed.reshape(len(typed), -1)
    return (tuple(v.item() for v in flat.min(axis=0)),
            tuple(v.item() for v in flat.max(axis=0)))


class BufferBuilder:
    """Collects arrays for one glTF buffer; accessor indices are given in the order of adding."""

    def __init__(self) -> None:
        self._chunks: list[_Chunk] = []
        self._index: dict[tuple, int] = {}
        self._view_sizes: dict[str, int] = {}

    def __len__(self) -> int:
        return len(self._chunks)

    def add(self, values: np.ndarray, *, accessor_type: str, component_type: int = FLOAT,
            view: str | None, target: int | None = None, normalized: bool = False,
            bounds: bool = False) -> int:
        """Append ``values`` (shape ``(count, *SHAPES[accessor_type])``; MAT4 as ordinary
        row-major 4x4 matrices, written column-major as glTF wants) and return the accessor
        index.  Values are cast to the component type's little-endian dtype."""
        if view is not None and target is not None:
            raise ValueError("a shared bufferView takes no target")
        typed = pack(values, accessor_type, component_type)
        data = typed.tobytes()
        key = (view, accessor_type, component_type, normalized, bounds, target, data)
        if key in self._index:
            return self._index[key]
        minimum, maximum = bounds_of(typed) if bounds else (None, None)
        offset = 0
        if view is not None:
            offset = self._view_sizes.get(view, 0)
            self._view_sizes[view] = offset + len(data) + _pad(len(data))
        self._chunks.append(_Chunk(view, offset, data, len(typed), accessor_type,
                                   component_type, normalized, minimum, maximum, target))
        self._index[key] = len(self._chunks) - 1
        return self._index[key]

    def build(self) -> tuple[list[dict], list[dict], bytes]:
        """The accessors (in the order added) and bufferViews of buffer 0, as glTF JSON
        objects, and the buffer's bytes (its length a multiple of 4)."""
        views: list[dict] = []
        view_of: dict[str | None | int, int] = {}
        parts: list[bytes] = []
        position = 0
        accessors: list[dict] = []
        for number, chunk in enumerate(self._chunks):
            key = chunk.view if chunk.view is not None else number
            if key not in view_of:
                if chunk.view is None:
                    content = chunk.data
                else:
                    content = b"".join(c.data + b"\0" * _pad(len(c.data))
                                       for c in self._chunks if c.view == chunk.view)
                view_of[key] = len(views)
                view = {"buffer": 0, "byteOffset": position, "byteLength": len(content)}
                if chunk.target is not None:
                    view["target"] = chunk.target
                views.append(view)
                parts.append(content + b"\0" * _pad(len(content)))
                position += len(parts[-1])
            accessor = {"bufferView": view_of[key], "byteOffset": chunk.offset,
                        "componentType": chunk.component_type, "count": chunk.count,
                        "type": chunk.accessor_type}
            if chunk.normalized:
                accessor["normalized"] = True
            if chunk.minimum is not None:
                accessor["min"], accessor["max"] = list(chunk.minimum), list(chunk.maximum)
            accessors.append(accessor)
        blob = b"".join(parts)
        assert len(blob) % ALIGNMENT == 0 == position % ALIGNMENT
        return accessors, views, blob
