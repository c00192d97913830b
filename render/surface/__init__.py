"""Surface coordinates for hatching on the surface (``--uv surface``), after Praun et al.

A mesh's direction field (:mod:`.direction_field`: curvature directions
smoothed as a cross field, or a fixed direction) and its lapped-texture
patches (:mod:`.lapped`), computed once per mesh and parameters and cached on
disk (:mod:`.mapping`, ``surface_map``); the sparse solves both use
(:mod:`.sparse_solve`), the compiled per-face loops (:mod:`.kernels`), the
patch borders' fray (:mod:`.layers`) and the cache entry's compact form
(:mod:`.store`).  :class:`~.mapping.SurfaceDraw` holds the GPU buffers the
sketch shader's surface path reads, and :mod:`.tone` the threshold tone drawn
ahead for it.

::

    from tamgen.render.surface import surface_map
    smap = surface_map("spring")      # cached; direction=, seed=
    smap.uv, smap.directions

It imports the mesh package and GL plumbing, never the materials or the scene.
"""

from __future__ import annotations

from .mapping import STAGES, SurfaceMap, surface_map

__all__ = ["STAGES", "SurfaceMap", "surface_map"]
