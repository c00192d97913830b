"""A pack's images as SVG tiles (``tamgen export PACK --format svg``).

``tone{t}_mip{m}.svg`` holds every stroke of that image: the strokes of tones
0..t introduced at level m or coarser (nesting).  A stroke that crosses the
tile's edge is written as the wrapped pieces that show, each clipped in
geometry to the tile, so the tile repeats seamlessly as the PNG does.
``layers_mip{m}.svg`` holds level m with one Inkscape layer per tone, each
with only the strokes that tone introduced: showing layers 0..t draws tone t.
"""

from __future__ import annotations

import numpy as np

from ..pack import Pack
from ..strokes import Stroke
from . import hatching
from .brush import pack_brush
from .document import Layer, path_data, to_subunits, write_document


def level_pieces(pack: Pack, strokes: list[Stroke], level: int
                 ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Clipped outline pieces of every stroke drawn into ``level``, in level pixels.

    Returns
    -------
    polygons : list of ndarray (n, 2)
    tone : ndarray of int
        The tone that introduced each piece's stroke.
    alpha : ndarray
        Each piece's fill opacity.
    """
    size = pack.sizes[level]
    chosen = hatching.level_strokes(strokes, level, pack.n_tones - 1)
    if not chosen:
        return [], np.zeros(0, np.int64), np.zeros(0)
    batch = hatching.place(chosen, size, float(size), (0.0, 0.0), np.zeros((1, 2)),
                           hatching.ink_factor(pack, level))
    copies = hatching.tile_offsets(batch.cx, batch.cy, hatching.reach(batch), float(size))
    polys, tones, alphas = [], [], []
    shifts = [(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    brush = pack_brush(pack, max(s.length for s in chosen) * size,
                       max(s.width for s in chosen))
    shapes = hatching.filled_shapes(batch, hatching.Pieces.whole(batch), brush)
    for poly, i, alpha in zip(shapes.polygons(), shapes.piece.tolist(), shapes.alpha.tolist()):
        for k in np.flatnonzero(copies[i]).tolist():
            shifted = poly + np.array(shifts[k], dtype=np.float64) * size
            lo, hi = shifted.min(axis=0), shifted.max(axis=0)
            if (lo >= 0).all() and (hi <= size).all():
                piece = shifted
            else:
                piece = hatching.clip_polygon_to_box(shifted, float(size))
            if len(piece) >= 3 and _area(piece) > 1e-6:
                polys.append(piece)
                tones.append(int(batch.tone[i]))
                alphas.append(float(alpha))
    return polys, np.array(tones, dtype=np.int64), np.array(alphas)


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _traced(pack: Pack) -> bool:
    return (pack.manifest.get("params") or {}).get("style") == "image"


def _holds(pack: Pack, tone: int) -> str:
    """What a tile shows, for its title."""
    tones = "tone 0" if tone == 0 else f"tones 0-{tone}"
    kind = "the stroke image's traced contours" if _traced(pack) else "filled outlines"
    return f"the strokes of {tones} of {pack.n_tones} as {kind}, repeating seamlessly"


def _layer(name: str, polys: list[np.ndarray], alphas: np.ndarray, traced: bool) -> Layer:
    d = path_data([to_subunits(p) for p in polys], closed=True)
    style = {"fill": "#000000", "stroke": "none"}
    if traced:  # a contour of several loops is one path (tamgen/vector/brush.py)
        style["fill-rule"] = "evenodd"
    return Layer(name, style, d, {"fill-opacity": [round(float(a), 3) for a in alphas]})


def tone_tile(pack: Pack, level: int, tone: int,
              pieces: tuple[list[np.ndarray], np.ndarray, np.ndarray]) -> str:
    """The SVG of image (``tone``, ``level``) from :func:`level_pieces`."""
    polys, tones, alphas = pieces
    keep = np.flatnonzero(tones <= tone).tolist()
    size = pack.sizes[level]
    layer = _layer(f"tone {tone}", [polys[i] for i in keep], alphas[keep], _traced(pack))
    return write_document([layer], size, size, "px",
                          f"{pack.name} tone {tone} level {level} ({size} px tile): "
                          f"{_holds(pack, tone)}")


def layers_tile(pack: Pack, level: int,
                pieces: tuple[list[np.ndarray], np.ndarray, np.ndarray]) -> str:
    """The SVG of ``level`` with one layer per tone holding the strokes it introduced."""
    polys, tones, alphas = pieces
    layers = []
    for t in range(pack.n_tones):
        keep = np.flatnonzero(tones == t).tolist()
        layers.append(_layer(f"tone {t}", [polys[i] for i in keep], alphas[keep],
                             _traced(pack)))
    size = pack.sizes[level]
    return write_document(layers, size, size, "px",
                          f"{pack.name} level {level} ({size} px tile): one layer per tone "
                          f"of {pack.n_tones} with the strokes it adds; show layers 0..t "
                          "for tone t")
