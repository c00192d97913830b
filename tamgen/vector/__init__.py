"""A pack's strokes as vector shapes, and the SVG documents they are written in.

It owns the geometry that turns ``strokes.json`` into filled outlines and
centrelines (:mod:`.hatching`: placed, tiled, clipped to a tone in geometry),
seamless SVG tiles of a pack (:mod:`.tiles`, for ``export --format svg``),
SVG text with Inkscape layers, paper sizes and units (:mod:`.document`), and
pen-up travel ordering (:mod:`.ordering`).

Part of the core: it imports only ``tamgen``'s pack and stroke modules, never
the previewer.  Drawing a rendered frame as SVG uses these pieces from the
previewer's side: :mod:`tamgen.render.svg`.
"""
