"""A user's stroke image (``generate --stroke scan.png``) read as ink coverage.

Real strokes come scanned or photographed: dark ink on paper that is not
white (grey 222 +- 6 from a flatbed, 246 +- 3 from a phone under good light),
with the stroke somewhere in a larger picture.  Taken as it is, the paper
would be ink.  So the image is cleaned the way one would by hand:

1. the paper is found (Otsu's threshold splits paper from ink; the paper is
   the median of the lighter side) and levelled to white: coverage is
   ``1 - grey / paper``;
2. what is left of the paper's grain is dropped: coverage below the
   threshold (``--stroke-threshold``; by default three of the paper's own
   standard deviations, at least 0.02) is paper;
3. specks (one or two pixels apart from the stroke) are dropped, and the
   image is cropped to the ink's bounding box;
4. a stroke drawn top to bottom is turned to run left to right.

Coverage is kept in 1/255 steps, so the cleaned stroke a pack carries
(``stroke.png``) reads back as exactly the coverage it was drawn with, and
cleaning it again changes nothing.  An image that is already a dark stroke
on pure white is read as before (coverage below 0.02 is paper).
"""

from __future__ import annotations

import contextlib
import io
import os
from dataclasses import dataclass, field

import numpy as np

# A scanned stroke, even a long one at 600 dpi, is far smaller than this; a
# larger image is a mistake or a decompression bomb (a 30000 x 30000 PNG fits
# in 1 MB and decodes to gigabytes).
MAX_STROKE_SIDE = 16384
MAX_STROKE_PIXELS = 16_000_000

MIN_THRESHOLD = 0.02  # coverage below this is paper, on any image
NOISE_SIGMAS = 3.0  # the paper's grain: this many of its deviations
SPECK_PIXELS = 2  # a separate blob this small (and light) is dust, not the stroke
SPECK_SHARE = 0.002  # ... when it holds less than this share of the ink


@dataclass
class StrokeScan:
    """A stroke image read and cleaned.

    Attributes
    ----------
    cover : ndarray float64 (rows, cols)
        Coverage 0..1 in 1/255 steps: rows across the stroke, columns along it.
    paper : float
        The paper's grey (0..255) levelled to white.
    noise : float
        The paper's standard deviation (grey levels).
    threshold : float
        Coverage below which a pixel was taken as paper.
    source_shape : (int, int)
        The image's own height and width.
    notes : list of str
        Warnings for the user (the background is not paper, ...).
    """

    cover: np.ndarray
    paper: float
    noise: float
    threshold: float
    source_shape: tuple[int, int]
    notes: list[str] = field(default_factory=list)

    @property
    def levelled(self) -> bool:
        """Whether the paper was darker than white and was levelled."""
        return self.paper < 254.5


def read_stroke_image(path, data: bytes | None = None,
                      threshold: float | None = None) -> StrokeScan:
    """Read a stroke image (PNG, JPEG, ...) and clean it (see the module doc).

    Parameters
    ----------
    path : path-like or str
        The image; with ``data``, only its name in messages.
    data : bytes, optional
        The image's bytes.
    threshold : float, optional
        Coverage (0..1) below which a pixel is paper; default: from the paper's grain.

    Raises
    ------
    TamgenError
        The file is missing, unreadable, not a regular file, or holds no ink.
    """
    grey = _decode(path, data)
    return clean(grey, str(path), threshold)


def _header_size(path, data: bytes | None) -> tuple[int, int]:
    """The size a PNG's header states (0 x 0 for another format)."""
    from .documents import png_header_size

    if data is None:
        with open(path, "rb") as fh:
            data = fh.read(24)
    return png_header_size(data[:24])


def _decode(path, data: bytes | None) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    from .errors import InputNotFoundError, TamgenError

    if data is None and os.path.exists(path) and not os.path.isfile(path):
        # A FIFO or a device would block the read, or feed it forever.
        raise TamgenError(f"stroke image {path} is not a regular file; give a PNG or JPEG "
                          "of a dark stroke on white")
    try:
        try:
            im = Image.open(path if data is None else io.BytesIO(data))
        except Image.DecompressionBombError:
            im = None  # PIL's own limit: far past ours
        with im or contextlib.nullcontext() as im:
            # The header states the size: refuse a bomb before decoding a pixel of it.
            w, h = im.size if im is not None else _header_size(path, data)
            if im is None or w * h > MAX_STROKE_PIXELS or max(w, h) > MAX_STROKE_SIDE:
                raise TamgenError(f"stroke image {path} is {w}x{h} pixels, more than a "
                                  f"stroke needs (at most {MAX_STROKE_SIDE} px long and "
                                  f"{MAX_STROKE_PIXELS // 1_000_000} megapixels); crop it to "
                                  "the stroke or scale it down")
            im.load()
            if im.mode in ("RGBA", "LA") or (im.mode == "P" and "transparency" in im.info):
                rgba = im.convert("RGBA")
                white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
                im = Image.alpha_composite(white, rgba)
            return np.asarray(im.convert("L"), dtype=np.float64)
    except FileNotFoundError:
        raise InputNotFoundError(f"stroke image {path} does not exist; give a PNG or JPEG of a "
                          "dark stroke on white") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError,
            Image.DecompressionBombError) as exc:
        raise TamgenError(f"stroke image {path} cannot be read ({exc}); give a PNG or JPEG "
                          "of a dark stroke on white") from None


def paper_level(grey: np.ndarray) -> tuple[float, float, float]:
    """(paper grey, its standard deviation, the share of the image that is paper)."""
    flat = grey.ravel()
    if flat.max() - flat.min() < 1.0:
        return float(flat.max()), 0.0, 1.0
    from skimage.filters import threshold_otsu

    split = threshold_otsu(flat)
    paper = flat[flat > split]
    level = float(np.median(paper))
    noise = 1.4826 * float(np.median(np.abs(paper - level)))
    return level, noise, paper.size / flat.size


def clean(grey: np.ndarray, name: str, threshold: float | None = None) -> StrokeScan:
    """Coverage of the stroke in ``grey`` (0..255, dark ink on light paper), cleaned.

    Parameters
    ----------
    grey : ndarray (rows, cols)
        The image in grey levels; not modified.
    name : str
        The image's name in messages.
    threshold : float, optional
        Coverage below which a pixel is paper (default: from the paper's grain).
    """
    from scipy import ndimage

    from .errors import TamgenError

    source_shape = (int(grey.shape[0]), int(grey.shape[1]))
    level, noise, share = paper_level(grey)
    border = np.r_[grey[0], grey[-1], grey[:, 0], grey[:, -1]]
    # A stroke lies on its paper: an image whose edge is nearly all darker than the
    # paper is something else (a light stroke on dark paper, a photo of a surface).
    edge_ink = float((border < level - max(3.0 * noise, 0.02 * level)).mean())
    notes = []
    if level < 128 or share < 0.2 or noise > 0.1 * max(level, 1.0) or edge_ink > 0.75:
        notes.append(f"stroke image {name}: its background does not look like paper (grey "
                     f"{level:.0f} +- {noise:.0f} over {100 * share:.0f}% of it); it is read "
                     "as a dark stroke on light paper, so a light stroke on dark paper or a "
                     "photo of a textured surface comes out wrong: scan it as dark on light, "
                     "or set --stroke-threshold")
    paper = max(level, 1.0)
    # Levelled to whole grey levels, so that stroke.png reads back as exactly this
    # coverage (on white paper: the image's own grey, as it always was).
    levelled = np.minimum(np.rint(grey * (255.0 / paper)), 255.0)
    cover = 1.0 - levelled / 255.0
    if threshold is None:
        threshold = max(MIN_THRESHOLD, NOISE_SIGMAS * noise / paper)
    cover[cover < threshold] = 0.0
    ink = cover > 0
    if not ink.any():
        raise TamgenError(f"stroke image {name} is blank (no ink darker than "
                          f"{100 * threshold:.0f}% over its paper); draw a dark stroke on "
                          "white, or lower --stroke-threshold")
    labels, n = ndimage.label(ink, structure=np.ones((3, 3)))
    if n > 1:
        index = np.arange(1, n + 1)
        area = ndimage.sum_labels(ink, labels, index)
        mass = ndimage.sum_labels(cover, labels, index)
        specks = index[(area <= SPECK_PIXELS) & (mass < SPECK_SHARE * mass.sum())]
        if len(specks) and len(specks) < n:
            cover[np.isin(labels, specks)] = 0.0
    rows = np.flatnonzero(cover.max(axis=1) > 0)
    cols = np.flatnonzero(cover.max(axis=0) > 0)
    cover = cover[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
    if cover.shape[0] > cover.shape[1]:
        cover = cover.T.copy()
    if min(cover.shape) < 2:
        cover = np.pad(cover, 1)
    return StrokeScan(cover=cover, paper=level, noise=noise, threshold=float(threshold),
                      source_shape=source_shape, notes=notes)


def coverage_png(cover: np.ndarray) -> bytes:
    """The coverage as the grey PNG a pack carries (``stroke.png``: ink dark on white).

    A pixel of white paper goes round it: a stroke whose ink fills its crop
    (a solid bar) would otherwise have no paper to find when it is read back,
    and be taken for grey paper itself.  Read back, the border is cropped away.
    """
    from PIL import Image

    buf = io.BytesIO()
    grey = np.rint((1.0 - np.clip(np.pad(cover, 1), 0, 1)) * 255).astype(np.uint8)
    Image.fromarray(grey, mode="L").save(buf, format="PNG")
    return buf.getvalue()
