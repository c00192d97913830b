"""The edge table of a mesh and the per-frame silhouette walk.

The table is built once per mesh.  Vertices are welded by position first, so
files that split vertices along UV or normal seams (and STL, which shares
none) still get their real topology.  Each undirected edge keeps all of its
faces: one (boundary), two (manifold) or more (non-manifold).  An edge with
``k`` faces is stored as the ``k - 1`` pairs of neighbours in a sorted list of
those faces; an edge is a silhouette when any pair has one front-facing and
one back-facing face, and if the faces mix front and back at all, some
neighbouring pair does — so the walk stays a plain comparison per pair.

The reference system walks every edge each frame, and so does
:meth:`EdgeTable.silhouettes_reference` (numpy).  :meth:`EdgeTable.silhouettes`
does so only for small meshes; from the second walk of a larger one on, it
culls clusters of faces that are certainly all front- or all back-facing
(:mod:`tamgen.render.lines.silhouette_kernels`), with the same answer bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..mesh.weld import weld

if TYPE_CHECKING:
    from .silhouette_kernels import SilhouetteClusters

# Below this many faces the numpy walk takes a tenth of a millisecond: the compiled
# walk would save nothing worth loading numba or building clusters for.
COMPILED_WALK_FACES = 20_000


@dataclass(frozen=True)
class EdgeTable:
    """Edges of a welded mesh with their faces.

    Attributes
    ----------
    points : ndarray, float32 (W, 3)
        Welded vertex positions.
    edges : ndarray, int64 (E, 2)
        Welded vertex indices of every undirected edge.
    pair_edge, pair_a, pair_b : ndarray, int64 (P,)
        For every pair of neighbouring faces of an edge: the edge and the faces.
    boundary : ndarray, int64
        Edges with exactly one face.
    face_normals : ndarray, float32 (G, 3)
        Unnormalised normals of the non-degenerate faces (by winding).
    face_offsets : ndarray, float32 (G,)
        ``dot(normal, first vertex)`` of every face, so facing is one mat-vec.
    non_manifold : bool
        Whether any edge has more than two faces.
    """

    points: np.ndarray
    edges: np.ndarray
    pair_edge: np.ndarray
    pair_a: np.ndarray
    pair_b: np.ndarray
    boundary: np.ndarray
    face_normals: np.ndarray
    face_offsets: np.ndarray
    non_manifold: bool
    # Whether the mesh was walked, and the culled walk's clusters (see silhouettes).
    _walks: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    def facing(self, eye: np.ndarray) -> np.ndarray:
        """Which faces face the point ``eye`` (model space), as booleans.

        ``(n0 e0 + n1 e1) + n2 e2 > d`` in float32, one rounding per operation:
        the compiled walk evaluates the same expression, so both decide every
        face alike (a BLAS mat-vec would fuse multiply-adds, differently per CPU).
        """
        e = np.asarray(eye, dtype=np.float32).reshape(3)
        n = self.face_normals
        with np.errstate(over="ignore", invalid="ignore"):  # far-off eyes: as float32 says
            return (n[:, 0] * e[0] + n[:, 1] * e[1]) + n[:, 2] * e[2] > self.face_offsets

    def silhouettes(self, eye: np.ndarray) -> np.ndarray:
        """Indices of the edges between a front- and a back-facing face seen from ``eye``.

        The same edges as :meth:`silhouettes_reference`.  Meshes of
        ``COMPILED_WALK_FACES`` faces or more are walked by the culled, compiled
        walk from the second call on; the first call (all a one-shot render
        needs) is the numpy walk, so it pays neither for the clusters nor for
        loading numba.

        Parameters
        ----------
        eye : array-like (3,)
            The camera position in model space (perspective-correct facing).

        Returns
        -------
        ndarray of int64
            Sorted, unique edge indices.
        """
        walks = self._walks
        if len(self.face_offsets) < COMPILED_WALK_FACES or (
                "clusters" not in walks and not walks.get("walked")):
            walks["walked"] = True
            return self.silhouettes_reference(eye)
        return self.silhouette_clusters().silhouettes(eye)

    def silhouettes_reference(self, eye: np.ndarray) -> np.ndarray:
        """:meth:`silhouettes` by brute force in numpy: every face, every pair, every frame."""
        front = self.facing(eye)
        mixed = front[self.pair_a] != front[self.pair_b]
        hit = self.pair_edge[mixed]
        return np.unique(hit) if self.non_manifold else hit

    def silhouette_clusters(self) -> SilhouetteClusters:
        """The faces grouped for the culled walk (built on first use, then kept)."""
        clusters = self._walks.get("clusters")
        if clusters is None:
            from .silhouette_kernels import build_clusters

            clusters = build_clusters(self.points, self.edges, self.pair_edge, self.pair_a,
                                      self.pair_b, self.face_normals, self.face_offsets)
            self._walks["clusters"] = clusters
        return clusters

    def creases(self, angle_deg: float) -> np.ndarray:
        """Edges whose dihedral angle (between face normals) exceeds ``angle_deg``."""
        n = self.face_normals / np.maximum(
            np.linalg.norm(self.face_normals, axis=1, keepdims=True), 1e-30)
        cos = np.einsum("ij,ij->i", n[self.pair_a], n[self.pair_b])
        hit = self.pair_edge[cos < np.cos(np.radians(angle_deg))]
        return np.unique(hit)

    def segments(self, edge_ids: np.ndarray) -> np.ndarray:
        """End points of edges as a float32 (n, 6) array, ready to upload."""
        ends = self.points[self.edges[edge_ids]]
        return np.ascontiguousarray(ends.reshape(-1, 6), dtype=np.float32)


def build_edge_table(positions: np.ndarray, faces: np.ndarray) -> EdgeTable:
    """Build the edge table of a triangle mesh.

    Parameters
    ----------
    positions : ndarray (V, 3)
        Not modified.
    faces : ndarray of int (F, 3)
        Not modified. Degenerate faces (two corners welded together) are skipped.

    Returns
    -------
    EdgeTable
    """
    points, remap = weld(positions)
    tri = remap[np.asarray(faces, dtype=np.int64)]
    ok = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[ok]
    p = points.astype(np.float64)
    normals = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    keep = np.linalg.norm(normals, axis=1) > 0.0  # zero-area faces have no facing
    tri, normals = tri[keep], normals[keep]
    offsets = np.einsum("ij,ij->i", normals, p[tri[:, 0]])

    n_f = len(tri)
    a = tri.ravel()
    b = tri[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * np.int64(len(points)) + hi
    face = np.repeat(np.arange(n_f, dtype=np.int64), 3)
    order = np.lexsort((face, key))
    key, face = key[order], face[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    edge_id = np.cumsum(np.r_[True, key[1:] != key[:-1]]) - 1
    ukey = key[starts]
    edges = np.stack([ukey // len(points), ukey % len(points)], axis=1)
    same = key[1:] == key[:-1]
    pair_a, pair_b, pair_edge = face[:-1][same], face[1:][same], edge_id[:-1][same]
    counts = np.diff(np.r_[starts, len(key)])
    return EdgeTable(
        points=points,
        edges=edges,
        pair_edge=pair_edge,
        pair_a=pair_a,
        pair_b=pair_b,
        boundary=np.flatnonzero(counts == 1),
        face_normals=np.ascontiguousarray(normals, dtype=np.float32),
        face_offsets=np.ascontiguousarray(offsets, dtype=np.float32),
        non_manifold=bool(np.any(counts > 2)),
    )
