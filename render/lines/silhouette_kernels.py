"""The per-frame silhouette walk, compiled and culled by clusters of faces.

The reference system walks every edge of the mesh each frame ("a smarter
algorithm could be applied"); so does :meth:`EdgeTable.silhouettes_reference`
(one facing test per face, one comparison per pair of neighbouring faces).
Here the faces are grouped once per mesh into clusters of a few dozen
spatially coherent faces (consecutive in the Morton order of a point of each
face), and every cluster gets a conservative bound on the facing function
``n . eye - d`` of all of its faces:

* with unit normals ``u = n / |n|``, a cluster axis ``a`` with ``|u - a| <=
  spread`` for all its faces (an anchored normal cone, Sander et al. 2000,
  "Silhouette clipping") and a centre ``c`` at most ``reach`` from every face
  plane, ``(n . eye - d) / |n|`` lies within ``a . (eye - c) +- (spread |eye -
  c| + reach)``;
* if that interval, widened by a float rounding margin, is all positive (all
  negative), every face of the cluster is front- (back-) facing *as the exact
  float32 test decides it*, so no pair inside the cluster is a silhouette and
  pairs between two such clusters are decided by the clusters' signs alone.

Only the faces of clusters the bound cannot decide (those the silhouette
passes through, and those seen nearly edge-on or from very close) are tested
one by one, with the very float32 expression the reference evaluates
(``(n0 e0 + n1 e1) + n2 e2 > d``, one rounding per operation), so the
answer is bit for bit the reference's.  The work grows with the number of
clusters and of faces near the silhouette rather than with the face count.

Why the margin is safe: the float32 dot product of three terms is within
``gamma_3 |n| |e|`` (``gamma_3 = 3u / (1 - 3u)``, ``u = 2**-24``) of the exact
one whatever the summation order, plus ``3 * 2**-149`` if products
underflow; the decision can only differ from the sign of the exact ``n . e - d``
when that is smaller.  Faces whose normal is tiny (``|n| < 1e-30``) or not
finite, and eyes that are not finite or far enough out for products to
overflow, are always tested exactly.  The bounds themselves are computed in
float64 and widened by far more than its rounding.

Compiled once and cached under XDG like the other kernels (:mod:`tamgen.jit`);
single-threaded loops in a fixed order, no fastmath.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from tamgen import jit

CLUSTER_FACES = 64          # faces per cluster: bounds tight enough, few enough clusters
_TINY_NORMAL = 1e-30         # faces with smaller normals are always tested exactly
_MAX_PRODUCT = 1e36          # |n| |eye| beyond this might overflow float32: test exactly
# Relative float32 rounding bound of a three-term dot product, with room to spare
# (gamma_3 = 1.79e-7).
_F32_DOT = 2.5e-7
# float64 rounding in computing and applying the bounds, relative to the lengths
# involved (about 1e-15 would do).
_F64_SLACK = 1e-9
# Underflowing products: 3 * 2**-149 / |n| < 5e-15 for |n| >= _TINY_NORMAL.
_ABS_SLACK = 1e-14


# -- kernels ----------------------------------------------------------------------


def _walk(eye, normals, offsets, face_start, centre, axis, spread, reach, exact,
          max_norm, pair_start, pair_a, pair_b, pair_edge, group_start, group_a, group_b,
          cross_a, cross_b, cross_edge, state):
    """Sorted unique silhouette edges seen from ``eye`` (float32 (3,)).

    ``state`` (one per cluster) is overwritten: +1 if all of the cluster's
    faces certainly face the eye, -1 if none does, 0 if they were tested one by one.
    """
    n_clusters = spread.shape[0]
    e0, e1, e2 = eye[0], eye[1], eye[2]
    x, y, z = np.float64(e0), np.float64(e1), np.float64(e2)
    eye_len = math.sqrt(x * x + y * y + z * z)
    bounded = math.isfinite(eye_len) and eye_len * max_norm < _MAX_PRODUCT
    front = np.empty(offsets.shape[0], np.bool_)  # written for the clusters tested per face
    out = np.empty(pair_edge.shape[0] + cross_edge.shape[0], np.int32)
    n_out = 0
    for j in range(n_clusters):
        state[j] = 0
        if bounded and not exact[j]:
            # The cluster's bound on (n . eye - d) / |n|, widened by the rounding margin.
            vx, vy, vz = x - centre[j, 0], y - centre[j, 1], z - centre[j, 2]
            dist = math.sqrt(vx * vx + vy * vy + vz * vz)
            along = axis[j, 0] * vx + axis[j, 1] * vy + axis[j, 2] * vz
            width = (spread[j] * dist + reach[j] + _F32_DOT * eye_len
                     + _F64_SLACK * (dist + reach[j] + eye_len) + _ABS_SLACK)
            if along > width:
                state[j] = 1
                continue
            if along < -width:
                state[j] = -1
                continue
        # Loops over slices from 0, and unsigned gathers: no negative-index wraparound
        # for numba to check, so LLVM can vectorise the facing test.
        first, count = face_start[j], face_start[j + 1] - face_start[j]
        nx, ny, nz = normals[0, first:first + count], normals[1, first:first + count], \
            normals[2, first:first + count]
        d, facing = offsets[first:first + count], front[first:first + count]
        for k in range(count):
            # The reference's expression, one float32 rounding per operation.
            facing[k] = nx[k] * e0 + ny[k] * e1 + nz[k] * e2 > d[k]
        first, count = pair_start[j], pair_start[j + 1] - pair_start[j]
        pa, pb = pair_a[first:first + count], pair_b[first:first + count]
        pe = pair_edge[first:first + count]
        for p in range(count):
            if front[np.uint32(pa[p])] != front[np.uint32(pb[p])]:
                out[n_out] = pe[p]
                n_out += 1
    for g in range(group_a.shape[0]):
        sa, sb = state[group_a[g]], state[group_b[g]]
        if sa != 0 and sb != 0:
            if sa != sb:
                for p in range(group_start[g], group_start[g + 1]):
                    out[n_out] = cross_edge[p]
                    n_out += 1
            continue
        for p in range(group_start[g], group_start[g + 1]):
            fa = front[np.uint32(cross_a[p])] if sa == 0 else sa > 0
            fb = front[np.uint32(cross_b[p])] if sb == 0 else sb > 0
            if fa != fb:
                out[n_out] = cross_edge[p]
                n_out += 1
    hits = np.sort(out[:n_out])
    result = np.empty(n_out, np.int64)
    n_unique = 0
    for i in range(n_out):
        if n_unique == 0 or hits[i] != result[n_unique - 1]:
            result[n_unique] = hits[i]
            n_unique += 1
    return result[:n_unique]


def _spread_bits(q):
    """The 10 low bits of ``q`` moved to every third bit (a Morton code's one axis)."""
    q &= 0x3FF
    q = (q | (q << 16)) & 0x030000FF
    q = (q | (q << 8)) & 0x0300F00F
    q = (q | (q << 4)) & 0x030C30C3
    return (q | (q << 2)) & 0x09249249


def _cluster_order(points, edges, pair_edge, pair_a, pair_b, n_faces):
    """Faces that have a neighbour, in Morton order of a corner of each, and that corner.

    A face's corner (``face_corner``, -1 for faces with no neighbour) is the
    first end of its first shared edge; the sort is a stable radix sort of
    30-bit codes, so faces with one code keep the table's order.
    """
    face_corner = np.full(n_faces, -1, np.int64)
    for p in range(pair_edge.shape[0]):
        for f in (pair_a[p], pair_b[p]):
            if face_corner[f] < 0:
                face_corner[f] = edges[pair_edge[p], 0]
    n_points = points.shape[0]
    lo0 = lo1 = lo2 = np.float32(np.inf)
    hi0 = hi1 = hi2 = np.float32(-np.inf)
    for v in range(n_points):
        lo0, hi0 = min(lo0, points[v, 0]), max(hi0, points[v, 0])
        lo1, hi1 = min(lo1, points[v, 1]), max(hi1, points[v, 1])
        lo2, hi2 = min(lo2, points[v, 2]), max(hi2, points[v, 2])
    s0 = 1023.0 / (np.float64(hi0) - lo0) if hi0 > lo0 else 0.0
    s1 = 1023.0 / (np.float64(hi1) - lo1) if hi1 > lo1 else 0.0
    s2 = 1023.0 / (np.float64(hi2) - lo2) if hi2 > lo2 else 0.0
    code = np.empty(n_points, np.int64)
    for v in range(n_points):
        qx = np.int64(min(max((points[v, 0] - np.float64(lo0)) * s0, 0.0), 1023.0))
        qy = np.int64(min(max((points[v, 1] - np.float64(lo1)) * s1, 0.0), 1023.0))
        qz = np.int64(min(max((points[v, 2] - np.float64(lo2)) * s2, 0.0), 1023.0))
        code[v] = _spread_bits(qx) | (_spread_bits(qy) << 1) | (_spread_bits(qz) << 2)
    n = 0
    for f in range(n_faces):
        n += face_corner[f] >= 0
    # Keys: the code above, the face below; a stable sort on the code alone keeps
    # the faces of one code in table order.
    key = np.empty(n, np.int64)
    i = 0
    for f in range(n_faces):
        if face_corner[f] >= 0:
            key[i] = (code[face_corner[f]] << 32) | f
            i += 1
    spare = np.empty(n, np.int64)
    count = np.empty(1025, np.int64)
    for shift in (32, 42, 52):
        count[:] = 0
        for i in range(n):
            count[((key[i] >> shift) & 1023) + 1] += 1
        for b in range(1024):
            count[b + 1] += count[b]
        for i in range(n):
            b = (key[i] >> shift) & 1023
            spare[count[b]] = key[i]
            count[b] += 1
        key, spare = spare, key
    for i in range(n):
        key[i] &= 0xFFFFFFFF
    return key, face_corner


def _cluster_bounds(order, face_corner, points, face_normals, face_offsets, size):
    """The clusters' face planes (in cluster order) and their facing bounds."""
    n = order.shape[0]
    n_clusters = (n + size - 1) // size
    normals = np.empty((3, n), np.float32)  # one row per coordinate: the walk vectorises
    offsets = np.empty(n, np.float32)
    face_start = np.empty(n_clusters + 1, np.int64)
    centre = np.zeros((n_clusters, 3))
    axis = np.zeros((n_clusters, 3))
    spread = np.zeros(n_clusters)
    reach = np.zeros(n_clusters)
    exact = np.zeros(n_clusters, np.bool_)
    unit = np.empty((size, 3))
    dist = np.empty(size)
    covered = np.empty(size, np.bool_)
    max_norm = 0.0
    face_start[0] = 0
    for j in range(n_clusters):
        s, e = j * size, min((j + 1) * size, n)
        face_start[j + 1] = e
        t0 = t1 = t2 = 0.0
        lo0 = lo1 = lo2 = np.inf
        hi0 = hi1 = hi2 = -np.inf
        for k in range(s, e):
            f = order[k]
            normals[0, k], normals[1, k], normals[2, k] = (
                face_normals[f, 0], face_normals[f, 1], face_normals[f, 2])
            offsets[k] = face_offsets[f]
            n0, n1, n2 = (np.float64(face_normals[f, 0]), np.float64(face_normals[f, 1]),
                          np.float64(face_normals[f, 2]))
            d = np.float64(face_offsets[f])
            length = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            ok = math.isfinite(length) and length >= _TINY_NORMAL and math.isfinite(d)
            covered[k - s] = ok
            if not ok:
                exact[j] = True
                continue
            max_norm = max(max_norm, length)
            u0, u1, u2 = n0 / length, n1 / length, n2 / length
            unit[k - s, 0], unit[k - s, 1], unit[k - s, 2] = u0, u1, u2
            dist[k - s] = d / length  # signed distance of the plane from the origin
            t0, t1, t2 = t0 + u0, t1 + u1, t2 + u2
            v = face_corner[f]
            x, y, z = np.float64(points[v, 0]), np.float64(points[v, 1]), np.float64(points[v, 2])
            lo0, hi0 = min(lo0, x), max(hi0, x)
            lo1, hi1 = min(lo1, y), max(hi1, y)
            lo2, hi2 = min(lo2, z), max(hi2, z)
        length = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        a0, a1, a2 = (t0 / length, t1 / length, t2 / length) if length > 0.0 else (1.0, 0.0, 0.0)
        axis[j, 0], axis[j, 1], axis[j, 2] = a0, a1, a2
        c0 = c1 = c2 = 0.0
        if lo0 <= hi0:
            c0, c1, c2 = 0.5 * (lo0 + hi0), 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2)
        centre[j, 0], centre[j, 1], centre[j, 2] = c0, c1, c2
        widest = far = 0.0
        for k in range(e - s):
            if not covered[k]:
                continue
            g0, g1, g2 = unit[k, 0] - a0, unit[k, 1] - a1, unit[k, 2] - a2
            widest = max(widest, math.sqrt(g0 * g0 + g1 * g1 + g2 * g2))
            off = abs(unit[k, 0] * c0 + unit[k, 1] * c1 + unit[k, 2] * c2 - dist[k])
            # Widened by far more than the float64 rounding of unit, dist and off.
            far = max(far, off + 1e-12 * (abs(c0) + abs(c1) + abs(c2) + abs(dist[k])))
        spread[j], reach[j] = widest + 1e-12, far
    return normals, offsets, face_start, centre, axis, spread, reach, exact, max_norm


def _cluster_pairs(order, n_faces, size, pair_edge, pair_a, pair_b):
    """The pairs of neighbouring faces, by cluster and by pair of clusters (counting sorts)."""
    n = order.shape[0]
    n_clusters = (n + size - 1) // size
    local = np.full(n_faces, -1, np.int32)
    for k in range(n):
        local[order[k]] = k
    n_pairs = pair_edge.shape[0]
    pair_start = np.zeros(n_clusters + 1, np.int64)
    cross_start = np.zeros(n_clusters + 1, np.int64)
    for p in range(n_pairs):
        la, lb = local[pair_a[p]], local[pair_b[p]]
        ca, cb = la // size, lb // size
        if ca == cb:
            pair_start[ca + 1] += 1
        else:
            cross_start[min(ca, cb) + 1] += 1
    for j in range(n_clusters):
        pair_start[j + 1] += pair_start[j]
        cross_start[j + 1] += cross_start[j]
    n_cross = cross_start[n_clusters]
    inner_a = np.empty(n_pairs - n_cross, np.int32)
    inner_b = np.empty(n_pairs - n_cross, np.int32)
    inner_edge = np.empty(n_pairs - n_cross, np.int32)
    cross_a = np.empty(n_cross, np.int32)
    cross_b = np.empty(n_cross, np.int32)
    cross_edge = np.empty(n_cross, np.int32)
    other = np.empty(n_cross, np.int32)  # the second cluster of each cross pair
    fill = pair_start[:-1].copy()
    fill_cross = cross_start[:-1].copy()
    for p in range(n_pairs):
        la, lb = local[pair_a[p]], local[pair_b[p]]
        ca, cb = la // size, lb // size
        if ca == cb:
            q = fill[ca]
            inner_a[q], inner_b[q], inner_edge[q] = la, lb, pair_edge[p]
            fill[ca] += 1
            continue
        if ca > cb:  # each pair's first face in the group's first cluster
            la, lb, ca, cb = lb, la, cb, ca
        q = fill_cross[ca]
        cross_a[q], cross_b[q], cross_edge[q], other[q] = la, lb, pair_edge[p], cb
        fill_cross[ca] += 1
    # Within one first cluster (a few dozen pairs), a stable insertion sort on the second.
    for j in range(n_clusters):
        for q in range(cross_start[j] + 1, cross_start[j + 1]):
            ka, kb, ke, ko = cross_a[q], cross_b[q], cross_edge[q], other[q]
            r = q
            while r > cross_start[j] and other[r - 1] > ko:
                cross_a[r], cross_b[r] = cross_a[r - 1], cross_b[r - 1]
                cross_edge[r], other[r] = cross_edge[r - 1], other[r - 1]
                r -= 1
            cross_a[r], cross_b[r], cross_edge[r], other[r] = ka, kb, ke, ko
    group_start = np.empty(n_cross + 1, np.int64)
    group_a = np.empty(n_cross, np.int32)
    group_b = np.empty(n_cross, np.int32)
    n_groups = 0
    for j in range(n_clusters):
        for q in range(cross_start[j], cross_start[j + 1]):
            if q == cross_start[j] or other[q] != other[q - 1]:
                group_start[n_groups] = q
                group_a[n_groups], group_b[n_groups] = j, other[q]
                n_groups += 1
    group_start[n_groups] = n_cross
    return (pair_start, inner_a, inner_b, inner_edge, group_start[:n_groups + 1].copy(),
            group_a[:n_groups].copy(), group_b[:n_groups].copy(), cross_a, cross_b, cross_edge)


_I4 = "int32[::1]"
_I8 = "int64[::1]"
_F8 = "float64[::1]"
_SIGNATURES = {
    "_walk": f"int64[::1](float32[::1], float32[:, ::1], float32[::1], {_I8}, float64[:, ::1], "
             f"float64[:, ::1], {_F8}, {_F8}, boolean[::1], float64, {_I8}, {_I4}, {_I4}, {_I4}, "
             f"{_I8}, {_I4}, {_I4}, {_I4}, {_I4}, {_I4}, int8[::1])",
    "_cluster_order": f"Tuple(({_I8}, {_I8}))(float32[:, ::1], int64[:, ::1], {_I8}, {_I8}, "
                      f"{_I8}, int64)",
    "_cluster_bounds": "Tuple((float32[:, ::1], float32[::1], int64[::1], float64[:, ::1], "
                       "float64[:, ::1], float64[::1], float64[::1], boolean[::1], float64))"
                       f"({_I8}, {_I8}, float32[:, ::1], float32[:, ::1], float32[::1], int64)",
    "_cluster_pairs": f"Tuple(({_I8}, {_I4}, {_I4}, {_I4}, {_I8}, {_I4}, {_I4}, {_I4}, {_I4}, "
                      f"{_I4}))({_I8}, int64, int64, {_I8}, {_I8}, {_I8})",
}
_PYTHON = {name: globals()[name] for name in _SIGNATURES}

jit.compile_kernels(sys.modules[__name__], (__file__, jit.__file__),
                    {name.lstrip("_"): (_PYTHON[name], signature)
                     for name, signature in _SIGNATURES.items()},
                    inline={"_spread_bits": _spread_bits}, label="the silhouette walk")


# -- the clusters of a mesh ------------------------------------------------------------


@dataclass(frozen=True)
class SilhouetteClusters:
    """Faces grouped for the culled silhouette walk of one edge table.

    Built by :func:`build_clusters`; faces are renumbered in cluster order
    (only faces that share an edge with another face matter to silhouettes).

    Attributes
    ----------
    normals, offsets : ndarray, float32 (3, L), (L,)
        The edge table's face planes, in cluster order (normals one row per coordinate).
    face_start : ndarray, int64 (C + 1,)
        Cluster ``j`` is faces ``face_start[j]:face_start[j + 1]``.
    centre, axis : ndarray, float64 (C, 3)
        Each cluster's centre and normal-cone axis.
    spread, reach : ndarray, float64 (C,)
        Largest ``|u - axis|`` over the cluster's unit normals, and largest
        distance from the centre to one of its face planes (both widened).
    exact : ndarray, bool (C,)
        Clusters with a face the bound does not cover (tiny or non-finite planes).
    max_norm : float
        Largest ``|n|`` of a covered face (overflow guard).
    pair_start, pair_a, pair_b, pair_edge
        Pairs of neighbouring faces inside one cluster, grouped by cluster
        (faces in cluster order, edges as in the table).
    group_start, group_a, group_b, cross_a, cross_b, cross_edge
        Pairs whose faces lie in two clusters, grouped by the two clusters
        (``group_a < group_b``).
    """

    normals: np.ndarray
    offsets: np.ndarray
    face_start: np.ndarray
    centre: np.ndarray
    axis: np.ndarray
    spread: np.ndarray
    reach: np.ndarray
    exact: np.ndarray
    max_norm: float
    pair_start: np.ndarray
    pair_a: np.ndarray
    pair_b: np.ndarray
    pair_edge: np.ndarray
    group_start: np.ndarray
    group_a: np.ndarray
    group_b: np.ndarray
    cross_a: np.ndarray
    cross_b: np.ndarray
    cross_edge: np.ndarray

    @property
    def n_clusters(self) -> int:
        return int(self.spread.shape[0])

    def silhouettes(self, eye: np.ndarray) -> np.ndarray:
        """Sorted unique silhouette edges seen from ``eye`` (model space), int64."""
        return self._walk(eye)[0]

    def states(self, eye: np.ndarray) -> np.ndarray:
        """Per cluster, int8: +1 if all its faces certainly face ``eye``, -1 if none
        does, 0 if the walk tests its faces one by one."""
        return self._walk(eye)[1]

    def _walk(self, eye: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        state = np.empty(self.n_clusters, np.int8)
        e = np.ascontiguousarray(np.asarray(eye, dtype=np.float32).reshape(3))
        edges = walk(e, self.normals, self.offsets, self.face_start,  # noqa: F821 (compiled)
                     self.centre, self.axis, self.spread, self.reach, self.exact,
                     self.max_norm, self.pair_start, self.pair_a, self.pair_b, self.pair_edge,
                     self.group_start, self.group_a, self.group_b,
                     self.cross_a, self.cross_b, self.cross_edge, state)
        return edges, state


def _input(a: np.ndarray, dtype: type) -> np.ndarray:
    """``a`` as the kernels take it: C-contiguous, writeable (a copy only when needed)."""
    return np.require(a, dtype, ("C", "W"))


def build_clusters(points: np.ndarray, edges: np.ndarray, pair_edge: np.ndarray,
                   pair_a: np.ndarray, pair_b: np.ndarray, face_normals: np.ndarray,
                   face_offsets: np.ndarray, size: int = CLUSTER_FACES) -> SilhouetteClusters:
    """Group an edge table's faces into clusters with facing bounds.

    Parameters
    ----------
    points, edges, pair_edge, pair_a, pair_b, face_normals, face_offsets
        The :class:`~tamgen.render.lines.edges.EdgeTable` fields of the same names. Not modified.
    size : int
        Faces per cluster.

    Returns
    -------
    SilhouetteClusters
    """
    if len(edges) >= 2 ** 31 or len(face_offsets) >= 2 ** 31:
        raise ValueError("meshes with 2**31 edges or faces are beyond the compiled walk")
    pair_edge, pair_a, pair_b = (_input(a, np.int64) for a in (pair_edge, pair_a, pair_b))
    normals = _input(face_normals, np.float32)
    points, edges = _input(points, np.float32), _input(edges, np.int64)
    order, corner = cluster_order(points, edges,  # noqa: F821 (compiled)
                                  pair_edge, pair_a, pair_b, len(face_offsets))
    bounds = cluster_bounds(order, corner, points, normals,  # noqa: F821 (compiled)
                            _input(face_offsets, np.float32), int(size))
    pairs = cluster_pairs(order, len(face_offsets), int(size),  # noqa: F821 (compiled)
                          pair_edge, pair_a, pair_b)
    fields = ("normals", "offsets", "face_start", "centre", "axis", "spread", "reach", "exact",
              "max_norm", "pair_start", "pair_a", "pair_b", "pair_edge", "group_start",
              "group_a", "group_b", "cross_a", "cross_b", "cross_edge")
    return SilhouetteClusters(**dict(zip(fields, (*bounds, *pairs), strict=True)))


__all__ = ["CLUSTER_FACES", "SilhouetteClusters", "build_clusters"]
