"""Path order that cuts a pen plotter's pen-up travel, and the travel itself.

Greedy nearest neighbour: from where the pen is, draw next the path whose
nearer end is closest, reversed when its far end is the nearer one.  That is
the ordering vpype's ``linesort`` makes and it typically cuts travel several
times over an arbitrary order; the travel before and after is reported.
"""

from __future__ import annotations

import numpy as np


def pen_up_travel(starts: np.ndarray, ends: np.ndarray, origin=(0.0, 0.0)) -> float:
    """Total distance between one path's end and the next one's start, from ``origin``."""
    if len(starts) == 0:
        return 0.0
    prev = np.vstack([np.asarray(origin, dtype=np.float64)[None, :], ends[:-1]])
    d = starts - prev
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def order_paths(starts: np.ndarray, ends: np.ndarray,
                origin=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """A drawing order for paths given by their end points.

    Parameters
    ----------
    starts, ends : ndarray (n, 2)
        First and last point of every path.  Not modified.
    origin : (float, float)
        Where the pen starts.

    Returns
    -------
    order : ndarray of int64 (n,)
        Path indices in drawing order.
    reverse : ndarray of bool (n,)
        Per path (indexed like ``starts``): draw it from its end.
    """
    from scipy.spatial import cKDTree

    n = len(starts)
    order = np.zeros(n, dtype=np.int64)
    reverse = np.zeros(n, dtype=bool)
    if n == 0:
        return order, reverse
    pts = np.vstack([starts, ends]).astype(np.float64)
    used = np.zeros(n, dtype=bool)
    alive = np.arange(2 * n)  # endpoints in the tree; rebuilt as paths get used up
    tree = cKDTree(pts)
    since = 0
    here = np.asarray(origin, dtype=np.float64)
    for i in range(n):
        k = 8
        while True:
            kk = min(k, len(alive))
            _, idx = tree.query(here, k=kk)
            cand = alive[np.atleast_1d(idx)]
            free = cand[~used[cand % n]]
            if len(free) or kk == len(alive):
                break
            k *= 4
        j = int(free[0])
        p = j % n
        used[p] = True
        order[i] = p
        reverse[p] = j >= n
        here = starts[p] if reverse[p] else ends[p]
        since += 1
        if 4 * since >= len(alive) and n - i > 1:
            rest = np.flatnonzero(~used)
            alive = np.r_[rest, rest + n]
            tree = cKDTree(pts[alive])
            since = 0
    return order, reverse
