"""A scene's sketch frame as an SVG drawing (``tamgen render MESH -o drawing.svg``).

The scene draws its frame as for the PNG, which leaves the frame's lines
chained, cut to what its depth shows and cleaned of hooks (render/lines/chains.py):
those runs are the drawing's lines.  The frame is then rendered once more as
per-pixel tone (render/svg/frame_buffers.py); the pack's strokes are laid over it
as the sketch shader maps the texture (screen-space coordinates, the mip level
the frame's scale selects; or, with ``--uv surface``, through the lapped
patches onto the surface: render/svg/surface_hatching.py) and cut, in
geometry, to where the tone reaches each stroke's tone.  The SVG therefore
shows the PNG's tones and visibility by construction.  Every
hatching tone and every line set is its own Inkscape layer (one pen each),
and each layer's paths are ordered to cut pen-up travel.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from tamgen.render import camera
from tamgen.render.colors import parse_color
from tamgen.render.errors import RenderError
from tamgen.render.svg.frame_buffers import FrameBuffers, read_frame_buffers

from tamgen.vector import hatching
from tamgen.vector.brush import pack_brush
from tamgen.vector.document import (
    PX_MM,
    Layer,
    Page,
    layout,
    path_data,
    to_subunits,
    width_attr,
    write_document,
)
from tamgen.vector.ordering import order_paths, pen_up_travel

if TYPE_CHECKING:
    from tamgen.render.scene import Scene

LINE_SETS = ("silhouettes", "creases", "boundaries")
MAX_BATCH = 5000  # placed strokes clipped at once (their samples: ~20 MB per 1000 strokes)


@dataclass(frozen=True)
class Drawing:
    """An SVG drawing and what it holds.

    Attributes
    ----------
    svg : str
        The document.
    stats : dict
        ``paths``, ``hatching_paths``, ``line_paths``, ``level`` (the pack level
        drawn), ``travel_before_mm`` / ``travel_after_mm`` (pen-up travel in the
        generated and the optimised order) and ``bytes``.
    """

    svg: str
    stats: dict[str, Any]


def check_scene(scene: Scene) -> None:
    """Refuse what vector output cannot draw, in one line."""
    if scene.mode != "sketch":
        raise RenderError(f"SVG output draws sketch mode only, not mode {scene.mode!r}; "
                          "use mode 'sketch' (--mode sketch) or write a .png")
    if scene.uv not in ("screen", "surface"):
        raise RenderError(f"SVG output maps the pack with screen or surface coordinates, "
                          f"not uv {scene.uv!r}; use --uv screen or --uv surface, "
                          "or write a .png")


def mip_level(scale: float, n_levels: int) -> int:
    """The pack level GL's mip selection takes at ``scale`` screen px per texel."""
    lod = math.log2(1.0 / scale)
    return int(min(max(math.floor(lod + 0.5), 0), n_levels - 1))


def render_svg(scene: Scene, paper: str | None = None, margin_mm: float | None = None,
               plotter: bool = False, pixel_mm: float = PX_MM) -> Drawing:
    """Draw ``scene``'s frame as SVG.

    Parameters
    ----------
    scene : Scene
        In sketch mode with screen-space coordinates; its mesh and pack set.
    paper : str, optional
        ``A4``, ``A3``, ``letter``, ... or ``WxHmm``; default: the frame at 96 px/in.
    margin_mm : float, optional
        Blank border in mm (default 10 on paper, 0 without).
    plotter : bool
        Centrelines only, no fills, every path at the line width.
    pixel_mm : float
        Without paper: millimetres per frame pixel (default 96 px per inch; a
        frame drawn at a resolution scale S takes ``PX_MM / S``).

    Returns
    -------
    Drawing
    """
    check_scene(scene)
    page = layout(scene.width, scene.height, paper, margin_mm, pixel_mm)
    if scene.mesh is None:
        scene.set_mesh("goblet")
    if scene.pack is None:
        scene.set_pack("pencil")
    frame = read_frame_buffers(scene)
    line_runs = frame_line_runs(scene, frame)
    frame = dataclasses.replace(frame, depth=None)  # a print-sized frame's depth is large
    ink = _hex(parse_color(scene.ink))
    pen_mm = float(scene.line_width) * page.scale
    layers: list[Layer] = []
    stats: dict[str, Any] = {"hatching_paths": 0, "line_paths": 0,
                             "travel_before_mm": 0.0, "travel_after_mm": 0.0}

    level, tones = _hatching(scene, frame, plotter)
    stats["level"] = level
    pen_px = float(scene.line_width)
    for t, drawn in enumerate(tones):
        if plotter:
            # One pen at the line width lays the PNG's ink: strokes thinner than the pen
            # are dropped (evenly), a brush wider than it is filled with side-by-side lines.
            costs = [hatching.pen_ink(hatching.pen_passes(o, 1), pen_px) for o in drawn.shapes]
            most = [hatching.pen_fit(o, pen_px) for o in drawn.shapes]
            passes = hatching.plotter_passes(drawn.ink, costs, most)
            drawn = hatching.ToneShapes(
                [hatching.pen_passes(drawn.shapes[i], int(passes[i]))
                 for i in np.flatnonzero(passes).tolist()])
        paths, alphas = drawn.shapes, drawn.alphas
        if plotter:
            style = {"fill": "none", "stroke": ink, "stroke-width": width_attr(pen_mm),
                     "stroke-linecap": "round", "stroke-linejoin": "round"}
        else:
            style = {"fill": ink, "stroke": "none"}
            if pack_brush(scene.pack) is not None:  # traced contours of several loops
                style["fill-rule"] = "evenodd"
        layer = _layer(f"tone {t}", style, paths, {} if plotter else {"fill-opacity": alphas},
                       page, closed=not plotter,
                       stats=stats)
        stats["hatching_paths"] += len(layer.paths)
        layers.append(layer)

    line_colour = _hex(parse_color(scene.line_color))
    width_mm = pen_mm
    for name in LINE_SETS:
        if name not in line_runs:
            continue
        runs = [r.points[:, :2] for r in line_runs[name]]
        style = {"fill": "none", "stroke": line_colour, "stroke-width": width_attr(width_mm),
                 "stroke-linecap": "butt", "stroke-linejoin": "miter",
                 "stroke-miterlimit": "2"}
        per_path = {}
        if scene.depth_scaled_lines and not plotter:
            # As the GL pass thins them: nominal width at the reference distance.
            ref = camera.camera_distance(scene.width, scene.height, 1.0)
            per_path["stroke-width"] = [
                float(width_attr(width_mm * np.clip(ref / r.points[:, 3].mean(), 0.25, 4.0)))
                for r in line_runs[name]]
        layer = _layer(name, style, runs, per_path, page, closed=False, stats=stats)
        stats["line_paths"] += len(layer.paths)
        layers.append(layer)

    unit = "mm"
    svg = write_document(layers, page.width_mm, page.height_mm, unit,
                         _title(scene, plotter, [layer.name for layer in layers[len(tones):]]))
    stats["paths"] = stats["hatching_paths"] + stats["line_paths"]
    stats["travel_before_mm"] = round(stats["travel_before_mm"], 1)
    stats["travel_after_mm"] = round(stats["travel_after_mm"], 1)
    stats["bytes"] = len(svg) if svg.isascii() else len(svg.encode("utf-8"))
    return Drawing(svg=svg, stats=stats)


def frame_line_runs(scene: Scene, frame: FrameBuffers) -> dict[str, list[Any]]:
    """The frame's lines as the line pass draws them: chained, cut to what the depth
    shows, cleaned of hooks (render/lines/chains.py), in frame pixels.

    Tested against the frame's depth array rather than drawn, so a print-sized
    frame needs no multisampled framebuffer of its size.
    """
    from tamgen.render.lines import chains

    edges = scene.edges
    if edges is None:
        return {}
    sets = scene.line_sets(frame.eye)
    if not sum(len(ids) for ids in sets.values()):
        return {}
    return chains.frame_lines(edges.points, edges.edges, sets, frame.mv, frame.proj,
                              frame.depth, float(scene.line_width)).runs


def _title(scene: Scene, plotter: bool, line_sets: list[str]) -> str:
    """What the drawing is and holds: ``goblet drawn with mybrush by tamgen: ...``."""
    assert scene.mesh is not None and scene.pack is not None
    kind = "centrelines" if plotter else "filled outlines"
    if not plotter and pack_brush(scene.pack) is not None:
        kind = "the stroke image's traced contours"
    lines = f", and {', '.join(line_sets)}" if line_sets else ""
    return (f"{scene.mesh.name} drawn with {scene.pack.name} by tamgen: hatching as {kind}, "
            f"one layer per tone of {scene.pack.n_tones} ({scene.uv} coordinates){lines}")


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _layer(name: str, style: dict[str, str], polylines: list[np.ndarray],
           per_path: dict[str, list[float]], page: Page, closed: bool,
           stats: dict[str, Any]) -> Layer:
    """Order, dedupe and write one layer's polylines (frame pixels) on the page."""
    if not polylines:
        return Layer(name, style, [], {k: [] for k in per_path})
    on_page = [page.to_page(p) for p in polylines]
    if closed:
        # Filled outlines: the pen's path is the centreline, whose ends sit at the
        # middle of each outline's two halves.
        half = [len(p) // 2 for p in on_page]
        starts = np.array([0.5 * (p[0] + p[-1]) for p in on_page])
        ends = np.array([0.5 * (p[h - 1] + p[h]) for p, h in zip(on_page, half)])
    else:
        starts = np.array([p[0] for p in on_page])
        ends = np.array([p[-1] for p in on_page])
    stats["travel_before_mm"] += pen_up_travel(starts, ends)
    order, reverse = order_paths(starts, ends)
    ordered_starts = np.where(reverse[order, None], ends[order], starts[order])
    ordered_ends = np.where(reverse[order, None], starts[order], ends[order])
    stats["travel_after_mm"] += pen_up_travel(ordered_starts, ordered_ends)
    pts = [to_subunits(on_page[i][::-1] if reverse[i] and not closed else on_page[i])
           for i in order.tolist()]
    d = path_data(pts, closed)
    seen: set[str] = set()
    keep = []
    for k, text in enumerate(d):
        if text not in seen:  # the same path twice draws the same line twice
            seen.add(text)
            keep.append(k)
    values = {attr: [round(float(v[order[k]]), 3) for k in keep] for attr, v in per_path.items()}
    return Layer(name, style, [d[k] for k in keep], values)


def _hatching(scene: Scene, frame: FrameBuffers,
              plotter: bool) -> tuple[int, list[hatching.ToneShapes]]:
    """The mip level drawn and, per tone, its pieces (outlines or centrelines), opacities, ink."""
    if scene.uv == "surface":
        from .surface_hatching import surface_hatching

        return surface_hatching(scene, frame, plotter)
    pack = scene.pack
    assert pack is not None
    strokes = hatching.pack_strokes(pack)
    scale = float(scene.stroke_scale) * scene.sketch.depth_scale(scene.zoom)
    level = mip_level(scale, pack.n_levels)
    out = [hatching.ToneShapes() for _ in range(pack.n_tones)]
    covered = np.isfinite(frame.tone)
    if not covered.any():
        return level, out
    max_tone = int(math.ceil(float(np.nanmax(frame.tone))))
    chosen = hatching.level_strokes(strokes, level, pack.n_tones - 1)
    if not chosen:
        return level, out
    tile_px = pack.sizes[0] * scale
    origin = (0.5 * frame.width, 0.5 * frame.height)
    rows = np.flatnonzero(covered.any(axis=1))
    cols = np.flatnonzero(covered.any(axis=0))
    reach = max(s.length for s in chosen) * tile_px + tile_px
    i0 = math.floor((cols[0] - origin[0] - reach) / tile_px)
    i1 = math.ceil((cols[-1] + 1 - origin[0] + reach) / tile_px)
    j0 = math.floor((rows[0] - origin[1] - reach) / tile_px)
    j1 = math.ceil((rows[-1] + 1 - origin[1] + reach) / tile_px)
    offsets = np.array([(i, j) for j in range(j0, j1 + 1) for i in range(i0, i1 + 1)])
    ink = hatching.ink_factor(pack, level)
    k = tile_px / pack.sizes[level]  # drawing pixels per level pixel
    brush = pack_brush(pack, max(s.length for s in chosen) * tile_px,
                       max(s.width for s in chosen) * k)
    # A print-sized frame holds many repeats of the tile: they are placed, clipped and
    # outlined a few at a time, so the samples along the strokes never all exist at once.
    # Both tone modes draw every stroke at its own ink: the threshold map shows the
    # pack's own images, whole strokes turning on in the generator's order (as cut here).
    per_chunk = max(1, MAX_BATCH // len(chosen))
    for first in range(0, len(offsets), per_chunk):
        batch = hatching.place(chosen, pack.sizes[level], tile_px, origin,
                               offsets[first:first + per_chunk], ink)
        r = hatching.reach(batch)
        near = ((batch.cx + r >= cols[0]) & (batch.cx - r <= cols[-1] + 1)
                & (batch.cy + r >= rows[0]) & (batch.cy - r <= rows[-1] + 1)
                & (batch.tone <= max_tone))
        if not near.any():
            continue
        batch = batch.take(np.flatnonzero(near))
        pieces = hatching.clip_to_tone(batch, frame.tone)
        if plotter:
            # Outlines, each with the ink the raster lays for its piece: render_svg
            # draws the pen lines along them that lay as much.
            fill = hatching.outline_ink(batch, pieces.row, brush)
            for j, outline in enumerate(hatching.outlines(batch, pieces)):
                row = pieces.row[j]
                out[int(batch.tone[row])].add(outline, float(batch.alpha[row]),
                                              hatching.polygon_area(outline) * fill[j])
            continue
        shapes = hatching.filled_shapes(batch, pieces, brush)
        # A wide stroke's sides reach past the silhouette where its centreline was cut:
        # drawn in onto the model, where the PNG draws them.
        cx, cy = batch.axis(np.repeat(pieces.row[shapes.piece], shapes.counts), shapes.u)
        xy = hatching.pull_inside(shapes.xy, np.stack([cx, cy], axis=1),
                                  lambda pts, _: _on_model(frame.tone, pts))
        for poly, j, alpha in zip(shapes.polygons(xy), shapes.piece.tolist(),
                                  shapes.alpha.tolist()):
            out[int(batch.tone[pieces.row[j]])].add(poly, alpha)
    return level, out


def _on_model(tone: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Whether frame points ``pts`` fall on the model (its tone is NaN off it)."""
    h, w = tone.shape
    ix, iy = np.floor(pts[:, 0]).astype(np.int64), np.floor(pts[:, 1]).astype(np.int64)
    on = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    on[on] = np.isfinite(tone[iy[on], ix[on]])
    return on
