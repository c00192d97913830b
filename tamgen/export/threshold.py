"""``threshold``: the pack's threshold map (Webb et al. 2002), one channel per level.

Every level ``m`` is ``threshold_mip{m}.png``, a single-channel PNG whose
texel value (as UNORM, 0..1) is the darkness at which that texel turns to
ink (see :mod:`tamgen.threshold`), and ``ink_mip{m}.png``, the darkness the
texel shows once on (8-bit, 255 = full ink: the pack's darkest tone,
inverted).  Bit depth of the threshold levels:

* **16-bit** for every level with more than 256 texels (above 16 px): the
  thresholds of a level are its texels' ranks, so 8 bits would give a 256 px
  level only 256 steps and whole strokes (about 256 texels each) that the
  map orders one after another would switch on at the same darkness;
* **8-bit** for the levels of at most 256 texels (16 px and below), where
  every texel keeps its own step.

``threshold.dds`` holds the threshold chain as one uncompressed 16-bit
single-channel DDS (legacy L16, the bytes of ``R16_UNORM``; 8-bit levels
are widened exactly, value * 257) and ``ink.dds`` the ink chain (L8), both
padded to 1 px with 2x2 box averages like the ``dds`` export (clamp the LOD
to ``real_levels - 1``).

``tam_sampling_threshold.glsl`` samples them: ``tamRampCentre(tamDarkness(I))``
per vertex (through the pack's measured tones, uniform array ``u_tam_tones``),
``tamSampleThresholdInk(thresholds, ink, centre, uv)`` per fragment.  Packing
the two maps as R and G of one RG16 texture (as the previewer does) makes it
one fetch: ``tamSampleThreshold(map, centre, uv)``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from ..errors import TamgenError
from ..pack import Pack
from ..progress import Progress
from ..threshold import DEFAULT_RAMP, cached_threshold
from .dds import PIXEL_FORMAT, PIXEL_FORMAT_16, encode_dds, full_chain, read_dds_file
from .glsl import THRESHOLD_NAME, threshold_snippet
from .manifest import base_manifest, read_manifest, write_manifest

FORMAT = "threshold"
FILE_NAME = "threshold_mip{m}.png"
INK_NAME = "ink_mip{m}.png"
DDS_FILE = "threshold.dds"
INK_DDS_FILE = "ink.dds"
# Levels with at most this many texels fit 8 bits: one step per texel.
MAX_8BIT_TEXELS = 256


def bits_for(size: int) -> int:
    """Bits per texel of a ``size`` px level: 8 when every texel keeps its own step, else 16."""
    return 8 if size * size <= MAX_8BIT_TEXELS else 16


def quantise(level: np.ndarray, bits: int) -> np.ndarray:
    """Thresholds (0..1 floats) as UNORM ``uint8`` or ``uint16``."""
    top = (1 << bits) - 1
    dtype = np.uint8 if bits == 8 else np.uint16
    return np.round(np.clip(level, 0.0, 1.0) * top).astype(dtype)


def _write_png(array: np.ndarray, path: Path) -> None:
    """A single-channel 8- or 16-bit PNG, the same bytes every time."""
    # Pillow infers L from uint8 and I;16 (16-bit greyscale PNG) from uint16.
    Image.fromarray(np.ascontiguousarray(array)).save(
        path, format="PNG", optimize=False, compress_level=6)


def write_into(pack: Pack, folder: Path, progress: Progress) -> dict[str, Any]:
    """Derive the threshold map and write PNGs, DDS, manifest and GLSL into ``folder``.

    Raises
    ------
    PackError
        When the pack's tones do not nest (no threshold map exists).
    """
    tmap = cached_threshold(pack)
    files, chain16, ink_chain = [], [], []
    for m, level in enumerate(tmap.levels):
        bits = bits_for(level.shape[0])
        texels = quantise(level, bits)
        ink = quantise(tmap.ink[m], 8)
        name, ink_name = FILE_NAME.format(m=m), INK_NAME.format(m=m)
        _write_png(texels, folder / name)
        _write_png(ink, folder / ink_name)
        files.append({"level": m, "file": name, "ink_file": ink_name,
                      "size": int(level.shape[0]), "bits": bits, "ink_bits": 8})
        chain16.append(texels.astype(np.uint16) * 257 if bits == 8 else texels)
        ink_chain.append(ink)
        progress.update(1)
    chain = full_chain(chain16)
    (folder / DDS_FILE).write_bytes(encode_dds(chain))
    (folder / INK_DDS_FILE).write_bytes(encode_dds(full_chain(ink_chain)))
    progress.update(1)
    manifest = base_manifest(pack, FORMAT)
    manifest["files"] = files
    manifest["bit_depth_note"] = (
        "16-bit PNG for levels of more than 256 texels: their thresholds are texel ranks, and "
        "8 bits would switch whole strokes on together; 8-bit for levels of at most 256 texels "
        "(16 px and below), where every texel keeps its own step. Read values as UNORM "
        "(value / 255 or value / 65535)")
    manifest["dds"] = {
        "file": DDS_FILE, "pixel_format": PIXEL_FORMAT_16, "ink_file": INK_DDS_FILE,
        "ink_pixel_format": PIXEL_FORMAT, "mip_levels_in_file": len(chain),
        "real_levels": pack.n_levels,
        "padding_note": ("levels from real_levels on are 2x2 box averages down to 1x1 for "
                         "loaders that need a full chain (Godot); clamp the LOD to "
                         "real_levels - 1 so they are never sampled")}
    manifest["threshold"] = {
        "meaning": ("threshold texel = the darkness (0 = paper, 1 = full ink) at which the "
                    "texel turns on; ink texel = the darkness it then shows (the pack's darkest "
                    "tone). Thresholds spread the ink evenly, so turning on every texel below "
                    "darkness D gives mean darkness D, up to the darkest tone"),
        "sampling": ("LINEAR_MIPMAP_LINEAR, REPEAT, linear data (no sRGB) for both maps; "
                     "darkness = clamp((s - threshold) / u_tam_ramp, 0, 1) * ink, with s = "
                     "tamRampCentre(D) placing the soft ramp so the mean stays D; pack the two "
                     "maps as R and G of one texture for one fetch per pixel"),
        "u_tam_ramp": DEFAULT_RAMP,
        "source": "derived from the pack's nested tones (Webb, Praun, Finkelstein, Hoppe 2002)",
    }
    manifest["layout"] = ("two single-channel textures: files[m].file (or mip m of "
                          "threshold.dds) is mip level m of the threshold map, files[m].ink_file "
                          "(or mip m of ink.dds) of the ink map")
    write_manifest(manifest, folder, (THRESHOLD_NAME, threshold_snippet(pack.n_tones)))
    return manifest


def n_files(pack: Pack) -> int:
    """Number of images :func:`write_into` writes (for the progress bar)."""
    return pack.n_levels + 1  # the level images, then the DDS files


def _read_png(path: Path) -> np.ndarray:
    try:
        with Image.open(path) as im:
            im.load()
            if im.mode == "L":
                return np.asarray(im, dtype=np.uint8).copy()
            return np.asarray(im, dtype=np.uint16).copy()
    except (OSError, SyntaxError, ValueError) as exc:
        raise TamgenError(f"{path} is not a readable PNG ({exc}); re-run `tamgen export`") from None


def read_threshold(path: str | os.PathLike) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Read a ``threshold`` export's PNGs back, finest level first.

    Parameters
    ----------
    path : path-like
        The export folder.

    Returns
    -------
    (list of ndarray, list of ndarray)
        The thresholds and the ink values of every level: ``float64``
        (size_m, size_m) arrays of UNORM values in 0..1.
    """
    path = Path(path)
    manifest = read_manifest(path, expect=FORMAT)
    thresholds, ink = [], []
    for entry in manifest["files"]:
        texels = _read_png(path / entry["file"])
        thresholds.append(texels.astype(np.float64) / ((1 << int(entry["bits"])) - 1))
        ink.append(_read_png(path / entry["ink_file"]).astype(np.float64) / 255.0)
    return thresholds, ink


def read_threshold_dds(path: str | os.PathLike) -> list[np.ndarray]:
    """The real levels of ``threshold.dds`` in an export folder, as float thresholds."""
    path = Path(path)
    manifest = read_manifest(path, expect=FORMAT)
    levels = read_dds_file(path / manifest["dds"]["file"])[:int(manifest["dds"]["real_levels"])]
    return [lv.astype(np.float64) / 65535.0 for lv in levels]
