"""A minimal binary glTF 2.0 (``.glb``) builder: one buffer, views, accessors, images.

Only what tamgen writes: little-endian arrays laid out back to back in the
one binary chunk, each view 4-byte aligned (the spec's requirement for
float and 32-bit accessors), accessors with exact ``min``/``max`` where the
spec asks for them (``POSITION``), PNG images stored in views.  The JSON is
written with sorted keys so the same asset gives the same bytes.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

GLB_MAGIC = b"glTF"
GLB_VERSION = 2
_JSON_CHUNK = 0x4E4F534A  # "JSON"
_BIN_CHUNK = 0x004E4942   # "BIN\0"
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
_COMPONENT = {np.dtype("<f4"): 5126, np.dtype("<u4"): 5125, np.dtype("<u2"): 5123,
              np.dtype("<u1"): 5121}
_TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}


class GlbBuilder:
    """Collects views, accessors and images into one buffer; :meth:`glb` writes the file."""

    def __init__(self) -> None:
        self._chunks: list[bytes] = []
        self._length = 0
        self.buffer_views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []
        self.images: list[dict[str, Any]] = []

    def view(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        """Append ``data`` as a buffer view (4-byte aligned); its index."""
        pad = (-self._length) % 4
        if pad:
            self._chunks.append(b"\0" * pad)
            self._length += pad
        view: dict[str, Any] = {"buffer": 0, "byteOffset": self._length, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        if stride is not None:
            view["byteStride"] = stride
        self._chunks.append(bytes(data))
        self._length += len(data)
        self.buffer_views.append(view)
        return len(self.buffer_views) - 1

    def accessor(self, array: np.ndarray, *, target: int | None = ARRAY_BUFFER,
                 bounds: bool = False, view: int | None = None, offset: int = 0,
                 count: int | None = None) -> int:
        """An accessor of ``array`` (n,) or (n, k) in its own view (or rows of ``view``)."""
        a = np.asarray(array)
        dtype = a.dtype.newbyteorder("<")
        if dtype not in _COMPONENT:
            raise TypeError(f"no glTF component type for {a.dtype}")
        width = 1 if a.ndim == 1 else a.shape[1]
        if view is None:
            view = self.view(np.ascontiguousarray(a, dtype=dtype).tobytes(), target)
        acc: dict[str, Any] = {"bufferView": view, "componentType": _COMPONENT[dtype],
                               "count": int(len(a) if count is None else count),
                               "type": _TYPE[width]}
        if offset:
            acc["byteOffset"] = int(offset)
        if bounds:
            rows = a.reshape(len(a), width)
            acc["min"] = [_number(v) for v in rows.min(axis=0)]
            acc["max"] = [_number(v) for v in rows.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def image(self, png: bytes, name: str) -> int:
        """A PNG image stored in the buffer; its index."""
        self.images.append({"bufferView": self.view(png), "mimeType": "image/png",
                            "name": name})
        return len(self.images) - 1

    def glb(self, document: dict[str, Any]) -> bytes:
        """The ``.glb`` file: ``document`` plus the builder's buffer, views, accessors, images."""
        doc = dict(document)
        binary = b"".join(self._chunks)
        binary += b"\0" * ((-len(binary)) % 4)
        doc["buffers"] = [{"byteLength": len(binary)}]
        doc["bufferViews"] = self.buffer_views
        doc["accessors"] = self.accessors
        if self.images:
            doc["images"] = self.images
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                          allow_nan=False).encode("utf-8")
        text += b" " * ((-len(text)) % 4)  # the JSON chunk is padded with spaces
        total = 12 + 8 + len(text) + 8 + len(binary)
        return b"".join([
            struct.pack("<4sII", GLB_MAGIC, GLB_VERSION, total),
            struct.pack("<II", len(text), _JSON_CHUNK), text,
            struct.pack("<II", len(binary), _BIN_CHUNK), binary,
        ])


def _number(v: Any) -> float | int:
    if isinstance(v, np.floating):
        return float(v)
    return int(v)


def read_glb(data: bytes) -> tuple[dict[str, Any], bytes]:
    """(the JSON document, the binary chunk) of a ``.glb`` file's bytes.

    Raises
    ------
    ValueError
        When ``data`` is not a binary glTF 2.0 file.
    """
    if len(data) < 20 or data[:4] != GLB_MAGIC:
        raise ValueError("not a binary glTF file (no glTF header)")
    _, version, total = struct.unpack_from("<4sII", data, 0)
    if version != GLB_VERSION or total > len(data):
        raise ValueError(f"binary glTF version {version} of {total} bytes is not readable")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != _JSON_CHUNK:
        raise ValueError("the first chunk of a binary glTF file must be its JSON")
    doc = json.loads(data[20:20 + length].decode("utf-8"))
    binary = b""
    at = 20 + length
    if at + 8 <= total:
        blen, bkind = struct.unpack_from("<II", data, at)
        if bkind == _BIN_CHUNK:
            binary = data[at + 8:at + 8 + blen]
    return doc, binary


def view_bytes(doc: dict[str, Any], binary: bytes, index: int) -> bytes:
    """The bytes of buffer view ``index``."""
    view = doc["bufferViews"][index]
    start = int(view.get("byteOffset", 0))
    return binary[start:start + int(view["byteLength"])]


def accessor_array(doc: dict[str, Any], binary: bytes, index: int) -> np.ndarray:
    """Accessor ``index`` as a numpy array (n,) or (n, k) (tightly packed views only)."""
    acc = doc["accessors"][index]
    dtype = {v: k for k, v in _COMPONENT.items()}[acc["componentType"]]
    width = {v: k for k, v in _TYPE.items()}[acc["type"]]
    raw = view_bytes(doc, binary, acc["bufferView"])
    start = int(acc.get("byteOffset", 0))
    a = np.frombuffer(raw, dtype=dtype, count=acc["count"] * width, offset=start)
    return a if width == 1 else a.reshape(acc["count"], width)
