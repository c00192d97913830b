"""Colours given as ``#RRGGBB``, a CSS name or an (r, g, b) triple."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tamgen.errors import InputNotFoundError

from .errors import RenderError

RGB = tuple[int, int, int]
# A --ramp value ending in one of these is a file name, never a colour.
_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".gif", ".bmp", ".tif", ".tiff", ".webp")
ColorLike = str | Sequence[int]


def parse_color(value: ColorLike) -> RGB:
    """Parse one colour to 0..255 integers.

    Parameters
    ----------
    value : str or sequence of int
        ``#RRGGBB``, ``#RGB``, a CSS colour name (as Pillow's ImageColor
        knows them) or three integers 0..255.

    Returns
    -------
    tuple of int
    """
    if isinstance(value, str):
        from PIL import ImageColor

        try:
            rgb = ImageColor.getrgb(value.strip())
        except ValueError:
            raise RenderError(f"unknown colour {value!r}; use #RRGGBB or a CSS name such as "
                              "'black' or 'steelblue'") from None
        return int(rgb[0]), int(rgb[1]), int(rgb[2])
    arr = np.asarray(value)
    if arr.shape != (3,) or not np.all((arr >= 0) & (arr <= 255)):
        raise RenderError(f"colour {value!r} is not three values in 0..255")
    return int(arr[0]), int(arr[1]), int(arr[2])


def parse_ramp(value: str | os.PathLike | Sequence[ColorLike] | np.ndarray) -> np.ndarray:
    """A cartoon ramp as (n, 3) uint8, **shadow first**: one order for every form.

    A colour list reads as a ramp image does, left to right: from the deepest
    shadow to fully lit, like a 1D texture indexed by light intensity (and
    like the ramps of toon shaders in engines and DCC tools).

    Parameters
    ----------
    value : str, path-like, sequence of colours or ndarray
        ``"C1,C2,..."`` or a list of colours (shadow to lit), an (n, 3) array
        (shadow to lit), or a ramp image file whose middle row runs from shadow
        (left) to lit (right).

    Returns
    -------
    ndarray (n, 3) uint8
    """
    if isinstance(value, np.ndarray):
        arr = np.asarray(value)
        if arr.ndim != 2 or arr.shape[1] != 3 or len(arr) < 2:
            raise RenderError("a ramp array must have shape (n >= 2, 3)")
        return arr.astype(np.uint8)
    if isinstance(value, os.PathLike) or (isinstance(value, str) and Path(value).is_file()):
        from PIL import Image

        try:
            with Image.open(value) as im:
                rgb = np.asarray(im.convert("RGB"))
        except OSError as exc:
            raise RenderError(f"cannot read ramp image {value} ({exc})") from None
        row = rgb[rgb.shape[0] // 2]
        if len(row) < 2:
            raise RenderError(f"ramp image {value} is narrower than 2 pixels")
        return row.copy()
    if isinstance(value, str) and "," not in value and (
            Path(value).suffix.lower() in _IMAGE_SUFFIXES or os.sep in value):
        raise InputNotFoundError(f"ramp image {value} does not exist; give an image file, or "
                                 "colours shadow first such as '#805020,#f0c080'")
    parts = value.split(",") if isinstance(value, str) else list(value)
    colors = [parse_color(p) for p in parts if not (isinstance(p, str) and not p.strip())]
    if len(colors) < 2:
        raise RenderError("a ramp needs at least 2 colours, shadow first: e.g. "
                          "'#805020,#f0c080'")
    return np.array(colors, dtype=np.uint8)
