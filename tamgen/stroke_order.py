"""The order in which a threshold TAM's strokes appear between two tones.

Between two tones of a threshold map (:mod:`tamgen.threshold`) the strokes
the darker tone adds turn on one after another.  Every prefix of that
order is a tone a renderer shows: a flat face lit between two tones shows
exactly such a prefix.  If the prefix clumps, the face reads as uneven even
though the two tones themselves are even.

:class:`EvenOrder` orders the strokes greedily, as void-and-cluster orders
dither thresholds: the next strokes are those lying where the ink already on
(older tones and the strokes placed so far), blurred, is lightest.  Strokes are
compared on a coarse grid of cells with a Gaussian blur of a few cells, the
scale at which a viewer judges evenness.  To keep the cost near linear, each
round places, all at once, every stroke among the best quarter that is also
the best of its neighbourhood (no better candidate within the blur's reach),
then blurs again: about a dozen rounds per tone instead of one per stroke,
and as even as strict greedy order measured on the bundled packs.

The rounds run compiled (:func:`tamgen.threshold_kernels.order_tone`).  The
sums are float64 in a fixed order (no fastmath) and ties are broken by stroke
number: the same images give the same order.
"""

from __future__ import annotations

import functools

import numpy as np

# Evenness is judged over about this many texels (a viewer's ~10 px at 1:1).
BLUR_TEXELS = 8.0
# Cells across the tile at most.
MAX_GRID = 128
# Each round places at most this share of the strokes still waiting.
ROUND_SHARE = 0.25


@functools.lru_cache(maxsize=8)
def _cells(size: int) -> np.ndarray:
    """Grid cell of every texel of a ``size`` tile, raster order (shared: never modified)."""
    cell = _cell_size(size)
    grid = -(-size // cell)
    rows, cols = np.indices((size, size))
    out = np.ascontiguousarray(((rows // cell) * grid + cols // cell).ravel(), dtype=np.int64)
    return out


def _cell_size(size: int) -> int:
    """Texels per grid cell: four on the usual tiles (finer on tiny levels), and
    at most 128 cells across, which keeps large tiles' rounds cheap."""
    return max(4 if size >= 128 else (2 if size >= 32 else 1), -(-size // MAX_GRID))


class EvenOrder:
    """Orders the strokes of a level's tones, lightest tone first.

    Parameters
    ----------
    ink : ndarray float (size, size)
        Darkness each texel adds once on.  Not modified.
    older : ndarray float (size, size), optional
        Darkness already on the paper (the lighter tone's image), which the
        first strokes are placed around.  Not modified.

    Call :meth:`tone` once per group of strokes, in order: the strokes of each
    call are placed around ``older`` and the ink of every earlier call's strokes.
    """

    def __init__(self, ink: np.ndarray, older: np.ndarray | None = None) -> None:
        size = ink.shape[0]
        cell = _cell_size(size)
        self.grid = -(-size // cell)
        self.sigma = max(min(BLUR_TEXELS, size / 16.0) / cell, 0.5)
        self.reach = int(np.ceil(self.sigma))
        self._cell = _cells(size)
        self._ink = np.array(ink, dtype=np.float64).ravel()
        self._covered = np.zeros(self.grid * self.grid)
        if older is not None:
            # Summed texel by texel in raster order: the same bits every run.
            self._covered += np.bincount(self._cell, weights=np.asarray(
                older, dtype=np.float64).ravel(), minlength=self.grid * self.grid)
        # The Gaussian truncated at three sigma, as scipy.ndimage.gaussian_filter builds it.
        radius = int(3.0 * self.sigma + 0.5)
        x = np.arange(-radius, radius + 1, dtype=np.float64)
        weights = np.exp(-0.5 / (self.sigma * self.sigma) * x * x)
        self._weights = weights / weights.sum()

    def tone(self, labels: np.ndarray, n: int) -> np.ndarray:
        """Order of this tone's strokes ``1..n`` in [0, 1), every prefix spread evenly.

        Parameters
        ----------
        labels : ndarray of int (size, size)
            Stroke number of every texel turning on in this tone, 0 elsewhere.
            Not modified.
        n : int
            Number of strokes.

        Returns
        -------
        ndarray float64 (n + 1,)
            ``order[k]`` for stroke ``k`` (index 0 unused, 0.0): ``position / n``.
        """
        from . import threshold_kernels as kernels

        labels = np.ascontiguousarray(labels, dtype=np.int64)
        # Adds this tone's ink to self._covered, for the tones after it.
        return kernels.order_tone(labels, int(n), self._cell, self._ink, self._covered,
                                  self.grid, self._weights, self.reach, ROUND_SHARE)
