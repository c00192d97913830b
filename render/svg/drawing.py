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

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from tamgen.render import camera
from tamgen.render.colors import parse_color
from tamgen.render.errors import RenderError
from tamgen.render.svg.frame_buffers import FrameBuffers, read_frame_buffers

from tamgen.vector import hatching
from tamgen.vector.document import (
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
               plotter: bool = False) -> Drawing:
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

    Returns
    -------
    Drawing
    """
    check_scene(scene)
    page = layout(scene.width, scene.height, paper, margin_mm)
    if scene.mesh is None:
        scene.set_mesh("goblet")
    if scene.pack is None:
        scene.set_pack("pencil")
    scene.draw()  # the PNG's own frame: its line runs are the drawing's lines
    line_runs = scene.last_line_runs
    frame = read_frame_buffers(scene)
    ink = _hex(parse_color(scene.ink))
    pen_mm = float(scene.line_width) * page.scale
    layers: list[Layer] = []
    stats: dict[str, Any] = {"hatching_paths": 0, "line_paths": 0,
                             "travel_before_mm": 0.0, "travel_after_mm": 0.0}

    level, tones = _hatching(scene, frame, plotter)
    stats["level"] = level
    for t, polys in enumerate(tones):
        paths, alphas = polys
        if plotter:
            style = {"fill": "none", "stroke": ink, "stroke-width": width_attr(pen_mm),
                     "stroke-linecap": "round", "stroke-linejoin": "round"}
        else:
            style = {"fill": ink, "stroke": "none"}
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
                         f"{scene.mesh.name} drawn with {scene.pack.name} by tamgen")
    stats["paths"] = stats["hatching_paths"] + stats["line_paths"]
    stats["travel_before_mm"] = round(stats["travel_before_mm"], 1)
    stats["travel_after_mm"] = round(stats["travel_after_mm"], 1)
    stats["bytes"] = len(svg.encode("utf-8"))
    return Drawing(svg=svg, stats=stats)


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
              plotter: bool) -> tuple[int, list[tuple[list[np.ndarray], list[float]]]]:
    """The mip level drawn and, per tone, its pieces (outlines or centrelines) and opacities."""
    if scene.uv == "surface":
        from .surface_hatching import surface_hatching

        return surface_hatching(scene, frame, plotter)
    pack = scene.pack
    assert pack is not None
    strokes = hatching.pack_strokes(pack)
    scale = float(scene.stroke_scale) * scene.sketch.depth_scale(scene.zoom)
    level = mip_level(scale, pack.n_levels)
    out: list[tuple[list[np.ndarray], list[float]]] = [([], []) for _ in range(pack.n_tones)]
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
    batch = hatching.place(chosen, pack.sizes[level], tile_px, origin, offsets,
                           hatching.ink_factor(pack, level), opaque=scene.tone == "threshold")
    r = hatching.reach(batch)
    near = ((batch.cx + r >= cols[0]) & (batch.cx - r <= cols[-1] + 1)
            & (batch.cy + r >= rows[0]) & (batch.cy - r <= rows[-1] + 1)
            & (batch.tone <= max_tone))
    batch = batch.take(np.flatnonzero(near))
    pieces = hatching.clip_to_tone(batch, frame.tone)
    shapes = (hatching.centrelines(batch, pieces) if plotter
              else hatching.outlines(batch, pieces))
    for k, shape in enumerate(shapes):
        row = pieces.row[k]
        t = int(batch.tone[row])
        out[t][0].append(shape)
        out[t][1].append(float(batch.alpha[row]))
    return level, out
