"""A rendered sketch frame as an SVG drawing (``tamgen render MESH -o drawing.svg``).

::

    from tamgen.render import Scene
    from tamgen.render.svg import render_svg
    scene = Scene(1024, 768)
    scene.set_mesh("goblet")
    drawing = render_svg(scene, paper="A4", plotter=False)
    open("goblet.svg", "w").write(drawing.svg)

* :mod:`.drawing`: the frame's strokes and lines as Inkscape layers; the lines
  are the scene's own visible runs (:mod:`tamgen.render.lines.chains`);
* :mod:`.surface_hatching`: with surface UVs, each visible patch's strokes
  carried onto the frame through the faces' texture-to-screen maps;
* :mod:`.frame_buffers`, :mod:`.patch_buffers`: the frame's per-pixel tone,
  depth and drawn patch, read back from the GPU so the SVG matches the PNG.

It draws a scene, so it sits above the rest of the previewer; the stroke
geometry and SVG text it writes with are the core's :mod:`tamgen.vector`.
"""

from __future__ import annotations

from typing import Any

__all__ = ["render_svg"]


def render_svg(*args: Any, **kwargs: Any):
    """See :func:`tamgen.render.svg.drawing.render_svg` (imported lazily: it needs OpenGL)."""
    from .drawing import render_svg as impl

    return impl(*args, **kwargs)
