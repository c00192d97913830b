"""One scale for the whole drawing: ``render --scale S`` and ``--dpi D --paper A4``.

A frame drawn S times larger is the 1x drawing at S times the detail: the
frame is ``--size`` times S pixels, the lines are S times as wide, the pack's
strokes S times as long and as wide on screen (the pack re-baked at the
nearest power-of-two size, :mod:`tamgen.scaled_pack`, so they stay crisp), and
with surface coordinates the same number of tiles lie across the model.  The
darkness of the drawing therefore stays that of the 1x frame.

``--dpi D`` with a paper size picks S so that the ``--size`` drawing fills
the paper inside its margin at D dots per inch; a PNG is then the whole
page, tagged with its resolution, and an SVG's page is the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

MAX_FRAME = 8192  # pixels a side


@dataclass(frozen=True)
class PrintFrame:
    """The frame to draw and, for ``--dpi``, the page it lands on.

    Attributes
    ----------
    size : (int, int)
        The frame in pixels.
    scale : float
        Frame pixels per pixel of the ``--size`` drawing.
    dpi : float or None
        Dots per inch of the output (``--dpi``; for ``--scale`` alone, 96 x S).
    page : (int, int) or None
        A PNG page's size in pixels (``--dpi`` with a paper size).
    offset : (int, int)
        Where the frame's top-left corner lands on the page.
    """

    size: tuple[int, int]
    scale: float
    dpi: float | None = None
    page: tuple[int, int] | None = None
    offset: tuple[int, int] = (0, 0)


class ScaleError(ValueError):
    """A scale, dpi or paper that gives no frame we can draw (a usage mistake)."""


def print_frame(size: tuple[int, int], scale: float | None, dpi: float | None,
                paper: str | None, margin_mm: float | None) -> PrintFrame:
    """The frame (and page) that ``--size``, ``--scale``, ``--dpi`` and ``--paper`` ask for.

    Raises
    ------
    ScaleError
        When both a scale and a dpi are given, a dpi has no paper size, or
        the frame would be larger than :data:`MAX_FRAME` a side.
    """
    from tamgen.vector.document import layout, parse_paper

    if scale is not None and dpi is not None:
        raise ScaleError("--scale and --dpi both set the drawing's scale; give one")
    if dpi is None:
        s = 1.0 if scale is None else float(scale)
        frame = _frame(size, s, "--scale")
        return PrintFrame(frame, s, None if scale is None else 96.0 * s)
    if paper is None:
        raise ScaleError(f"--dpi {dpi:g} needs a paper size to fill: add --paper A4 "
                         "(A5, A3, A2, letter, legal, tabloid or WxHmm)")
    page = layout(size[0], size[1], paper, margin_mm)  # paper turned to the frame, inside margin
    s = page.scale * float(dpi) / 25.4  # frame pixels per --size pixel
    frame = _frame(size, s, f"--dpi {dpi:g} on {paper}")
    w_mm, h_mm, named = parse_paper(paper)
    if named and (size[0] > size[1]) != (w_mm > h_mm):
        w_mm, h_mm = h_mm, w_mm
    page_px = (round(w_mm / 25.4 * dpi), round(h_mm / 25.4 * dpi))
    offset = ((page_px[0] - frame[0]) // 2, (page_px[1] - frame[1]) // 2)
    return PrintFrame(frame, frame[0] / size[0], float(dpi), page_px, offset)


def _frame(size: tuple[int, int], s: float, what: str) -> tuple[int, int]:
    w, h = max(1, round(size[0] * s)), max(1, round(size[1] * s))
    if max(w, h) > MAX_FRAME:
        most = MAX_FRAME / max(size)
        raise ScaleError(f"{what} makes a {w}x{h} frame, more than {MAX_FRAME} pixels a side; "
                         f"use a scale up to {math.floor(most * 100) / 100:g} for "
                         f"--size {size[0]}x{size[1]}, or a smaller --size")
    if min(w, h) < 16:
        raise ScaleError(f"{what} makes a {w}x{h} frame, less than 16 pixels a side; "
                         "use a larger scale or --size")
    return w, h


def apply_scale(scene: Any, opts: dict[str, Any], scale: float, quiet: bool) -> None:
    """Grow the scene's lines, strokes and tiles by ``scale`` (its pack set, frame sized).

    The pack is re-baked at the power-of-two size nearest its magnification
    (under a progress bar the first time; then from the cache); what is left
    over goes into the texture coordinates' scale.
    """
    if scale == 1.0:
        return
    scene.lines.width = float(opts["line_width"]) * scale
    if opts["mode"] != "sketch" or scene.pack is None:
        return
    from tamgen.progress import progress_bar
    from tamgen.scaled_pack import baked_size, scaled_pack

    from ..surface.mapping import default_tiles

    sketch = scene.sketch
    pack = scene.pack
    own = pack.sizes[0]
    stroke_scale = float(opts["stroke_scale"])
    uv = opts["uv"]
    magnification = stroke_scale * scale if uv == "screen" else scale
    size = baked_size(pack, magnification)
    if size != own:
        with progress_bar(pack.n_tones, f"drawing {pack.name} at {size} px for --scale",
                          quiet) as bar:
            scene.set_pack(scaled_pack(pack, size, progress=bar.update))
    elif not pack.strokes and magnification > math.sqrt(2.0):
        scene.notes.append(f"note: pack {pack.name} has no strokes.json to redraw at this "
                           "scale; its images are magnified")
    grown = size / own
    if uv == "screen":
        sketch.stroke_scale = stroke_scale * scale / grown
    elif uv == "surface" and opts.get("tiles") is None:
        # The same tiles across the model as the 1x drawing's (default_tiles follows the
        # pack's size and the frame's).
        sketch.tiles = default_tiles(own, (scene.width / scale, scene.height / scale),
                                     float(scene.zoom))
