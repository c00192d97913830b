"""``threshold``: the pack's threshold map (after Webb et al. 2002) as a 2D texture array.

What the previewer and the web viewer sample (:func:`tamgen.threshold.tone_layers`,
``shaders/tam_threshold.glsl``), for engines: a 2D array texture of one layer
per tone, 16-bit RGBA UNORM, whose mip levels are the pack's levels.  Layer
``k`` is the interval from tone ``k - 1`` (blank paper for ``k = 0``) to tone
``k``: R = the lighter tone's image, G = the darker tone's image (1 = paper),
B and A = the start and end of the span of the interval in which the
texel's stroke turns on.  At each tone of the pack a renderer draws that
tone's image exactly; between two tones the darker tone's strokes appear
whole, one after another.

* ``threshold_mip{m}.png``: level ``m`` of every layer, 16-bit RGBA PNG, the
  layers side by side as a strip (layer ``k`` at column ``k``, wrapping into
  a grid beyond 8192 px like the ``array`` export): Unity imports it as a
  Texture2DArray with Columns = N, Godot with slices/horizontal = N.  16 bits:
  a 1024 px level has thousands of strokes per interval, each with its own
  span, and the tone values (8-bit in the pack) are widened exactly
  (``value * 257``).
* ``threshold.dds``: the same array as one uncompressed DX10 DDS
  (``R16G16B16A16_UNORM``, array size N), every layer's chain padded to 1 px
  with 2x2 box averages (clamp the LOD to ``real_levels - 1``).
* ``tam_sampling_threshold.glsl``: ``tamToneIndex(tamDarkness(I))`` per vertex
  (through the pack's measured tones, uniform array ``u_tam_tones``),
  ``tamSampleTone(layers, tone, uv)`` per fragment.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TamgenError
from ..pack import Pack
from ..progress import Progress
from ..threshold import cached_threshold
from .array import grid_shape
from .dds import PIXEL_FORMAT_RGBA16_ARRAY, decode_dds_array, encode_dds_array, full_chain_rgba
from .glsl import THRESHOLD_NAME, threshold_snippet
from .manifest import base_manifest, read_manifest, write_manifest
from .png16 import decode_png16, encode_rgba16

FORMAT = "threshold"
FILE_NAME = "threshold_mip{m}.png"
DDS_FILE = "threshold.dds"


def strip(layers: np.ndarray, columns: int, rows: int) -> np.ndarray:
    """The layers of one level (tones, s, s, 4) as one (rows s, columns s, 4) image."""
    n, size = layers.shape[0], layers.shape[1]
    image = np.zeros((rows * size, columns * size, 4), dtype=np.uint16)
    for k in range(n):
        r, c = divmod(k, columns)
        image[r * size:(r + 1) * size, c * size:(c + 1) * size] = layers[k]
    return image


def write_into(pack: Pack, folder: Path, progress: Progress) -> dict[str, Any]:
    """Derive the threshold map and write the PNGs, the DDS, manifest and GLSL into ``folder``.

    Raises
    ------
    PackError
        When the pack's tones do not nest (no threshold map exists).
    """
    tmap = cached_threshold(pack)
    columns, rows = grid_shape(pack.n_tones, pack.sizes[0])
    files, chains = [], [[] for _ in range(pack.n_tones)]
    for m in range(pack.n_levels):
        layers = tmap.layers(m)
        name = FILE_NAME.format(m=m)
        (folder / name).write_bytes(encode_rgba16(strip(layers, columns, rows)))
        files.append({"level": m, "file": name, "tile": pack.sizes[m],
                      "width": columns * pack.sizes[m], "height": rows * pack.sizes[m],
                      "bits": 16})
        for k in range(pack.n_tones):
            chains[k].append(layers[k])
        progress.update(1)
    (folder / DDS_FILE).write_bytes(encode_dds_array([full_chain_rgba(c) for c in chains]))
    progress.update(1)
    manifest = base_manifest(pack, FORMAT)
    manifest["files"] = files
    manifest["slices"] = {
        "count": pack.n_tones, "columns": columns, "rows": rows,
        "order": "left to right, then top to bottom; slice k = interval k (tone k-1 to tone k)",
        "unity": f"Texture Shape 2D Array, Columns {columns}, Rows {rows}, sRGB off, "
                 "16 bits per channel",
        "godot": f"Texture2DArray, slices/horizontal {columns}, slices/vertical {rows}",
    }
    manifest["dds"] = {
        "file": DDS_FILE, "pixel_format": PIXEL_FORMAT_RGBA16_ARRAY,
        "array_size": pack.n_tones, "mip_levels_in_file": len(full_chain_rgba(chains[0])),
        "real_levels": pack.n_levels,
        "padding_note": ("levels from real_levels on are 2x2 box averages down to 1x1 for "
                         "loaders that need a full chain (Godot); clamp the LOD to "
                         "real_levels - 1 so they are never sampled")}
    manifest["threshold"] = {
        "meaning": ("slice k, as 16-bit UNORM: R = tone k-1 (1 = paper; blank paper for k = 0), "
                    "G = tone k, B and A = start and end of the span of the interval (0..1) in "
                    "which the texel's stroke turns on; the spans of an interval's strokes "
                    "tile 0..1 in an order spread evenly over the tile"),
        "sampling": ("tone = tamToneIndex(D) in [-1, N-1]; slice = clamp(ceil(tone), 0, N-1), "
                     "f = tone - slice + 1; paper = mix(R, G, clamp((f - B) / (A - B), 0, 1)) "
                     "(tamSampleTone); LINEAR_MIPMAP_LINEAR, REPEAT, linear data (no sRGB)"),
        "strokes_per_interval": tmap.strokes,
        "strokes_from": tmap.source,
        "source": "derived from the pack's nested tones and strokes (after Webb, Praun, "
                  "Finkelstein, Hoppe 2002)",
    }
    manifest["layout"] = ("a 2D texture array of N slices: cut files[m].file into columns x rows "
                          "tiles of files[m].tile pixels, tile (row, column) is mip m of slice "
                          "row * columns + column; or load threshold.dds as the whole array")
    write_manifest(manifest, folder, (THRESHOLD_NAME, threshold_snippet(pack.n_tones)))
    return manifest


def n_files(pack: Pack) -> int:
    """Number of images :func:`write_into` writes (for the progress bar)."""
    return pack.n_levels + 1  # the level images, then the DDS


def _read_png16(path: Path) -> np.ndarray:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TamgenError(f"cannot read {path} ({exc.strerror or exc})") from None
    try:
        image = decode_png16(data)
    except TamgenError as exc:
        raise TamgenError(f"{path}: {exc}; re-run `tamgen export`") from None
    if image.shape[2] != 4:
        raise TamgenError(f"{path} is not RGBA; re-run `tamgen export`")
    return image


def read_threshold(path: str | os.PathLike) -> list[np.ndarray]:
    """Read a ``threshold`` export's PNGs back, finest level first.

    Parameters
    ----------
    path : path-like
        The export folder.

    Returns
    -------
    list of ndarray
        ``uint16`` (tones, size_m, size_m, 4) layers of every level, as
        :func:`tamgen.threshold.tone_layers` gives them.
    """
    path = Path(path)
    manifest = read_manifest(path, expect=FORMAT)
    slices = manifest["slices"]
    out = []
    for entry in manifest["files"]:
        image, size = _read_png16(path / entry["file"]), int(entry["tile"])
        cells = [divmod(k, slices["columns"]) for k in range(slices["count"])]
        out.append(np.stack([image[r * size:(r + 1) * size, c * size:(c + 1) * size]
                             for r, c in cells]))
    return out


def read_threshold_dds(path: str | os.PathLike) -> list[np.ndarray]:
    """The real levels of ``threshold.dds`` in an export folder, as :func:`read_threshold`."""
    path = Path(path)
    manifest = read_manifest(path, expect=FORMAT)
    try:
        data = (path / manifest["dds"]["file"]).read_bytes()
    except OSError as exc:
        raise TamgenError(f"cannot read {path / manifest['dds']['file']} "
                          f"({exc.strerror or exc})") from None
    layers = decode_dds_array(data)
    real = int(manifest["dds"]["real_levels"])
    return [np.stack([chain[m] for chain in layers]) for m in range(real)]
