"""``dds``: one uncompressed 8-bit DDS per tone holding the generator's own mip chain.

No maintained Python library writes DDS files with explicit mip levels
(Pillow writes DDS, but always with a mip count of 0), so this module writes
the format from Microsoft's DDS specification: the ``"DDS "`` magic, a
124-byte ``DDS_HEADER`` with ``DDSD_MIPMAPCOUNT`` and
``DDSCAPS_COMPLEX | DDSCAPS_MIPMAP``, and the levels finest first, each
``size`` rows of ``pitch = size`` bytes.

Pixel format: legacy ``D3DFMT_L8`` (``DDPF_LUMINANCE``, 8 bits, R mask 0xFF),
the header DirectXTex itself writes for ``DXGI_FORMAT_R8_UNORM``. Godot 4
reads it as ``FORMAT_L8``, Unity imports it as a single-channel texture and
Pillow opens it as mode ``"L"`` (Pillow does not read the DX10 ``R8_UNORM``
header, and the independent reader is what the tests check against).

The pack's chain stops at its coarsest drawing (e.g. 8 px). DDS and
Direct3D accept a short chain, but Godot's DDS loader rebuilds the image
as if the chain were complete and rejects a short one, so by default the
tail down to 1 px is padded: each padded level is the 2x2 box average of
the level above it, starting from the pack's coarsest real level. The
manifest lists which levels are real; clamp the LOD to ``levels - 1`` to
never sample the padding.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TamgenError
from ..pack import Pack
from ..progress import Progress
from .glsl import DDS_NAME, dds_snippet
from .manifest import base_manifest, read_manifest, write_manifest

FORMAT = "dds"
FILE_NAME = "tone{t}.dds"

DDS_MAGIC = b"DDS "
HEADER_SIZE = 124
PIXELFORMAT_SIZE = 32
DDSD_CAPS = 0x1
DDSD_HEIGHT = 0x2
DDSD_WIDTH = 0x4
DDSD_PITCH = 0x8
DDSD_PIXELFORMAT = 0x1000
DDSD_MIPMAPCOUNT = 0x20000
DDPF_ALPHAPIXELS = 0x1
DDPF_FOURCC = 0x4
DDPF_RGB = 0x40
DDPF_LUMINANCE = 0x20000
DDSCAPS_COMPLEX = 0x8
DDSCAPS_TEXTURE = 0x1000
DDSCAPS_MIPMAP = 0x400000

PIXEL_FORMAT = ("L8: legacy D3DFMT_L8 header (DDPF_LUMINANCE, 8 bits, R mask 0xFF), "
                "the same bytes as DXGI_FORMAT_R8_UNORM; one channel, linear")
PIXEL_FORMAT_16 = ("L16: legacy D3DFMT_L16 header (DDPF_LUMINANCE, 16 bits, R mask 0xFFFF), "
                   "the header DirectXTex writes for DXGI_FORMAT_R16_UNORM; one channel, "
                   "little-endian, linear")
_MASKS = {1: 0xFF, 2: 0xFFFF}


def downsample(image: np.ndarray) -> np.ndarray:
    """2x2 box average, rounded, of a (2n, 2n) ``uint8``/``uint16`` image (only for padding)."""
    h, w = image.shape
    if h % 2 or w % 2:
        raise ValueError(f"cannot halve a {w}x{h} level")
    blocks = image.astype(np.uint32).reshape(h // 2, 2, w // 2, 2)
    return ((blocks.sum(axis=(1, 3)) + 2) // 4).astype(image.dtype)


def full_chain(levels: list[np.ndarray]) -> list[np.ndarray]:
    """``levels`` extended down to 1x1 by :func:`downsample` of the coarsest level."""
    chain = list(levels)
    while min(chain[-1].shape) > 1:
        chain.append(downsample(chain[-1]))
    return chain


def encode_dds(levels: list[np.ndarray]) -> bytes:
    """Encode a mip chain as an uncompressed L8 (or L16) DDS file.

    Parameters
    ----------
    levels : list of ndarray
        ``uint8`` (L8) or ``uint16`` (L16) (h, w) arrays of one type, finest
        first, each half the size of the one above (any count: a short chain
        is legal DDS).

    Returns
    -------
    bytes
        The whole file.
    """
    if not levels:
        raise ValueError("a DDS needs at least one level")
    height, width = levels[0].shape
    dtype = levels[0].dtype if levels[0].dtype in (np.uint8, np.uint16) else np.dtype(np.uint8)
    for m, level in enumerate(levels):
        expect = (max(1, height >> m), max(1, width >> m))
        if level.shape != expect or level.dtype != dtype:
            raise ValueError(f"level {m} is {level.dtype} {level.shape}, expected {dtype} "
                             f"{expect}")
    size = dtype.itemsize
    count = len(levels)
    flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT | DDSD_PITCH
    caps = DDSCAPS_TEXTURE
    if count > 1:
        flags |= DDSD_MIPMAPCOUNT
        caps |= DDSCAPS_COMPLEX | DDSCAPS_MIPMAP
    pitch = width * size  # (width * bits + 7) // 8
    pixel_format = struct.pack("<8I", PIXELFORMAT_SIZE, DDPF_LUMINANCE, 0, 8 * size,
                               _MASKS[size], 0, 0, 0)
    header = (struct.pack("<7I", HEADER_SIZE, flags, height, width, pitch, 0, count)
              + bytes(4 * 11) + pixel_format + struct.pack("<5I", caps, 0, 0, 0, 0))
    assert len(header) == HEADER_SIZE
    return DDS_MAGIC + header + b"".join(np.ascontiguousarray(lv, dtype=dtype.newbyteorder("<"))
                                         .tobytes() for lv in levels)


def decode_dds(data: bytes) -> list[np.ndarray]:
    """Parse an uncompressed 8- or 16-bit single-channel DDS into its mip levels.

    Parameters
    ----------
    data : bytes
        The file contents.

    Returns
    -------
    list of ndarray
        ``uint8`` (8-bit) or ``uint16`` (16-bit) (h, w) arrays, finest first, as
        many as the header's mip count.

    Raises
    ------
    TamgenError
        When the file is not a DDS this reader understands, or is truncated.
    """
    if len(data) < 4 + HEADER_SIZE or data[:4] != DDS_MAGIC:
        raise TamgenError("not a DDS file (bad magic or short header)")
    size, flags, height, width, pitch, _depth, count = struct.unpack_from("<7I", data, 4)
    pf_size, pf_flags, fourcc, bits, rmask = struct.unpack_from("<5I", data, 4 + 72)
    if size != HEADER_SIZE or pf_size != PIXELFORMAT_SIZE:
        raise TamgenError(f"unsupported DDS header size {size}/{pf_size}")
    size = bits // 8
    if (pf_flags & (DDPF_FOURCC | DDPF_RGB | DDPF_ALPHAPIXELS) or bits not in (8, 16)
            or rmask != _MASKS[size]):
        raise TamgenError(f"unsupported DDS pixel format (flags {pf_flags:#x}, fourcc {fourcc:#x},"
                          f" {bits} bits); this reader takes uncompressed L8/R8 and L16/R16")
    dtype = np.dtype("<u1" if size == 1 else "<u2")
    if not flags & DDSD_MIPMAPCOUNT or count == 0:
        count = 1
    row = pitch // size if flags & DDSD_PITCH and pitch >= width * size else width
    offset = 4 + HEADER_SIZE
    levels = []
    for m in range(count):
        h, w = max(1, height >> m), max(1, width >> m)
        # The header's pitch describes the top level; smaller levels are packed rows.
        stride = row if m == 0 else w
        end = offset + h * stride * size
        if end > len(data):
            raise TamgenError(f"DDS file is truncated at mip level {m}")
        level = np.frombuffer(data, dtype=dtype, count=h * stride, offset=offset)
        levels.append(level.reshape(h, stride)[:, :w].astype(dtype.newbyteorder("=")))
        offset = end
    return levels


DXGI_R16G16B16A16_UNORM = 11
D3D10_RESOURCE_DIMENSION_TEXTURE2D = 3
PIXEL_FORMAT_RGBA16_ARRAY = ("DX10 header, DXGI_FORMAT_R16G16B16A16_UNORM, a 2D texture "
                             "array; four channels, little-endian, linear")


def _downsample_rgba(image: np.ndarray) -> np.ndarray:
    return np.stack([downsample(image[..., c]) for c in range(image.shape[2])], axis=-1)


def encode_dds_array(layers: list[list[np.ndarray]]) -> bytes:
    """Encode a 2D array texture of ``uint16`` RGBA mip chains as an uncompressed DX10 DDS.

    Parameters
    ----------
    layers : list of list of ndarray
        ``layers[k][m]``: level ``m`` of array layer ``k``, ``uint16`` (h, w, 4),
        finest first; every layer has the same chain.  Written layer by layer,
        each with all its levels, as the DDS format orders arrays.
    """
    if not layers or not layers[0]:
        raise ValueError("a DDS array needs at least one layer and one level")
    height, width = layers[0][0].shape[:2]
    count = len(layers[0])
    for k, chain in enumerate(layers):
        for m, level in enumerate(chain):
            expect = (max(1, height >> m), max(1, width >> m), 4)
            if level.shape != expect or level.dtype != np.uint16 or len(chain) != count:
                raise ValueError(f"layer {k} level {m} is {level.dtype} {level.shape}, "
                                 f"expected uint16 {expect}")
    flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT | DDSD_PITCH
    caps = DDSCAPS_TEXTURE
    if count > 1:
        flags |= DDSD_MIPMAPCOUNT
        caps |= DDSCAPS_COMPLEX | DDSCAPS_MIPMAP
    pixel_format = struct.pack("<2I4s5I", PIXELFORMAT_SIZE, DDPF_FOURCC, b"DX10", 0, 0, 0, 0, 0)
    header = (struct.pack("<7I", HEADER_SIZE, flags, height, width, width * 8, 0, count)
              + bytes(4 * 11) + pixel_format + struct.pack("<5I", caps, 0, 0, 0, 0))
    dx10 = struct.pack("<5I", DXGI_R16G16B16A16_UNORM, D3D10_RESOURCE_DIMENSION_TEXTURE2D, 0,
                       len(layers), 0)
    body = b"".join(np.ascontiguousarray(level, dtype="<u2").tobytes()
                    for chain in layers for level in chain)
    return DDS_MAGIC + header + dx10 + body


def full_chain_rgba(levels: list[np.ndarray]) -> list[np.ndarray]:
    """RGBA ``levels`` extended down to 1x1 by 2x2 box averages of the coarsest."""
    chain = list(levels)
    while min(chain[-1].shape[:2]) > 1:
        chain.append(_downsample_rgba(chain[-1]))
    return chain


def decode_dds_array(data: bytes) -> list[list[np.ndarray]]:
    """Parse a DX10 R16G16B16A16_UNORM 2D array DDS into ``layers[k][m]`` (uint16 (h, w, 4)).

    Raises
    ------
    TamgenError
        When the file is not such a DDS, or is truncated.
    """
    if len(data) < 4 + HEADER_SIZE + 20 or data[:4] != DDS_MAGIC:
        raise TamgenError("not a DX10 DDS file (bad magic or short header)")
    _, flags, height, width, _pitch, _depth, count = struct.unpack_from("<7I", data, 4)
    fourcc = data[4 + 80:4 + 84]
    fmt, dim, _, n_layers, _ = struct.unpack_from("<5I", data, 4 + HEADER_SIZE)
    if fourcc != b"DX10" or fmt != DXGI_R16G16B16A16_UNORM or \
            dim != D3D10_RESOURCE_DIMENSION_TEXTURE2D:
        raise TamgenError(f"unsupported DDS (fourcc {fourcc!r}, DXGI format {fmt}); this reader "
                          "takes DX10 R16G16B16A16_UNORM 2D arrays")
    if not flags & DDSD_MIPMAPCOUNT or count == 0:
        count = 1
    offset = 4 + HEADER_SIZE + 20
    layers = []
    for k in range(max(1, n_layers)):
        chain = []
        for m in range(count):
            h, w = max(1, height >> m), max(1, width >> m)
            end = offset + h * w * 8
            if end > len(data):
                raise TamgenError(f"DDS file is truncated at layer {k}, mip level {m}")
            level = np.frombuffer(data, dtype="<u2", count=h * w * 4, offset=offset)
            chain.append(level.reshape(h, w, 4).astype(np.uint16))
            offset = end
        layers.append(chain)
    return layers


def write_into(pack: Pack, folder: Path, progress: Progress,
               pad: bool = True) -> dict[str, Any]:
    """Write one DDS per tone, the manifest and the GLSL snippet into ``folder``.

    Parameters
    ----------
    pack : Pack
        The pack to export.
    folder : Path
        An empty folder.
    progress : Progress
        Advanced once per file.
    pad : bool
        Extend each chain to 1x1 (see the module notes); without it the file
        holds exactly the pack's levels.
    """
    files = []
    count = pack.n_levels
    for t in range(pack.n_tones):
        chain = full_chain(pack.images[t]) if pad else list(pack.images[t])
        count = len(chain)
        name = FILE_NAME.format(t=t)
        (folder / name).write_bytes(encode_dds(chain))
        files.append({"tone": t, "file": name})
        progress.update(1)
    sizes = [max(1, pack.sizes[0] >> m) for m in range(count)]
    manifest = base_manifest(pack, FORMAT)
    manifest["mip_chain"] = {
        "levels": count, "real_levels": pack.n_levels, "complete_to_1px": sizes[-1] == 1,
        "note": ("the first real_levels levels are the generator's own drawings; keep them as "
                 "the texture's mips (the DDS carries them, never regenerate)")}
    manifest["files"] = files
    manifest["pixel_format"] = PIXEL_FORMAT
    manifest["mip_levels_in_file"] = count
    manifest["real_levels"] = pack.n_levels
    manifest["padded_levels"] = [
        {"level": m, "size": sizes[m], "source": f"2x2 box average of level {m - 1}"}
        for m in range(pack.n_levels, count)]
    manifest["padding_note"] = (
        "the padded_levels (every level from real_levels on) exist because Godot's DDS loader "
        "needs a chain down to 1x1; they keep the coarsest real level's mean tone, not its "
        "strokes. "
        "Clamp the LOD to real_levels - 1 (GL_TEXTURE_MAX_LEVEL, sampler max LOD, or "
        "textureLod with a clamped level) so they are never sampled"
        if count > pack.n_levels else "no padding: the file holds exactly the pack's levels")
    manifest["layout"] = ("one DDS per tone (tone t = files[t]); to build a texture array, "
                          "load every file and use layer t = tone t with the file's mip levels")
    write_manifest(manifest, folder, (DDS_NAME, dds_snippet(pack.n_tones)))
    return manifest


def n_files(pack: Pack) -> int:
    """Number of files :func:`write_into` writes (for the progress bar)."""
    return pack.n_tones


def read_dds_file(path: str | os.PathLike) -> list[np.ndarray]:
    """Every mip level stored in one DDS file, finest first (padding included)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TamgenError(f"cannot read {path} ({exc.strerror or exc})") from None
    try:
        return decode_dds(data)
    except TamgenError as exc:
        raise TamgenError(f"{path}: {exc}") from None


def read_dds(path: str | os.PathLike) -> list[list[np.ndarray]]:
    """Read a ``dds`` export back as ``images[t][m]``, the pack's real levels only.

    Parameters
    ----------
    path : path-like
        The export folder.

    Returns
    -------
    list of list of ndarray
        ``uint8`` (size_m, size_m) arrays, tone-major like :attr:`Pack.images`.
    """
    path = Path(path)
    manifest = read_manifest(path, expect=FORMAT)
    real = int(manifest["real_levels"])
    return [read_dds_file(path / f["file"])[:real] for f in manifest["files"]]
