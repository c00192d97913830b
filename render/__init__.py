"""The moderngl previewer: a mesh shaded by a material (sketch, toon, Lambert), with its lines.

::

    from tamgen.render import Scene
    from tamgen.render.materials import SketchMaterial
    scene = Scene(width=1024, height=768)
    scene.set_mesh("goblet")          # a bundled model, a mesh file or a trimesh.Trimesh
    scene.material = SketchMaterial("pencil", uv="surface")
    scene.lighting.direction = (-60.0, 20.0)   # azimuth, elevation in degrees
    image = scene.render()            # (768, 1024, 3) uint8

Packages, each saying in its ``__init__`` what it owns and what it may import:
``materials`` (how a surface is shaded), ``lines`` (silhouettes, creases,
boundaries), ``surface`` (surface coordinates for hatching), ``mesh``
(reading and preparing meshes), ``gl`` (the GL context and programs); above
them the scene writers ``svg`` and ``web`` and the application ``app``.  The
previewer imports the core (``tamgen``), never the command line.

Importing the package is cheap; OpenGL is loaded on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["Scene"]

if TYPE_CHECKING:
    from .scene import Scene


def __getattr__(name: str):
    if name == "Scene":
        from .scene import Scene
        return Scene
    raise AttributeError(f"module 'tamgen.render' has no attribute {name!r}")
