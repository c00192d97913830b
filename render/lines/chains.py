"""A frame's line sets as visible polylines, for the GL line pass and the SVG writer.

A frame's silhouette, crease and boundary edges arrive as an unordered set of
mesh edges.  Drawn one quad per edge they overlap at every joint, poke past
their ends and have no mitres; written to SVG they make thousands of
two-point paths.  Here, once per frame:

1. :func:`chain_edges` walks each set into chains: a chain runs through every
   vertex where exactly two edges of the set meet and ends where one, three or
   more meet; closed loops stay closed.
2. :func:`visible_runs` cuts the chains where the frame's depth hides them:
   the line is kept where its depth (pulled slightly towards the eye) is no
   farther than the farthest surface at its centre pixel and one pixel to
   either side across it, tested every half pixel (depth is linear along a
   segment on screen, as GL interpolates it).
3. :func:`clean_runs` removes what reads as hooks: back-and-forth spurs where
   a contour zigzags across a mesh's triangles, and the tail a contour draws
   past the line it meets at a T-junction (the goblet's stem on its base, the
   inner rim) before it disappears.
4. :func:`cap_joints` extends by half a width the ends that meet another line
   (no notch at a corner); :func:`gl_instances` turns the runs into
   per-segment quads whose shared corners sit on the mitre of the joint, with
   butt ends at the ends.

The GL pass (render/scene.py) draws exactly these runs and the SVG writer
writes them (render/svg/drawing.py), so both show the same lines.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

LINE_PULL = 0.01  # model units a line moves towards the eye before the depth test
SPUR_TURN_DEG = 150.0  # a turn this sharp, on a short segment, is a zigzag spur
SPUR_WIDTHS = 5.0  # ... when one of its segments is shorter than this many widths
TAIL_WIDTHS = 10.0  # tails up to this many widths past a junction are trimmed
JOINT_WIDTHS = 1.5  # ends this close to another line meet it at a joint
MIN_RUN_WIDTHS = 2.0  # visible runs shorter than this are dropped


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


@dataclass(frozen=True)
class Run:
    """A visible piece of a chain on screen.

    Attributes
    ----------
    points : ndarray float64 (n, 4)
        ``x, y`` in pixels (y down, as image rows), window depth ``z`` (pulled
        towards the eye) and clip ``w`` (eye distance) of every point.
    closed : bool
        A whole visible loop (the last point repeats the first).
    """

    points: np.ndarray
    closed: bool = False

    @property
    def length(self) -> float:
        d = np.diff(self.points[:, :2], axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())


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


def visible_runs(window: np.ndarray, chains: Chains, depth: np.ndarray,
                 step: float = 0.5) -> list[Run]:
    """The visible pieces of ``chains`` against a frame's depth buffer.

    Parameters
    ----------
    window : ndarray (V, 4)
        Window coordinates of every vertex the chains index (see
        :func:`render.camera.to_window`, with the line pull); NaN rows are
        behind the eye and drop their chains, as the GL pass dropped such edges.
    chains : Chains
    depth : ndarray float (H, W) or GpuDepthProbe
        Window depth of the frame's surfaces, top row first; 1 = background;
        or a probe that makes the same test on the GPU
        (:class:`tamgen.render.lines.visibility.GpuDepthProbe`).
    step : float
        Test spacing along the lines in pixels.

    Returns
    -------
    list of Run
        Through the chains' own vertices, cut where they are hidden.
    """
    keep = [k for k, p in enumerate(chains.paths) if not np.isnan(window[p]).any()]
    if not keep:
        return []
    paths = [chains.paths[k] for k in keep]
    verts = np.concatenate(paths)
    chain_of = np.repeat(np.arange(len(paths)), [len(p) for p in paths])
    pts = window[verts]
    seg = np.flatnonzero(chain_of[1:] == chain_of[:-1])  # segment i: vertex i -> i + 1
    d = pts[seg + 1] - pts[seg]
    length = np.hypot(d[:, 0], d[:, 1])
    n = np.maximum(np.ceil(length / step).astype(np.int64), 1)
    # Samples: each segment's start and interior steps, then each chain's last vertex.
    owner = np.repeat(np.arange(len(seg)), n)
    first = np.r_[0, np.cumsum(n)[:-1]]
    t = (np.arange(len(owner)) - np.repeat(first, n)) / n[owner]
    samples = pts[seg[owner]] + t[:, None] * d[owner]
    sample_vertex = np.full(len(owner), -1, dtype=np.int64)
    sample_vertex[first] = seg
    sample_chain = chain_of[seg[owner]]
    # Perspective: 1/w is what is linear on screen.
    w0, w1 = pts[seg[owner], 3], pts[seg[owner] + 1, 3]
    samples[:, 3] = 1.0 / (1.0 / w0 + t * (1.0 / w1 - 1.0 / w0))
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-9)[:, None]
    sample_normal = normal[owner]
    last = np.r_[np.flatnonzero(chain_of[1:] != chain_of[:-1]), len(verts) - 1]
    # Insert every chain's last vertex after its last sample.
    at = np.searchsorted(sample_chain, np.arange(len(paths)), side="right")
    samples = np.insert(samples, at, pts[last], axis=0)
    sample_vertex = np.insert(sample_vertex, at, last)
    sample_chain = np.insert(sample_chain, at, np.arange(len(paths)))
    sample_normal = np.insert(sample_normal, at, normal[np.searchsorted(seg, last - 1)], axis=0)
    visible = _visible(samples, sample_normal, depth)

    runs: list[Run] = []
    starts = np.r_[True, sample_chain[1:] != sample_chain[:-1]]
    ends = np.r_[sample_chain[1:] != sample_chain[:-1], True]
    begin = np.flatnonzero(visible & (starts | ~np.r_[False, visible[:-1]]))
    finish = np.flatnonzero(visible & (ends | ~np.r_[visible[1:], False]))
    by_chain: dict[int, list[tuple[int, int]]] = {}
    for a, b in zip(begin.tolist(), finish.tolist()):
        by_chain.setdefault(int(sample_chain[a]), []).append((a, b + 1))
    for c, spans in by_chain.items():
        closed_chain = chains.closed[keep[c]]
        if closed_chain and len(spans) > 1 and starts[spans[0][0]] and ends[spans[-1][1] - 1]:
            # The loop's seam is not a visibility change: join its first and last runs.
            (a0, b0), (a1, b1) = spans[0], spans[-1]
            joined = np.r_[np.arange(a1, b1), np.arange(a0 + 1, b0)]
            spans = spans[1:-1]
            if len(joined) >= 2:
                runs.append(_run(samples, sample_vertex, joined, False))
        whole = closed_chain and len(spans) == 1 and starts[spans[0][0]] and \
            ends[spans[0][1] - 1]
        for a, b in spans:
            if b - a >= 2:
                runs.append(_run(samples, sample_vertex, np.arange(a, b), whole))
    return runs


def _visible(samples: np.ndarray, normal: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The hidden-line test of shaders/lines.frag at every sample."""
    if hasattr(depth, "visible"):  # a GPU probe (render/lines/visibility.py)
        return depth.visible(samples, normal)
    h, w = depth.shape
    farthest = np.zeros(len(samples))
    for k in (-1.0, 0.0, 1.0):
        ix = np.clip(np.floor(samples[:, 0] + k * normal[:, 0]).astype(np.int64), 0, w - 1)
        iy = np.clip(np.floor(samples[:, 1] + k * normal[:, 1]).astype(np.int64), 0, h - 1)
        farthest = np.maximum(farthest, depth[iy, ix])
    on_screen = ((samples[:, 0] >= 0) & (samples[:, 0] < w) & (samples[:, 1] >= 0)
                 & (samples[:, 1] < h))
    return (samples[:, 2] <= farthest) & on_screen


def _run(samples: np.ndarray, vertex: np.ndarray, index: np.ndarray, closed: bool) -> Run:
    """A run through the chain vertices among ``samples[index]``, keeping its two ends."""
    keep = vertex[index] >= 0
    keep[0] = keep[-1] = True
    return Run(samples[index[keep]].copy(), closed)


def clean_runs(runs: list[Run], line_width: float) -> list[Run]:
    """Remove zigzag spurs, trim tails past T-junctions and drop specks.

    Parameters
    ----------
    runs : list of Run
        Every visible run of the frame (all line sets: a tail is trimmed at
        whatever line it meets).
    line_width : float
        Line width in pixels; the thresholds are multiples of it.

    Returns
    -------
    list of Run
        In the same order; some shorter, specks removed.
    """
    return [r for r in clean_runs_keep_slots(runs, line_width) if r is not None]


def _may_have_spurs(runs: list[Run], lw: float) -> np.ndarray:
    """Which runs have a vertex :func:`_remove_spurs` would drop (one pass over all)."""
    if not runs:
        return np.zeros(0, dtype=bool)
    pts = np.concatenate([r.points[:, :2] for r in runs])
    owner = np.repeat(np.arange(len(runs)), [len(r.points) for r in runs])
    d = np.diff(pts, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    unit = d / np.maximum(length, 1e-12)[:, None]
    cos = np.einsum("ij,ij->i", unit[:-1], unit[1:])
    short = np.minimum(length[:-1], length[1:]) < SPUR_WIDTHS * lw
    # Vertex i + 1 is interior when it and both neighbours belong to one run.
    inside = (owner[:-2] == owner[1:-1]) & (owner[1:-1] == owner[2:])
    tip = inside & short & (cos < np.cos(np.radians(SPUR_TURN_DEG)))
    return np.bincount(owner[1:-1][tip], minlength=len(runs)) > 0


def _remove_spurs(points: np.ndarray, lw: float) -> np.ndarray:
    """Drop interior points where the polyline doubles back over a short segment."""
    pts = points
    cos_limit = np.cos(np.radians(SPUR_TURN_DEG))
    while len(pts) > 2:
        d = np.diff(pts[:, :2], axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        unit = d / np.maximum(length, 1e-12)[:, None]
        cos = np.einsum("ij,ij->i", unit[:-1], unit[1:])
        short = np.minimum(length[:-1], length[1:]) < SPUR_WIDTHS * lw
        tips = np.flatnonzero((cos < cos_limit) & short) + 1
        if len(tips) == 0:
            break
        # Drop non-adjacent tips this round (the worst first), then look again.
        tips = tips[np.argsort(cos[tips - 1], kind="stable")]
        taken: set[int] = set()
        drop = []
        for i in tips.tolist():
            if i - 1 not in taken and i + 1 not in taken:
                taken.add(i)
                drop.append(i)
        pts = np.delete(pts, drop, axis=0)
    return pts


def _trim_tails(runs: list[Run], lw: float) -> list[Run | None]:
    """Cut each open end that runs on past another line at a T-junction.

    Only lines at least a tail long count as what a tail meets (the specks a
    contour leaves as it zigzags out of sight do not), and specks shorter than
    a tail near a cut are dropped with the tail (None in their place).
    """
    from scipy.spatial import cKDTree

    joint, tail = JOINT_WIDTHS * lw, TAIL_WIDTHS * lw
    out: list[Run | None] = list(runs)
    if not runs:
        return out
    xy, owner, arc, first = resample_runs([r.points[:, :2] for r in runs], 0.5)
    lengths = np.array([r.length for r in runs])
    solid = lengths >= tail
    if not solid.any():
        return out
    in_tree = solid[owner]
    tree = cKDTree(xy[in_tree])
    t_owner, t_arc = owner[in_tree], arc[in_tree]

    def touches(points: np.ndarray, radius: float, k: np.ndarray, own_arc: np.ndarray,
                gap: float) -> np.ndarray:
        """Per point i: another solid run than k[i], or a far part of k[i], passes within radius."""
        hits = tree.query_ball_point(points, radius)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        flat = np.fromiter(itertools.chain.from_iterable(hits), dtype=np.int64,
                           count=int(counts.sum()))
        point = np.repeat(np.arange(len(points)), counts)
        other = (t_owner[flat] != k[point]) | (np.abs(t_arc[flat] - own_arc[point]) > gap)
        return np.bincount(point[other], minlength=len(points)) > 0

    candidates = [k for k in np.flatnonzero(solid).tolist() if not runs[k].closed]
    if not candidates:
        return out
    ends = np.array([[xy[first[k]], xy[first[k + 1] - 1]] for k in candidates]).reshape(-1, 2)
    end_arc = np.array([[0.0, lengths[k]] for k in candidates]).ravel()
    owners = np.repeat(candidates, 2)
    joined = touches(ends, joint, owners, end_arc, 3 * joint)
    # Every free end's tail samples at once: the farthest contact from the end is the cut.
    free = np.flatnonzero(~joined)
    if len(free) == 0:
        return out
    k_of = owners[free]
    at_start = free % 2 == 0
    size = first[k_of + 1] - first[k_of]
    end_of = np.repeat(np.arange(len(free)), size)
    idx = np.repeat(first[k_of], size) + (np.arange(len(end_of))
                                          - np.repeat(np.r_[0, np.cumsum(size)[:-1]], size))
    total = lengths[k_of][end_of]
    from_end = np.where(at_start[end_of], arc[idx], total - arc[idx])
    near = (from_end > joint) & (from_end <= np.minimum(tail, 0.5 * total))
    near &= np.hypot(*(xy[idx] - ends[free][end_of]).T) <= tail
    idx, end_of, from_end = idx[near], end_of[near], from_end[near]
    hit = touches(xy[idx], 0.5 * joint, k_of[end_of], arc[idx], 2 * tail)
    idx, end_of, from_end = idx[hit], end_of[hit], from_end[hit]
    order = np.lexsort((-from_end, end_of))
    best = order[np.r_[True, end_of[order][1:] != end_of[order][:-1]]] if len(order) else order
    cuts = [(int(k_of[end_of[i]]), bool(at_start[end_of[i]]), float(arc[idx[i]])) for i in best]
    bounds = {k: [0.0, lengths[k]] for k, _, _ in cuts}
    for k, at_start, cut in cuts:
        bounds[k][0 if at_start else 1] = cut
    for k, (lo, hi) in bounds.items():
        out[k] = Run(_cut(runs[k].points, lo, hi), False)
    if cuts:
        marks = cKDTree(np.array([_point_at(runs[k].points[:, :2], c) for k, _, c in cuts]))
        for k in np.flatnonzero(~solid).tolist():
            if not runs[k].closed:
                near, _ = marks.query(xy[first[k]:first[k + 1]], k=1)
                if float(np.min(near)) <= tail:
                    out[k] = None
    return out


def resample_runs(polylines: list[np.ndarray], step: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points every ``step`` along each polyline (ends included), all at once.

    Returns
    -------
    xy : ndarray (n, 2)
    owner : ndarray of int
        The polyline of each point.
    arc : ndarray
        Arc length of each point along its polyline.
    first : ndarray of int (len(polylines) + 1,)
        Polyline k's points are ``xy[first[k]:first[k + 1]]``.
    """
    pts = np.concatenate(polylines)
    sizes = np.array([len(p) for p in polylines])
    pt_owner = np.repeat(np.arange(len(polylines)), sizes)
    seg_len = np.hypot(*np.diff(pts, axis=0).T)
    seg_len[pt_owner[1:] != pt_owner[:-1]] = 0.0  # no segment between two polylines
    cum = np.r_[0.0, np.cumsum(seg_len)]  # arc along the concatenation
    start = np.r_[0, np.cumsum(sizes)[:-1]]
    base, total = cum[start], cum[start + sizes - 1] - cum[start]
    count = np.floor(total / step).astype(np.int64) + 1  # samples below the end...
    count += (total - (count - 1) * step) > 1e-9  # ...and the end itself
    owner = np.repeat(np.arange(len(polylines)), count)
    local = np.arange(len(owner)) - np.repeat(np.r_[0, np.cumsum(count)[:-1]], count)
    arc = np.minimum(local * step, total[owner])
    arc[np.r_[np.cumsum(count)[:-1], len(owner)] - 1] = total
    where = base[owner] + arc
    seg = np.searchsorted(cum, where, side="right") - 1
    lo, hi = start[owner], start[owner] + sizes[owner] - 2
    seg = np.clip(seg, lo, np.maximum(hi, lo))
    t = np.clip((where - cum[seg]) / np.maximum(seg_len[np.minimum(seg, len(seg_len) - 1)],
                                                1e-12), 0.0, 1.0)
    nxt = np.minimum(seg + 1, len(pts) - 1)
    xy = pts[seg] + t[:, None] * (pts[nxt] - pts[seg])
    return xy, owner, arc, np.r_[0, np.cumsum(count)]


def _point_at(xy: np.ndarray, s: float) -> np.ndarray:
    """The point at arc length ``s`` along a polyline."""
    return _cut(xy, s, s)[0]


def _cut(points: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """The part of a polyline between arc lengths ``lo`` and ``hi`` (all columns)."""
    d = np.diff(points[:, :2], axis=0)
    cum = np.r_[0.0, np.cumsum(np.hypot(d[:, 0], d[:, 1]))]

    def at(s: float) -> np.ndarray:
        i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(points) - 2))
        t = (s - cum[i]) / max(cum[i + 1] - cum[i], 1e-12)
        return points[i] + t * (points[i + 1] - points[i])

    inner = points[(cum > lo) & (cum < hi)]
    return np.vstack([at(lo), inner, at(hi)])


@dataclass(frozen=True)
class FrameLines:
    """A frame's lines: the runs of every set and the quads that draw them.

    Attributes
    ----------
    runs : dict of str to list of Run
        Cleaned visible runs of each line set (the keys of ``sets``).
    instances : ndarray float32 (n, 16)
        :func:`gl_instances` of all the runs, set after set.
    """

    runs: dict[str, list[Run]]
    instances: np.ndarray


def frame_lines(points: np.ndarray, edges: np.ndarray, sets: dict[str, np.ndarray],
                mv: np.ndarray, proj: np.ndarray, depth: np.ndarray,
                line_width: float) -> FrameLines:
    """Every line set of a frame as cleaned visible runs, and their GL quads.

    The steps of the module's functions (:func:`chain_edges`, :func:`visible_runs`,
    :func:`clean_runs_keep_slots`, :func:`cap_joints`, :func:`gl_instances`), with
    the same results, compiled into a few calls (render/lines/chain_kernels.py): the
    previewer runs this every frame.

    Parameters
    ----------
    points : ndarray (V, 3)
        The edge table's vertices (model space).  Not modified.
    edges : ndarray (E, 2)
        The edge table's vertex pairs.
    sets : dict of str to ndarray
        Edge indices of each line set (see ``Scene.line_sets``).
    mv, proj : ndarray (4, 4)
        The frame's camera.
    depth : ndarray (H, W) or GpuDepthProbe
        The frame's depth, top row first, or a probe of it on the GPU.
    line_width : float
        In pixels.

    Returns
    -------
    FrameLines
    """
    from ..camera import to_window
    from . import chain_kernels as kernels

    h, w = depth.shape
    names = list(sets)
    ids = [np.asarray(sets[name], dtype=np.int64).ravel() for name in names]
    set_start = np.zeros(len(ids) + 1, dtype=np.int64)
    set_start[1:] = np.cumsum([len(i) for i in ids])
    # Only the vertices the lines use: a 100k-face mesh has ~1% of them on lines.
    # Numbered in the mesh's order, so that chains start where chain_edges starts them.
    pairs = edges[np.concatenate(ids)] if ids else np.zeros((0, 2), np.int64)
    used, local = np.unique(pairs, return_inverse=True)
    local = np.ascontiguousarray(local.reshape(-1, 2), dtype=np.int64)
    window = np.ascontiguousarray(to_window(points[used], mv, proj, w, h, pull=LINE_PULL))
    samples, normals, probe, is_vertex, chain_start, chain_closed, chain_set = \
        kernels.chain_samples(local, set_start, window, 0.5)
    if hasattr(depth, "test"):  # a GPU probe (render/lines/visibility.py)
        visible = depth.test(probe)
    else:
        visible = _visible(samples, normals, depth)
    pts, start, closed, run_chain = kernels.visible_runs(
        samples, is_vertex, chain_start, chain_closed, np.ascontiguousarray(visible, bool))
    lw = max(float(line_width), 1.0)
    pts, start, closed, alive = kernels.clean(
        pts, start, closed, lw, float(line_width), float(np.cos(np.radians(SPUR_TURN_DEG))),
        SPUR_WIDTHS, TAIL_WIDTHS, JOINT_WIDTHS, MIN_RUN_WIDTHS)
    run_set = chain_set[run_chain]
    out: dict[str, list[Run]] = {name: [] for name in names}
    for k in np.flatnonzero(alive).tolist():
        out[names[run_set[k]]].append(Run(pts[start[k]:start[k + 1]], bool(closed[k])))
    return FrameLines(out, kernels.gl_instances(pts, start, closed, alive, float(h)))


def frame_runs(points: np.ndarray, edges: np.ndarray, sets: dict[str, np.ndarray],
               mv: np.ndarray, proj: np.ndarray, depth: np.ndarray,
               line_width: float) -> dict[str, list[Run]]:
    """Every line set of a frame as cleaned visible runs (:func:`frame_lines`'s runs).

    Returns
    -------
    dict of str to list of Run
        The same keys as ``sets``.
    """
    return frame_lines(points, edges, sets, mv, proj, depth, line_width).runs


def frame_runs_reference(points: np.ndarray, edges: np.ndarray, sets: dict[str, np.ndarray],
                         mv: np.ndarray, proj: np.ndarray, depth: np.ndarray,
                         line_width: float) -> dict[str, list[Run]]:
    """:func:`frame_runs` step by step through this module's numpy functions.

    The readable statement of what the compiled line pass computes: the tests
    require both to give the same runs bit for bit, and the benchmark times one
    against the other.  Same parameters and result as :func:`frame_runs`.
    """
    from ..camera import to_window

    h, w = depth.shape
    used = np.unique(edges[np.concatenate(list(sets.values()))])
    window = np.full((len(points), 4), np.nan)
    window[used] = to_window(points[used], mv, proj, w, h, pull=LINE_PULL)
    raw = {name: visible_runs(window, chain_edges(edges[ids]), depth)
           for name, ids in sets.items()}
    flat = [r for runs in raw.values() for r in runs]
    cleaned = iter(cap_joints(clean_runs_keep_slots(flat, line_width), line_width))
    return {name: [r for r in (next(cleaned) for _ in runs) if r is not None]
            for name, runs in raw.items()}


def cap_joints(runs: list[Run | None], line_width: float) -> list[Run | None]:
    """Extend by half a width the open ends that meet another line.

    Where lines meet (a silhouette running into a crease, three creases at a
    box's corner) butt ends would leave a notch at the outer corner; half a
    width more closes it and still stays inside the other line.  Free ends and
    ends cut by an occluder stay butt, so nothing pokes past a junction.
    """
    from scipy.spatial import cKDTree

    live = [k for k, r in enumerate(runs) if r is not None]
    if len(live) < 2:
        return runs
    xy, owner, _, _ = resample_runs([runs[k].points[:, :2] for k in live], 0.5)
    tree = cKDTree(xy)
    reach = 0.5 * float(line_width) + 0.5
    out = list(runs)
    for slot, k in enumerate(live):
        r = runs[k]
        if r.closed:
            continue
        pts = r.points.copy()
        for end, inner in ((0, 1), (-1, -2)):
            hits = np.asarray(tree.query_ball_point(pts[end, :2], reach), dtype=np.int64)
            if len(hits) and (owner[hits] != slot).any():
                d = pts[end, :2] - pts[inner, :2]
                n = float(np.hypot(*d))
                if n > 1e-9:
                    pts[end, :2] += d / n * 0.5 * float(line_width)
        out[k] = Run(pts, False)
    return out


def clean_runs_keep_slots(runs: list[Run], line_width: float) -> list[Run | None]:
    """:func:`clean_runs`, with None in the place of every run it drops."""
    lw = max(float(line_width), 1.0)
    spiky = _may_have_spurs(runs, lw)
    spurless = [Run(_remove_spurs(r.points, lw), r.closed) if spiky[k] else r
                for k, r in enumerate(runs)]
    trimmed = _trim_tails(spurless, lw)
    return [r if r is not None and len(r.points) >= 2 and r.length >= MIN_RUN_WIDTHS * lw
            else None for r in trimmed]


def gl_instances(runs: list[Run], height: int) -> np.ndarray:
    """Per-segment instance data for the mitred line pass.

    Parameters
    ----------
    runs : list of Run
    height : int
        Frame height (GL's window y runs up).

    Returns
    -------
    ndarray float32 (n_segments, 16)
        ``prev, p0, p1, next`` of every segment as window ``x, y`` (y up), ``z``
        and ``w``.  ``prev == p0`` marks a run's start (a butt end, no mitre)
        and ``next == p1`` its end; a closed run's first and last segments see
        each other.
    """
    rows = []
    for r in runs:
        p = r.points.copy()
        p[:, 1] = height - p[:, 1]
        if r.closed and len(p) > 3:
            prev = np.vstack([p[-2:-1], p[:-2]])
            nxt = np.vstack([p[2:], p[1:2]])
        else:
            prev = np.vstack([p[:1], p[:-2]])
            nxt = np.vstack([p[2:], p[-1:]])
        rows.append(np.hstack([prev, p[:-1], p[1:], nxt]))
    if not rows:
        return np.zeros((0, 16), np.float32)
    return np.ascontiguousarray(np.concatenate(rows), dtype=np.float32)
