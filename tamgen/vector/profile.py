"""A user's stroke image (``--stroke``) as the outline of its own shape.

The raster draws an image stroke by stretching the image over the stroke:
rows across its width, columns along its length (tamgen/kernels.py), so a
lens-shaped, tapered brush gives lens-shaped, tapered strokes.  A vector
stroke is one filled outline of one opacity, so the image is traced as a
width profile along the stroke:

* at each column the outline is centred on the ink's centre across the
  stroke (a brush that leans to one side keeps leaning);
* its width carries the column's ink at the image's typical coverage (the
  opacity), so every slice of the stroke holds the raster's ink: the taper,
  the swelling and a dry tail narrow the outline as they thin the ink.

The opacity is the image's coverage weighted by itself (``sum c^2 / sum c``):
1 for a solid brush, lower for a soft or grainy one, whose outline is then
correspondingly wider.  Columns and rows are weighted as the raster's
bilinear lookup integrates them (edge rows and columns count half).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ImageProfile:
    """A stroke image as a width profile along the stroke.

    Attributes
    ----------
    along : ndarray (n,)
        Positions along the stroke, -1 (start) .. 1 (end), one per image column.
    centre : ndarray (n,)
        Offset of the ink's centre from the stroke's axis, in stroke widths
        (along the stroke's normal, as the image's rows run).
    half : ndarray (n,)
        Half width of the outline there, in stroke widths.
    coverage : float
        The outline's opacity before the stroke's darkness.
    """

    along: np.ndarray
    centre: np.ndarray
    half: np.ndarray
    coverage: float

    @classmethod
    def from_image(cls, cover: np.ndarray) -> ImageProfile:
        """Trace ``cover`` (rows across the stroke, columns along it; 0..1 coverage)."""
        cover = np.clip(np.asarray(cover, dtype=np.float64), 0.0, 1.0)
        h, w = cover.shape
        rows = np.ones(h)
        cols = np.ones(w)
        rows[[0, -1]] = cols[[0, -1]] = 0.5
        column_ink = rows @ cover  # ink per column, in row spacings
        weighted = (cols * column_ink).sum()
        coverage = float((cols * (rows @ (cover * cover))).sum() / max(weighted, 1e-12))
        coverage = min(max(coverage, 1e-6), 1.0)
        position = np.arange(h) / max(h - 1, 1) - 0.5  # stroke widths across, row 0 first
        centre = (rows * position) @ cover / np.maximum(column_ink, 1e-12)
        half = 0.5 * column_ink / max(h - 1, 1) / coverage
        along = 2.0 * np.arange(w) / max(w - 1, 1) - 1.0
        return cls(along=along, centre=np.where(column_ink > 0, centre, 0.0), half=half,
                   coverage=coverage)

    def mean_ink(self) -> float:
        """Mean coverage of the stroke's rectangle, as the raster integrates it."""
        cols = np.ones(len(self.along))
        cols[[0, -1]] = 0.5
        return float(2.0 * self.coverage * (cols @ self.half) / cols.sum())

    def centre_at(self, along: np.ndarray) -> np.ndarray:
        """The ink's centre (stroke widths) at positions ``along`` (-1 .. 1)."""
        return np.interp(along, self.along, self.centre)

    def half_at(self, along: np.ndarray) -> np.ndarray:
        """The outline's half width (stroke widths) at positions ``along`` (-1 .. 1)."""
        return np.interp(along, self.along, self.half)


def pack_profile(pack) -> ImageProfile | None:
    """The traced stroke image of an image-style pack, None for drawn strokes."""
    params = pack.manifest.get("params") or {}
    if params.get("style") != "image":
        return None
    from ..baking import pack_stroke_image

    return ImageProfile.from_image(pack_stroke_image(pack))
