"""Vector output: a sketch frame as SVG, and pack tiles as SVG.

::

    from tamgen.render import Scene
    from tamgen.svg import render_svg
    scene = Scene(1024, 768)
    scene.set_mesh("goblet")
    drawing = render_svg(scene, paper="A4", plotter=False)
    open("goblet.svg", "w").write(drawing.svg)

Modules: ``document`` (SVG text, layers, paper and units), ``hatching`` (pack
strokes as outlines and centrelines, clipped in geometry), ``ordering``
(pen-up travel), ``drawing`` (a scene's frame: its lines are the scene's own
visible runs, render/chains.py) and ``tiles`` (pack tiles for the export).
"""

from __future__ import annotations

from typing import Any

__all__ = ["render_svg"]


def render_svg(*args: Any, **kwargs: Any):
    """See :func:`tamgen.svg.drawing.render_svg` (imported lazily: it needs OpenGL)."""
    from .drawing import render_svg as impl

    return impl(*args, **kwargs)
