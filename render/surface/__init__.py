"""Surface coordinates for hatching on the surface (``--uv surface``), after Praun et al.

A mesh's direction field (:mod:`.direction_field`: curvature directions
smoothed as a cross field, or a fixed direction) and its lapped-texture
patches (:mod:`.lapped`), computed once per mesh and parameters and cached on
disk (:mod:`.mapping`, ``surface_map``); the sparse solves both use
(:mod:`.sparse_solve`), the compiled per-face loops (:mod:`.kernels`), the
patch borders' fray (:mod:`.layers`) and the cache entry's compact form
(:mod:`.store`).  :mod:`.draw` lays a map out as the sketch shader's surface
path reads it (:class:`~.draw.SurfaceDraw`, its GPU buffers; the vertex columns
that the glTF asset and the web export write) and chooses its sampling.

::

    from tamgen.render.surface import surface_map
    smap = surface_map("spring")      # cached; direction=, seed=
    smap.uv, smap.directions

It imports the mesh package and GL plumbing, never the materials or the scene.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["STAGES", "SURFACE_QUALITIES", "SurfaceMap", "surface_map"]

# The surface sampling's settings (SketchMaterial.surface_quality, draw.resolve_quality),
# here so that a material can name them without importing the mapping.
SURFACE_QUALITIES = ("auto", "speed", "quality")

if TYPE_CHECKING:
    from .mapping import STAGES, SurfaceMap, surface_map


def __getattr__(name: str):
    # Loaded on first use: every sketch render parses --direction (.direction_field),
    # and only a --uv surface one needs the mapping and what it imports.
    if name in __all__:
        from . import mapping

        return getattr(mapping, name)
    raise AttributeError(f"module 'tamgen.render.surface' has no attribute {name!r}")
