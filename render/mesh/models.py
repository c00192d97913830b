"""Bundled procedural models, generated in code so that no download is ever needed.

Each model is a closed, consistently wound triangle mesh of a few thousand
triangles, like the models of the seed system (its goblet had 3,100).
Models are built once per process and cached; callers get copies.  The
builders are :mod:`.shapes` and :mod:`.vehicles`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..errors import MeshNotFoundError
from .shapes import cc_cube, cross, fractal, goblet, spring
from .vehicles import vw, x29

if TYPE_CHECKING:
    import trimesh


_MODELS: dict[str, tuple[Callable[[], trimesh.Trimesh], str]] = {
    "goblet": (goblet, "a goblet, surface of revolution (about 3k triangles)"),
    "x29": (x29, "a jet with forward-swept wings, canards and one tail fin"),
    "fractal": (fractal, "a block of fractal terrain with many silhouette edges"),
    "cc-cube": (cc_cube, "a cube (2x2 quads a face) refined by three steps of Catmull-Clark"),
    "cross": (cross, "a 3D cross: six square arms around a cube, flat faces"),
    "vw": (vw, "a Beetle-shaped car: round body, four fenders, wheels, running boards"),
    "spring": (spring, "a helical tube with capped ends"),
}


def list_models() -> list[str]:
    """Names of the bundled models, in display order.

    Returns
    -------
    list of str
    """
    return list(_MODELS)


def describe_model(name: str) -> str:
    """One line describing the bundled model ``name``."""
    return _MODELS[name][1]


@functools.cache
def _cached(name: str) -> trimesh.Trimesh:
    return _MODELS[name][0]()


def load_model(name: str) -> trimesh.Trimesh:
    """A bundled model as a new trimesh object.

    Parameters
    ----------
    name : str
        One of :func:`list_models`.

    Returns
    -------
    trimesh.Trimesh
        A copy; changing it does not change later calls.

    Raises
    ------
    MeshError
        For an unknown name, listing the known ones.
    """
    if name not in _MODELS:
        raise MeshNotFoundError(f"unknown model {name!r}; choose one of {', '.join(_MODELS)} "
                        "or give a mesh file")
    model = _cached(name)
    copy = model.copy()
    if "vertex_normals" in model._cache.cache:
        # trimesh keeps given normals only in its cache, which copy() drops;
        # the models that give normals (flat pieces, smooth terrain) mean them.
        copy.vertex_normals = np.array(model.vertex_normals)
    return copy
