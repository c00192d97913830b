"""``MeshData`` and its ``Topology``: a triangle mesh as the previewer draws it.

These are the types every mesh stage shares; they sit alone so that reading
(:mod:`.meshes`), shading normals (:mod:`.normals`, which computes a
:class:`Topology`) and refining (:mod:`.refine`) can all name them without
importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class MeshData:
    """A triangle mesh ready to draw, centred at the origin inside the unit sphere.

    Attributes
    ----------
    positions : ndarray, float32 (V, 3)
    normals : ndarray, float32 (V, 3)
        Unit vertex normals (the file's, or corner-angle weighted smooth ones),
        pointing the way the faces wind.
    faces : ndarray, uint32 (F, 3)
    uv : ndarray, float32 (V, 2) or None
        The mesh's own texture coordinates, when it has them.
    colors : ndarray, float32 (V, 3) or None
        Linear 0..1 material colour per vertex (vertex, face or material
        colour of the file), ``None`` when the file has none.
    name : str
    normals_given : ndarray of bool (V,) or None
        Vertices whose normals the file (or trimesh object) carried; the
        others have smooth ones and are split by the scene's smoothing angle
        (:mod:`tamgen.render.mesh.normals`).  ``None`` when no vertex has its own.
    topology : Topology or None
        Welded connectivity, computed once for orientation and normal splitting.
    base_color : ndarray, uint8 (H, W, 3) or None
        The base-colour texture (top row first) that ``uv`` maps onto the
        surface, when the file has one (one texture per mesh).
    """

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None
    colors: np.ndarray | None
    name: str
    normals_given: np.ndarray | None = None
    topology: Topology | None = field(default=None, repr=False, compare=False)
    base_color: np.ndarray | None = None

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])


@dataclass(frozen=True)
class Topology:
    """The welded connectivity of a mesh and its per-face geometry.

    Attributes
    ----------
    n_points : int
        Vertices after welding by position.
    tri : ndarray, int64 (F, 3)
        Faces in welded vertex ids.
    unit : ndarray, float64 (F, 3)
        Unit face normals by winding (zero for zero-area faces).
    angles : ndarray, float64 (F, 3)
        Interior angle at every corner (the weight of a face in a vertex normal).
    first, second : ndarray, int64 (P,)
        Half-edges (``3 * face + k`` runs from corner ``k`` to corner
        ``k + 1``) of every edge with exactly two faces wound against each
        other, as in a consistently wound surface.
    unpaired : ndarray, int64
        Every other half-edge: boundary, non-manifold or wound against its
        neighbour.  Faces never join across them.
    shell : ndarray, int64 (F,)
        Connected piece of every face.
    open_shell : ndarray of bool (S,)
        Shells with a boundary, non-manifold or inconsistently wound edge.
    """

    n_points: int
    tri: np.ndarray
    unit: np.ndarray
    angles: np.ndarray
    first: np.ndarray
    second: np.ndarray
    unpaired: np.ndarray
    shell: np.ndarray
    open_shell: np.ndarray

    @property
    def closed(self) -> bool:
        """Every shell closed and consistently wound: no back face shows from outside."""
        return not bool(self.open_shell.any())

    def rotated(self, rotation: np.ndarray) -> Topology:
        """The topology of the mesh turned by the proper rotation ``rotation`` (3, 3)."""
        unit = self.unit @ np.asarray(rotation, dtype=np.float64).T
        return replace(self, unit=unit)
