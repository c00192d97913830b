"""The moderngl previewer: sketch and cartoon shading with silhouette edges.

::

    from tamgen.render import Scene
    scene = Scene(width=1024, height=768)
    scene.set_mesh("goblet")          # a bundled model, a mesh file or a trimesh.Trimesh
    scene.set_pack("pencil")          # a bundled pack, a pack folder or a tamgen.Pack
    scene.mode = "toon"
    scene.light = (-60.0, 20.0)       # azimuth, elevation in degrees
    image = scene.render()            # (768, 1024, 3) uint8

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
