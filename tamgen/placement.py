"""Stroke placement after Praun, Hoppe, Webb and Finkelstein (2001).

For every stroke, K random candidates are drawn and the best is kept by

    goodness = (1 / length) * sum over the levels still below target, and
               over an image pyramid of each, of the tone the stroke adds.

Composited multiplicatively, a stroke of coverage ``c`` adds ``c * p`` darkness
where the paper is ``p``; measured on a pyramid level, ``p`` is the box-filtered
paper, so a stroke laid beside existing ones (not on them) still finds a darker
neighbourhood at the coarser resolutions and scores lower than one in an empty
area.  That is what spaces hatching evenly.

Divided by length, the sum is the mean of a "paper field" along the stroke.
The fields of every (level, pyramid level) pair that share a resolution are
summed first, so scoring samples one field per resolution:

    H[r] = pyramid_weight * down2(H[2r]) + paper[level of size r] / r

(the ``1 / r`` turns pixels into tone of that level), and a candidate's score
is the sum over resolutions of the mean of ``H[r]`` along its axis.
"""

from __future__ import annotations

import numpy as np

from . import kernels


def flat_levels(papers: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The levels as one flat buffer and the offset of each level in it.

    A :class:`tamgen.levels.LevelStack` keeps its papers as views of one buffer,
    which is then returned as it is; other papers are copied.
    """
    base = papers[0].base if papers else None
    if (base is not None and base.ndim == 1 and base.dtype == np.float64
            and base.flags.c_contiguous and all(p.base is base and p.flags.c_contiguous
                                                for p in papers)):
        start = base.__array_interface__["data"][0]
        offsets = [(p.__array_interface__["data"][0] - start) // 8 for p in papers]
        return base, np.array(offsets, dtype=np.int64)
    flat = np.concatenate([np.ascontiguousarray(p, dtype=np.float64).ravel() for p in papers])
    offsets = np.cumsum([0] + [p.size for p in papers[:-1]], dtype=np.int64)
    return flat, offsets


class ScoreFields:
    """The summed paper fields, one per resolution, finest first.

    Parameters
    ----------
    papers : list of ndarray
        Paper of every level, finest first (read, never modified).
    sizes : list of int
        Edge of every level.
    active : list of bool
        Levels still below their target (the only ones that count).
    pyramid_min : int
        Coarsest resolution of the pyramid.
    pyramid_weight : float
        Weight of each pyramid step relative to the one above.

    Attributes
    ----------
    resolutions : list of int
        Edge of every field, finest first.
    fields : list of ndarray
        The fields, views of one buffer the kernels work on.
    """

    def __init__(self, papers: list[np.ndarray], sizes: list[int], active: list[bool],
                 pyramid_min: int, pyramid_weight: float):
        self.sizes = list(sizes)
        self.pyramid_min = pyramid_min
        self.pyramid_weight = float(pyramid_weight)
        self._flat_key: tuple | None = None
        self.active: list[bool] = []
        self.resolutions: list[int] = []
        self._levels = np.empty(0, dtype=np.int64)
        self.retarget(papers, active)

    def _chain(self, active: list[bool]) -> list[int]:
        finest = next((i for i, a in enumerate(active) if a), None)
        if finest is None:
            return []
        top = self.sizes[finest]
        return [top >> j for j in range(top.bit_length())
                if top >> j >= max(1, self.pyramid_min)]

    def retarget(self, papers: list[np.ndarray], active: list[bool]) -> None:
        """Count only the levels ``active`` from now on.

        Recomputes the fields from the first resolution whose level changed
        (all of them when the finest active level changed), which gives the
        same bits as building anew.
        """
        active = list(active)
        by_size = {s: i for i, s in enumerate(self.sizes)}
        chain = self._chain(active)
        levels = np.array([by_size.get(r, -1) for r in chain], dtype=np.int64)
        levels = np.array([m if m >= 0 and active[m] else -1 for m in levels], dtype=np.int64)
        if chain != self.resolutions:
            self.resolutions = chain
            self._res = np.array(chain, dtype=np.int64)
            # The finest field is read from the paper: the buffer holds fields 1 ..
            sizes = [0] + [r * r for r in chain[1:]]
            self._offsets = np.cumsum([0, *sizes[:-1]], dtype=np.int64)
            self._buffer = np.empty(sum(sizes))
            self._marks = np.zeros(len(self._buffer), dtype=np.uint8)
            first = 0
        else:
            changed = np.flatnonzero(levels != self._levels)
            first = int(changed[0]) if len(changed) else len(chain)
        self.active = active
        self._levels = levels
        # Upper bounds of the fields (paper at most white) and of their running sums.
        most = np.zeros(len(chain))
        for j, r in enumerate(chain):
            most[j] = (self.pyramid_weight * most[j - 1] if j else 0.0) \
                + (1.0 / r if levels[j] >= 0 else 0.0)
        self._bounds = np.cumsum(most)
        self._papers = papers
        if first < len(chain):
            flat, offsets = self._flat(papers)
            kernels.build(self._buffer, self._offsets, self._res, self._levels, flat, offsets,
                          self.pyramid_weight, first)

    @property
    def fields(self) -> list[np.ndarray]:
        """The fields, finest first (the finest computed from its paper: a copy)."""
        if not self.resolutions:
            return []
        r = self.resolutions[0]
        finest = self._papers[int(self._levels[0])] * (1.0 / r)
        return [finest] + [self._buffer[o:o + s * s].reshape(s, s)
                           for o, s in zip(self._offsets[1:], self.resolutions[1:])]

    def _finest(self) -> tuple[np.ndarray, int]:
        flat, offsets = self._flat(self._papers)
        return flat, int(offsets[self._levels[0]])

    def _flat(self, papers: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(map(id, papers))
        if key != self._flat_key or self._flat_copied:
            self._flat_levels = flat_levels(papers)
            self._flat_key = key
            self._flat_copied = self._flat_levels[0] is not papers[0].base
        return self._flat_levels

    def update(self, papers: list[np.ndarray],
               stamps: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Bring the fields up to date after ``stamps[i]`` was drawn into level ``i``.

        Only the field pixels over the pixels the stroke touched are
        recomputed, with the same arithmetic as a full rebuild, so the fields
        stay bit-identical to one.  Call :meth:`retarget` when the set of
        active levels changes.
        """
        if not self.resolutions:
            return
        flat, offsets = self._flat(papers)
        index = np.concatenate([s[0] for s in stamps] + [np.empty(0, np.int64)])
        starts = np.zeros(len(offsets) + 1, dtype=np.int64)
        np.cumsum([len(s[0]) for s in stamps], out=starts[1:len(stamps) + 1])
        # Levels past the stamps' did not change: empty spans.
        starts[len(stamps) + 1:] = starts[len(stamps)]
        kernels.update(self._buffer, self._offsets, self._res, self._levels, flat, offsets,
                       self.pyramid_weight, index.astype(np.int64, copy=False), starts,
                       self._marks)

    def score(self, x: np.ndarray, y: np.ndarray, dx: np.ndarray, dy: np.ndarray,
              max_samples: int = 96) -> np.ndarray:
        """Goodness of candidates with centres ``(x, y)`` and axis vectors ``(dx, dy)``.

        All in tile units; the axis vector spans the whole stroke.  Returns one
        score per candidate, higher is better.
        """
        if not self.resolutions:
            return np.zeros(len(x))
        return kernels.score(self._buffer, self._offsets, self._res, *self._finest(),
                             *_f64(x, y, dx, dy), int(max_samples))

    def best(self, x: np.ndarray, y: np.ndarray, dx: np.ndarray, dy: np.ndarray,
             max_samples: int = 96) -> int:
        """``argmax(score(...))``, the first of equals, without scoring every candidate
        on the large fine fields (those that cannot win are dropped first)."""
        if not self.resolutions:
            return 0
        return int(kernels.best(self._buffer, self._offsets, self._res, *self._finest(),
                                *_f64(x, y, dx, dy), int(max_samples), self._bounds,
                                FINE_FIELDS))


# Fields scored only for candidates that can still win: the two finest (at 2048 px,
# 32 and 8 MB, out of cache) decide between the few best of the coarser scores.
FINE_FIELDS = 2


def _f64(*arrays: np.ndarray) -> list[np.ndarray]:
    return [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]
