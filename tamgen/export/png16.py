"""16-bit RGBA PNG files, written and read with the standard library.

Pillow reads 16-bit RGBA PNGs only as 8-bit RGBA and cannot write them, so
the ``threshold`` export (16-bit spans, which whole strokes of a 1024 px pack
need) encodes them here after the PNG specification: the signature, an
``IHDR`` of bit depth 16 and colour type 6, one ``IDAT`` of the zlib-deflated
rows (filter type 0, big-endian samples) and ``IEND``.  The reader takes what
the writer writes and any other non-interlaced 16-bit grey, RGB or RGBA PNG
(all five row filters).
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from ..errors import TamgenError

SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # colour type -> samples per pixel


def _chunk(kind: bytes, body: bytes) -> bytes:
    return (struct.pack(">I", len(body)) + kind + body
            + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))


def encode_rgba16(array: np.ndarray) -> bytes:
    """The PNG file of a ``uint16`` (H, W, 4) array, the same bytes every time."""
    if array.ndim != 3 or array.shape[2] != 4 or array.dtype != np.uint16:
        raise ValueError(f"a 16-bit RGBA PNG needs uint16 (H, W, 4), got {array.dtype} "
                         f"{array.shape}")
    height, width = array.shape[:2]
    rows = np.ascontiguousarray(array, dtype=">u2").reshape(height, width * 8 // 2)
    raw = np.zeros((height, 1 + 8 * width), dtype=np.uint8)  # filter byte 0 per row
    raw[:, 1:] = rows.view(np.uint8).reshape(height, 8 * width)
    header = struct.pack(">IIBBBBB", width, height, 16, 6, 0, 0, 0)
    return (SIGNATURE + _chunk(b"IHDR", header)
            + _chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)) + _chunk(b"IEND", b""))


def _unfilter(data: bytes, height: int, stride: int, bpp: int) -> np.ndarray:
    out = np.zeros((height, stride), dtype=np.uint8)
    prior = np.zeros(stride, dtype=np.int32)
    pos = 0
    for y in range(height):
        kind = data[pos]
        line = np.frombuffer(data, dtype=np.uint8, count=stride, offset=pos + 1).astype(np.int32)
        pos += 1 + stride
        if kind == 0:
            row = line
        elif kind == 2:
            row = (line + prior) & 0xFF
        elif kind in (1, 3, 4):
            row = line.copy()
            for x in range(stride):  # left-dependent filters: byte by byte
                left = row[x - bpp] if x >= bpp else 0
                up = prior[x]
                if kind == 1:
                    pred = left
                elif kind == 3:
                    pred = (left + up) >> 1
                else:
                    corner = prior[x - bpp] if x >= bpp else 0
                    p = left + up - corner
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                    pred = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                row[x] = (row[x] + pred) & 0xFF
        else:
            raise TamgenError(f"PNG row {y} has unknown filter type {kind}")
        out[y] = row
        prior = row
    return out


def decode_png16(data: bytes) -> np.ndarray:
    """A non-interlaced 16-bit grey, RGB or RGBA PNG as ``uint16`` (H, W, channels).

    Raises
    ------
    TamgenError
        When the data is not such a PNG, or is truncated.
    """
    if data[:8] != SIGNATURE:
        raise TamgenError("not a PNG file (bad signature)")
    pos, header, idat = 8, None, []
    while pos + 8 <= len(data):
        length, kind = struct.unpack_from(">I4s", data, pos)
        body = data[pos + 8:pos + 8 + length]
        if len(body) != length:
            raise TamgenError("PNG file is truncated")
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None or not idat:
        raise TamgenError("PNG file has no image data")
    width, height, depth, colour, _, _, interlace = header
    if depth != 16 or colour not in _CHANNELS or interlace:
        raise TamgenError(f"PNG is {depth}-bit colour type {colour}"
                          f"{' interlaced' if interlace else ''}; expected 16-bit, not interlaced")
    channels = _CHANNELS[colour]
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as exc:
        raise TamgenError(f"PNG image data is corrupt ({exc})") from None
    stride = 2 * channels * width
    if len(raw) < height * (1 + stride):
        raise TamgenError("PNG image data is truncated")
    rows = _unfilter(raw, height, stride, 2 * channels)
    return rows.view(">u2").reshape(height, width, channels).astype(np.uint16)
