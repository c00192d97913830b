"""Edge sets chained into long polylines, for the GL line pass and the SVG writer.

A frame's silhouette, crease and boundary edges arrive as an unordered set of
mesh edges.  Drawn one quad per edge they overlap at every joint, poke past
their ends and have no mitres; written to SVG they make thousands of
two-point paths.  Here the set is walked into chains: a chain runs through
every vertex where exactly two edges of the set meet and ends at a vertex
where one, three or more meet (an open end or a junction); closed loops are
kept closed.

The GL pass draws a chain as quads whose shared corners sit on the mitre of
the two segments (:func:`gl_instances`); the SVG writer cuts chains where
their visibility changes (:func:`true_runs`) and trims the hooks a contour
makes where it turns away just before it disappears (:func:`trim_hooks`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Chains:
    """Polylines through an edge set.

    Attributes
    ----------
    paths : list of ndarray of int64
        Vertex indices of every chain in walking order; a closed chain
        repeats its first vertex at the end.
    closed : list of bool
        Whether each chain is a closed loop.
    """

    paths: list[np.ndarray]
    closed: list[bool]

    def __len__(self) -> int:
        return len(self.paths)

    @property
    def n_segments(self) -> int:
        """Number of edges the chains hold (each edge exactly once)."""
        return int(sum(len(p) - 1 for p in self.paths))


def chain_edges(edges: np.ndarray) -> Chains:
    """Walk an edge set into chains.

    Parameters
    ----------
    edges : array-like of int (n, 2)
        Vertex index pairs; each undirected edge should appear once.  Not modified.

    Returns
    -------
    Chains
        Every edge in exactly one chain.  The order is deterministic: chains
        start at the lowest-numbered end or junction vertex first, loops
        after, at their lowest-numbered edge.
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = len(e)
    if n == 0:
        return Chains([], [])
    verts, inv = np.unique(e.ravel(), return_inverse=True)
    local = inv.reshape(-1, 2)
    deg = np.bincount(local.ravel(), minlength=len(verts))
    half_vertex = local.ravel()
    half_edge = np.repeat(np.arange(n), 2)
    half_other = local[:, ::-1].ravel()
    order = np.argsort(half_vertex, kind="stable")
    start = np.r_[0, np.cumsum(deg)].tolist()
    adj_edge = half_edge[order].tolist()
    adj_other = half_other[order].tolist()
    degree = deg.tolist()
    used = [False] * n

    def walk(v: int, k: int) -> list[int]:
        """Follow the chain leaving ``v`` through its adjacency slot ``k``."""
        path = [v]
        while True:
            edge = adj_edge[k]
            used[edge] = True
            w = adj_other[k]
            path.append(w)
            if degree[w] != 2:
                return path
            a, b = start[w], start[w] + 1
            k = b if adj_edge[a] == edge else a
            if used[adj_edge[k]]:
                return path  # back at the start of a loop

    paths: list[np.ndarray] = []
    closed: list[bool] = []
    for v in np.flatnonzero(deg != 2).tolist():
        for k in range(start[v], start[v + 1]):
            if not used[adj_edge[k]]:
                paths.append(verts[walk(v, k)])
                closed.append(False)
    for edge in range(n):
        if not used[edge]:
            v = int(local[edge, 0])
            k = start[v] if adj_edge[start[v]] == edge else start[v] + 1
            path = walk(v, k)
            paths.append(verts[path])
            closed.append(path[0] == path[-1])
    return Chains(paths, closed)


def gl_instances(points: np.ndarray, chains: Chains) -> np.ndarray:
    """Per-segment instance data for the mitred line pass.

    Parameters
    ----------
    points : ndarray (V, 3)
        Vertex positions the chains index.  Not modified.
    chains : Chains

    Returns
    -------
    ndarray float32 (n_segments, 12)
        ``prev, p0, p1, next`` of every segment.  ``prev == p0`` marks a chain's
        start (a butt end, no mitre) and ``next == p1`` its end; a closed
        chain's first and last segments see each other.
    """
    if not chains.paths:
        return np.zeros((0, 12), np.float32)
    rows = []
    for path, is_closed in zip(chains.paths, chains.closed):
        p0, p1 = path[:-1], path[1:]
        if is_closed and len(path) > 2:
            prev = np.r_[path[-2], path[:-2]]
            nxt = np.r_[path[2:], path[1]]
        else:
            prev = np.r_[path[0], path[:-2]]
            nxt = np.r_[path[2:], path[-1]]
        rows.append(np.stack([prev, p0, p1, nxt], axis=1))
    idx = np.concatenate(rows)
    pts = np.asarray(points, dtype=np.float32)
    return np.ascontiguousarray(pts[idx].reshape(-1, 12))


def true_runs(mask: np.ndarray) -> np.ndarray:
    """``(start, stop)`` index pairs (stop exclusive) of the runs of True in ``mask``."""
    m = np.asarray(mask, dtype=bool).ravel()
    if m.size == 0:
        return np.zeros((0, 2), np.int64)
    d = np.diff(np.r_[0, m.view(np.int8), 0])
    return np.stack([np.flatnonzero(d == 1), np.flatnonzero(d == -1)], axis=1)


def trim_hooks(xy: np.ndarray, max_length: float, min_turn_deg: float = 50.0) -> np.ndarray:
    """Drop a short tail that turns sharply away at either end of a polyline.

    A contour of a smooth mesh that slips behind an occluder usually turns
    away over its last few pixels before it is hidden (the goblet's stem on
    its base, the inner rim); drawn, that tail reads as a hook on the line.

    Parameters
    ----------
    xy : ndarray (n, 2)
        Screen-space points of one visible run.  Not modified.
    max_length : float
        Only tails at most this long (in the points' units) are dropped.
    min_turn_deg : float
        The turn, in degrees, between the tail and the rest that makes a hook.

    Returns
    -------
    ndarray (m, 2)
        The run without its hooks (a copy; a run that is all hook is kept whole).
    """
    pts = np.asarray(xy, dtype=np.float64)
    if len(pts) < 3:
        return pts.copy()
    lo, hi = _hook_end(pts, max_length, min_turn_deg), len(pts)
    hi -= _hook_end(pts[::-1], max_length, min_turn_deg)
    if hi - lo < 2:
        return pts.copy()
    return pts[lo:hi].copy()


def _hook_end(pts: np.ndarray, max_length: float, min_turn_deg: float) -> int:
    """How many leading points of ``pts`` form a hook (0 if none)."""
    seg = np.diff(pts, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    arc = np.cumsum(length)
    total = arc[-1]
    # Compare each short tail with the direction of the next stretch of line.
    cos_limit = np.cos(np.radians(min_turn_deg))
    hook = 0
    for j in range(1, len(seg)):
        tail = arc[j - 1]
        if tail > max_length or total - tail < 2.0 * tail:
            break
        ahead = np.searchsorted(arc, tail + max(tail, max_length))
        d_tail = pts[j] - pts[0]
        d_rest = pts[min(ahead + 1, len(pts) - 1)] - pts[j]
        nt, nr = np.hypot(*d_tail), np.hypot(*d_rest)
        if nt > 0 and nr > 0 and float(d_tail @ d_rest) / (nt * nr) < cos_limit:
            hook = j  # keep looking: the farthest turn within reach ends the hook
    return hook
