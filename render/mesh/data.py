"""``MeshData``: a triangle mesh as the previewer draws it (the type every mesh stage shares).

It sits alone so that reading (:mod:`.meshes`), shading normals
(:mod:`.normals`) and refining (:mod:`.refine`) can all name it without
importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .normals import Topology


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
        (:mod:`render.normals`).  ``None`` when no vertex has its own.
    topology : render.normals.Topology or None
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
