"""The order in which a threshold TAM's strokes appear between two tones.

Between two tones of a threshold map (:mod:`tamgen.threshold`) the new
strokes of the darker tone turn on one after another.  Every prefix of that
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

The sums are float64 in a fixed order (bincounts, sparse products, separable
filters) and ties are broken by stroke number: the same images give the same
order.
"""

from __future__ import annotations

import numpy as np

# Evenness is judged over about this many texels (a viewer's ~10 px at 1:1).
BLUR_TEXELS = 8.0
# Cells across the tile at most.
MAX_GRID = 128
# Each round places at most this share of the strokes still waiting.
ROUND_SHARE = 0.25


def _cell_size(size: int) -> int:
    """Texels per grid cell: four on the usual tiles (finer on tiny levels), and
    at most 128 cells across, which keeps large tiles' rounds cheap."""
    return max(4 if size >= 128 else (2 if size >= 32 else 1), -(-size // MAX_GRID))


class EvenOrder:
    """Orders the strokes of a level's tones, lightest tone first.

    Parameters
    ----------
    ink : ndarray float (size, size)
        Darkness each texel shows once on.  Not modified.

    Call :meth:`tone` once per tone, in order: the strokes of each tone are
    placed around the ink of every earlier tone's texels.
    """

    def __init__(self, ink: np.ndarray) -> None:
        size = ink.shape[0]
        cell = _cell_size(size)
        self.grid = -(-size // cell)
        self.sigma = max(min(BLUR_TEXELS, size / 16.0) / cell, 0.5)
        self.reach = int(np.ceil(self.sigma))
        rows, cols = np.indices(ink.shape)
        self._cell = ((rows // cell) * self.grid + cols // cell).ravel()
        self._ink = np.asarray(ink, dtype=np.float64).ravel()
        self._covered = np.zeros(self.grid * self.grid)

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
        from scipy import sparse

        flat = np.flatnonzero(labels)
        cells = self.grid * self.grid
        older = self._covered
        self._covered = older + np.bincount(self._cell[flat], weights=self._ink[flat],
                                            minlength=cells)
        order = np.zeros(n + 1)
        if n == 0:
            return order
        stroke = labels.ravel()[flat].astype(np.int64) - 1
        footprint = sparse.csr_matrix((self._ink[flat], (stroke, self._cell[flat])),
                                      shape=(n, cells))
        footprint.sum_duplicates()
        order[1:] = self._place(footprint, older)
        return order

    def _place(self, footprint, older: np.ndarray) -> np.ndarray:
        """Position / n of every stroke (row of ``footprint``), placed in rounds."""
        from scipy import ndimage

        n, grid, reach = footprint.shape[0], self.grid, self.reach
        total = np.asarray(footprint.sum(axis=1)).ravel()
        total = np.where(total > 0, total, 1.0)
        by_cell = footprint.tocsc()
        cells = np.flatnonzero(np.diff(by_cell.indptr))  # cells some stroke touches
        position = np.zeros(n)
        waiting = np.ones(n, dtype=bool)
        covered = older
        placed = 0
        while placed < n:
            blurred = ndimage.gaussian_filter(covered.reshape(grid, grid), self.sigma, mode="wrap",
                                              truncate=3.0).ravel()
            score = np.where(waiting, (footprint @ blurred) / total, np.inf)
            rank = np.empty(n, dtype=np.int64)  # placed strokes rank last
            rank[np.lexsort((np.arange(n), score))] = np.arange(n)
            # The best rank touching each cell, spread over the blur's reach...
            best = np.full(grid * grid, n, dtype=np.int64)
            best[cells] = np.minimum.reduceat(rank[by_cell.indices], by_cell.indptr[cells])
            best = ndimage.minimum_filter(best.reshape(grid, grid), size=2 * reach + 1,
                                          mode="wrap").ravel()
            # ...and a stroke goes now when nothing better lies within that reach.
            near = np.minimum.reduceat(best[footprint.indices], footprint.indptr[:-1])
            go = waiting & (near >= rank) & (rank < max(1, int(ROUND_SHARE * (n - placed))))
            chosen = np.flatnonzero(go)
            chosen = chosen[np.argsort(rank[chosen], kind="stable")]
            position[chosen] = (placed + np.arange(len(chosen))) / n
            placed += len(chosen)
            waiting[chosen] = False
            covered = older + by_cell.T @ (~waiting).astype(np.float64)
        return position
