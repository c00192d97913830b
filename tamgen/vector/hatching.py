"""A pack's strokes (``strokes.json``) as vector outlines and centrelines.

A stroke is the same curve the generator rasterises (tamgen/strokes.py): an
arc of sagitta ``bend``, a small sideways ``wobble``, ends narrowing over the
``taper`` fraction, pressure along it.  As a vector it is either a filled
outline whose width carries taper and pressure and whose ``fill-opacity`` is
the stroke's darkness (the same multiplicative ink as the raster: paper
``p`` under a stroke of coverage ``c`` becomes ``p * (1 - c)``), or, for a
plotter, its centreline.

A stroke of a user's stroke image (style ``image``) is the image's traced ink
contours laid along its path as the raster lays the image
(:mod:`tamgen.vector.brush`, :func:`filled_shapes`), a few nested paths whose
opacities stack to the image's ink.

Strokes are handled as a batch (:class:`StrokeBatch`, one row per placed
stroke) so that sampling, clipping and outlining are array operations.
Pieces of a stroke are ranges of its axis parameter ``u`` (level pixels from
the centre): clipping never shortens the taper of what remains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..strokes import Stroke, paper_tooth
from .brush import BrushTrace, clip_to_slab, pack_brush

MAX_POINTS = 24  # outline points per side of a whole stroke
POINT_SPACING_PX = 3.0  # outline points at most this far apart (drawing pixels)


@dataclass(frozen=True)
class StrokeBatch:
    """Placed strokes in drawing coordinates (pixels, y down), one row each.

    Attributes
    ----------
    cx, cy : ndarray
        Centre.
    c, s : ndarray
        Direction cosine and sine (y down).
    half : ndarray
        Half length in drawing pixels.
    length : ndarray
        Full length in drawing pixels.
    hw : ndarray
        Half width in drawing pixels.
    bend, wob_amp, wob_cycles, wob_phase : ndarray
        Curve shape in drawing pixels (the amplitude and sagitta) and cycles.
    taper, slope, curve : ndarray
        Width profile and pressure.
    pencil, image : ndarray of bool
        Style flags (pencil lifts off at its ends; image strokes take the shape
        of the pack's traced stroke image, see :func:`filled_shapes`).
    alpha : ndarray
        Fill opacity of the outline.
    darkness : ndarray
        The stroke's own darkness (peak coverage), before any ink factor.
    opaque : ndarray of bool
        Drawn at full ink, thinned by its darkness (see :func:`place`).
    tone : ndarray of int
        The tone column that introduced the stroke.
    rank : ndarray
        Where the stroke falls among its tone's strokes, by ink: (0, 1].
    """

    cx: np.ndarray
    cy: np.ndarray
    c: np.ndarray
    s: np.ndarray
    half: np.ndarray
    length: np.ndarray
    hw: np.ndarray
    bend: np.ndarray
    wob_amp: np.ndarray
    wob_cycles: np.ndarray
    wob_phase: np.ndarray
    taper: np.ndarray
    slope: np.ndarray
    curve: np.ndarray
    pencil: np.ndarray
    image: np.ndarray
    alpha: np.ndarray
    tone: np.ndarray
    rank: np.ndarray
    darkness: np.ndarray
    opaque: np.ndarray

    def __len__(self) -> int:
        return len(self.cx)

    def take(self, index: np.ndarray) -> StrokeBatch:
        """The rows ``index`` (a new batch)."""
        return StrokeBatch(**{k: v[index] for k, v in self.__dict__.items()})

    @staticmethod
    def concat(batches: list[StrokeBatch]) -> StrokeBatch:
        """The rows of ``batches`` one after the other (a new batch)."""
        return StrokeBatch(**{k: np.concatenate([b.__dict__[k] for b in batches])
                              for k in batches[0].__dict__})

    def axis(self, row: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points of the centreline of strokes ``row`` at axis parameters ``u``."""
        half = self.half[row]
        along = np.clip(u / np.maximum(half, 1e-9), -1.0, 1.0)
        offset = self.bend[row] * (1.0 - along * along)
        phase = 2.0 * np.pi * self.wob_cycles[row] * (u / np.maximum(self.length[row], 1e-9))
        offset = offset + self.wob_amp[row] * np.sin(phase + self.wob_phase[row])
        c, s = self.c[row], self.s[row]
        return (self.cx[row] + u * c - offset * s, self.cy[row] + u * s + offset * c)

    def half_width(self, row: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Half width of strokes ``row`` at ``u``: taper times pressure (as the raster's ink)."""
        along = np.clip(u / np.maximum(self.half[row], 1e-9), -1.0, 1.0)
        end = np.clip((1.0 - np.abs(along)) / np.maximum(self.taper[row], 1e-6), 0.0, 1.0)
        shape = np.sqrt(end)
        press = np.clip(1.0 + self.slope[row] * along - self.curve[row] * along * along,
                        0.3, 1.0)
        press = np.where(self.pencil[row], press * (0.55 + 0.45 * shape), press)
        return np.where(self.image[row], self.hw[row], self.hw[row] * shape * press)


def pack_strokes(pack) -> list[Stroke]:
    """The pack's strokes in drawing order (as ``bake`` reads them)."""
    from ..baking import load_strokes
    from ..errors import PackError

    if not pack.strokes:
        raise PackError(f"pack {pack.name} has no strokes.json; vector output draws the "
                        "pack's strokes, so use a pack made by `tamgen generate`")
    return load_strokes(pack, pack.n_tones, pack.n_levels)


def ink_factor(pack, level: int) -> float:
    """How much of a stroke's darkness reaches the paper at ``level``.

    Pencil strokes lose ink where the paper's tooth is low
    (``1 - grain * (1 - tooth)``); a vector fill has one opacity, so it takes
    the tooth's mean.  Image strokes take the mean coverage inside their
    traced image's outer contour (:meth:`BrushTrace.outer_coverage`), the
    opacity of one solid outline; :func:`filled_shapes` draws them with all
    their contours, whose own opacities stack to the image's ink.
    """
    params = pack.manifest.get("params") or {}
    style = params.get("style", "pencil")
    if style == "pencil" and float(params.get("grain", 0.0)) > 0:
        tooth = paper_tooth(int(pack.manifest.get("seed", 0)), pack.sizes[level])
        return float(1.0 - float(params["grain"]) * (1.0 - tooth.mean()))
    if style == "image":
        brush = pack_brush(pack)
        assert brush is not None
        return brush.outer_coverage()
    return 1.0


def level_strokes(strokes: list[Stroke], level: int, max_tone: int) -> list[Stroke]:
    """Strokes drawn into ``level`` of tones up to ``max_tone`` (nesting)."""
    return [s for s in strokes if s.level >= level and s.tone <= max_tone]


def ink_ranks(strokes: list[Stroke]) -> np.ndarray:
    """Each stroke's place among its tone's strokes by cumulative ink, in (0, 1].

    The generator added a tone's strokes in id order until the tone reached
    its target, so between two tones (or paper and the lightest) the darkness
    grows through them in that order; a stroke of rank r in tone t shows where
    the tone index is at least ``t - 1 + r`` (tamgen/tone_map.py: index -1 is
    paper), which gives the mean darkness of the PNG's blend or threshold map.
    """
    tone = np.array([s.tone for s in strokes], dtype=np.int64)
    ink = np.array([s.length * s.width * s.darkness for s in strokes], dtype=np.float64)
    rank = np.ones(len(strokes))
    for t in np.unique(tone):
        sel = np.flatnonzero(tone == t)
        cum = np.cumsum(ink[sel])
        rank[sel] = cum / max(cum[-1], 1e-12)
    return rank


def place(strokes: list[Stroke], level_size: int, tile_px: float,
          origin: tuple[float, float], offsets: np.ndarray, alpha_scale: float,
          opaque: bool = False, pairs: tuple[np.ndarray, np.ndarray] | None = None
          ) -> StrokeBatch:
    """Place strokes of one level at tile ``offsets`` (k, 2) in drawing coordinates.

    Parameters
    ----------
    strokes : list of Stroke
    level_size : int
        The level's size in pixels (stroke widths are level pixels).
    tile_px : float
        Drawing pixels per repeat of the tile.
    origin : (float, float)
        Drawing position of the tile's (0, 0) corner for offset (0, 0).
    offsets : ndarray of int (k, 2)
        Tile repeats to place, each stroke at every one.
    alpha_scale : float
        Multiplies every stroke's darkness (see :func:`ink_factor`).
    opaque : bool
        Full ink (opacity 1) with the width thinned by the darkness, so each
        stroke keeps its ink: the look of a threshold map, whose texels are
        either paper or ink.
    pairs : (ndarray, ndarray), optional
        Place only these (stroke index, offset index) pairs, instead of every
        stroke at every offset (offset-major).
    """
    k = tile_px / level_size  # drawing pixels per level pixel
    rank = ink_ranks(strokes) if strokes else np.zeros(0)
    cols = np.array([[s.x, s.y, s.angle, s.length, s.width, s.bend, s.wobble[0], s.wobble[1],
                      s.wobble[2], s.taper, s.pressure[0], s.pressure[1], s.darkness, s.tone]
                     for s in strokes], dtype=np.float64).reshape(-1, 14)
    style = np.array([s.style for s in strokes], dtype=object)
    n, m = len(strokes), len(offsets)
    rep, at = pairs if pairs is not None else (np.tile(np.arange(n), m),
                                               np.repeat(np.arange(m), n))
    off = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)[at]
    col = cols[rep]
    theta = np.radians(col[:, 2])
    length = col[:, 3] * level_size * k
    alpha = np.clip(col[:, 12] * alpha_scale, 0.0, 1.0)
    # An image stroke is thinned by its own traced shape (filled_shapes).
    thin = np.where(style[rep] == "image", 1.0, alpha) if opaque else np.ones_like(alpha)
    return StrokeBatch(
        cx=origin[0] + (col[:, 0] + off[:, 0]) * tile_px,
        cy=origin[1] + (col[:, 1] + off[:, 1]) * tile_px,
        c=np.cos(theta), s=np.sin(theta),
        half=0.5 * length, length=length,
        hw=0.5 * col[:, 4] * k * thin,
        bend=col[:, 5] * length, wob_amp=col[:, 6] * k, wob_cycles=col[:, 7],
        wob_phase=col[:, 8], taper=col[:, 9], slope=col[:, 10], curve=col[:, 11],
        pencil=(style == "pencil")[rep], image=(style == "image")[rep],
        alpha=alpha / thin,
        tone=col[:, 13].astype(np.int64), rank=rank[rep],
        darkness=col[:, 12].copy(), opaque=np.full(len(rep), bool(opaque)),
    )


def reach(batch: StrokeBatch) -> np.ndarray:
    """A radius around each centre that holds the whole stroke (drawing pixels)."""
    return batch.half + np.abs(batch.bend) + np.abs(batch.wob_amp) + batch.hw + 1.0


@dataclass(frozen=True)
class Pieces:
    """Ranges ``[u0, u1]`` of stroke axes to draw: ``row`` indexes a StrokeBatch."""

    row: np.ndarray
    u0: np.ndarray
    u1: np.ndarray

    @classmethod
    def whole(cls, batch: StrokeBatch) -> Pieces:
        return cls(np.arange(len(batch)), -batch.half.copy(), batch.half.copy())


def clip_to_tone(batch: StrokeBatch, tone: np.ndarray, step: float = 0.5) -> Pieces:
    """Cut strokes to where the frame's tone reaches each stroke's own tone.

    The tone image is sampled along every stroke's centreline every ``step``
    pixels; a stroke of tone ``t`` and rank ``r`` (:func:`ink_ranks`) is kept where
    the tone index is at least ``t - 1 + r`` (index -1 is blank paper, NaN the
    background) and cut half way between the last sample in and the first one out.

    Parameters
    ----------
    batch : StrokeBatch
    tone : ndarray float (H, W)
        The frame's tone, top row first (see render/svg/frame_buffers.py).
    step : float
        Sampling distance along the stroke in pixels.
    """
    h, w = tone.shape
    row, u, span = axis_samples(batch, step)
    x, y = batch.axis(row, u)
    ix, iy = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    local = np.full(len(row), np.nan, dtype=np.float32)
    local[inside] = tone[iy[inside], ix[inside]]
    with np.errstate(invalid="ignore"):
        keep = local >= tone_threshold(batch)[row]  # NaN (background) never reaches a tone
    return kept_runs(row, u, span, keep, min(step, 1.0))


def tone_threshold(batch: StrokeBatch) -> np.ndarray:
    """The tone index from which each stroke shows (see :func:`ink_ranks`)."""
    return batch.tone - 1.0 + batch.rank


def axis_samples(batch: StrokeBatch, step: float, lo: np.ndarray | None = None,
                 hi: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples along every stroke's axis about ``step`` apart, ends included.

    ``lo`` and ``hi`` limit each stroke's sampled range of ``u`` (default: the
    whole stroke).  Returns ``(row, u, span)``: the stroke of each sample, its
    axis parameter, and per stroke the distance between its samples.
    """
    lo = -batch.half if lo is None else lo
    hi = batch.half if hi is None else hi
    n_samples = np.maximum(np.ceil((hi - lo) / step).astype(np.int64) + 1, 2)
    row = np.repeat(np.arange(len(batch)), n_samples)
    first = np.r_[0, np.cumsum(n_samples)[:-1]]
    j = np.arange(len(row)) - np.repeat(first, n_samples)
    span = (hi - lo) / (n_samples - 1)
    u = lo[row] + j * span[row]
    return row, u, span


def kept_runs(row: np.ndarray, u: np.ndarray, span: np.ndarray, keep: np.ndarray,
              min_length: float) -> Pieces:
    """The runs of kept samples (from :func:`axis_samples`) as pieces.

    A run is cut half way between its last sample in and the first one out,
    never crosses from one stroke to the next, and is dropped when shorter
    than ``min_length``.
    """
    starts = np.r_[True, row[1:] != row[:-1]]
    begin = keep & (starts | ~np.r_[False, keep[:-1]])
    ends = np.r_[row[1:] != row[:-1], True]
    finish = keep & (ends | ~np.r_[keep[1:], False])
    b, f = np.flatnonzero(begin), np.flatnonzero(finish)
    r = row[b]
    u0 = np.where(starts[b], u[b], u[b] - 0.5 * span[r])
    u1 = np.where(ends[f], u[f], u[f] + 0.5 * span[r])
    long_enough = (u1 - u0) >= min_length
    return Pieces(r[long_enough], u0[long_enough], u1[long_enough])


def piece_params(batch: StrokeBatch, pieces: Pieces) -> tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]:
    """(piece per point, u per point, points per piece) along every piece, ends included."""
    full = np.maximum(batch.length[pieces.row], 1e-9)
    frac = (pieces.u1 - pieces.u0) / full
    per = np.maximum(np.ceil(np.maximum(frac * MAX_POINTS,
                                        (pieces.u1 - pieces.u0) / POINT_SPACING_PX)), 1)
    n_pts = per.astype(np.int64) + 1
    piece = np.repeat(np.arange(len(pieces.row)), n_pts)
    first = np.r_[0, np.cumsum(n_pts)[:-1]]
    j = np.arange(len(piece)) - np.repeat(first, n_pts)
    t = j / (n_pts[piece] - 1)
    u = pieces.u0[piece] + t * (pieces.u1 - pieces.u0)[piece]
    return piece, u, n_pts


def centrelines(batch: StrokeBatch, pieces: Pieces) -> list[np.ndarray]:
    """Every piece's centreline as an (n, 2) float array in drawing pixels."""
    if len(pieces.row) == 0:
        return []
    piece, u, n_pts = piece_params(batch, pieces)
    x, y = batch.axis(pieces.row[piece], u)
    return np.split(np.stack([x, y], axis=1), np.cumsum(n_pts)[:-1])


def outline_sides(batch: StrokeBatch, pieces: Pieces
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every piece's outline sides: ``(piece, left, right, n_pts)``.

    ``left`` and ``right`` are (n, 2) points offset from the centreline by
    the half width along the curve's own normal, ``piece`` the piece of each
    point and ``n_pts`` the points per piece.
    """
    piece, u, n_pts = piece_params(batch, pieces)
    row = pieces.row[piece]
    x, y = batch.axis(row, u)
    # The normal of the curve itself, from the neighbouring points of the same piece.
    dx, dy = np.gradient(x), np.gradient(y)
    bounds = np.cumsum(n_pts)
    first = np.r_[0, bounds[:-1]]
    last = bounds - 1
    dx[first], dy[first] = x[first + 1] - x[first], y[first + 1] - y[first]
    dx[last], dy[last] = x[last] - x[last - 1], y[last] - y[last - 1]
    norm = np.maximum(np.hypot(dx, dy), 1e-12)
    nx, ny = -dy / norm, dx / norm
    hw = batch.half_width(row, u)
    left = np.stack([x + nx * hw, y + ny * hw], axis=1)
    right = np.stack([x - nx * hw, y - ny * hw], axis=1)
    return piece, left, right, n_pts


def closed_outlines(left: np.ndarray, right: np.ndarray, n_pts: np.ndarray
                    ) -> list[np.ndarray]:
    """Per piece, its left side then its right side back, as one closed polygon."""
    bounds = np.cumsum(n_pts)
    first = np.r_[0, bounds[:-1]]
    return [np.concatenate([left[a:b], right[a:b][::-1]])
            for a, b in zip(first.tolist(), bounds.tolist())]


def outlines(batch: StrokeBatch, pieces: Pieces) -> list[np.ndarray]:
    """Every piece's outline as a closed (2n, 2) polygon (left side, then right back)."""
    if len(pieces.row) == 0:
        return []
    _, left, right, n_pts = outline_sides(batch, pieces)
    return closed_outlines(left, right, n_pts)


@dataclass(frozen=True)
class FilledShapes:
    """Closed outlines of pieces, each vertex with the axis parameter it hangs from.

    Attributes
    ----------
    xy : ndarray (n, 2)
        Every outline's vertices, one outline after the other (drawing pixels).
    u : ndarray (n,)
        Each vertex's axis parameter: it sits off the centreline point at ``u``
        (a surface maps it through the face that holds that point).
    counts : ndarray of int64
        Vertices per outline.
    piece : ndarray of int64
        The piece (index into the Pieces) of each outline.
    alpha : ndarray
        Each outline's fill opacity.
    """

    xy: np.ndarray
    u: np.ndarray
    counts: np.ndarray
    piece: np.ndarray
    alpha: np.ndarray

    def polygons(self, xy: np.ndarray | None = None) -> list[np.ndarray]:
        """The outlines as (k, 2) arrays, of ``xy`` (default: :attr:`xy`)."""
        pts = self.xy if xy is None else xy
        return np.split(pts, np.cumsum(self.counts)[:-1]) if len(self.counts) else []


def filled_shapes(batch: StrokeBatch, pieces: Pieces,
                  brush: BrushTrace | None = None) -> FilledShapes:
    """Every piece as filled outlines, in piece order: what the SVG fills.

    A drawn stroke's piece is one outline (:func:`outline_sides`) at the stroke's
    opacity.  An image stroke's piece is each of ``brush``'s contours laid along
    the stroke as the raster lays the image (``u`` along, ``dv`` across the
    straight axis's normal), cut to the piece, at the opacities that stack to the
    image's ink (:meth:`BrushTrace.opacities`); an opaque one (:func:`place`) is
    its outer contour, thinned, at full ink.
    """
    image = batch.image[pieces.row] if len(pieces.row) else np.zeros(0, bool)
    if image.any() and brush is None:
        raise ValueError("image strokes take their shape from the pack's traced stroke "
                         "image: pass brush=pack_brush(pack)")
    parts = []  # (piece index, xy, u, counts, alpha)
    drawn = np.flatnonzero(~image)
    if len(drawn):
        sub = Pieces(pieces.row[drawn], pieces.u0[drawn], pieces.u1[drawn])
        _, left, right, n_pts = outline_sides(batch, sub)
        _, u, _ = piece_params(batch, sub)
        xy = np.concatenate(closed_outlines(left, right, n_pts))
        uu = np.concatenate(closed_outlines(u[:, None], u[:, None], n_pts))[:, 0]
        parts.append((drawn, xy, uu, 2 * n_pts, batch.alpha[sub.row]))
    traced = np.flatnonzero(image)
    if len(traced):
        parts.extend(_laid_brush(batch, pieces, traced, brush))
    if not parts:
        return FilledShapes(np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64),
                            np.zeros(0, np.int64), np.zeros(0))
    # Outlines in piece order (a piece's contours outermost first), as the SVG writes them.
    index = np.concatenate([p[0] for p in parts])
    order = np.argsort(index, kind="stable")
    counts = np.concatenate([p[3] for p in parts])
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    xy_all = np.concatenate([p[1] for p in parts])
    u_all = np.concatenate([p[2] for p in parts])
    n = counts[order]
    take = np.arange(int(n.sum())) + np.repeat(starts[order] - np.r_[0, np.cumsum(n)[:-1]], n)
    return FilledShapes(xy_all[take], u_all[take], n, index[order],
                        np.concatenate([p[4] for p in parts])[order])


def _laid_brush(batch: StrokeBatch, pieces: Pieces, traced: np.ndarray, brush: BrushTrace):
    """The brush's contours on the image pieces ``traced``: (piece, xy, u, counts, alpha)."""
    row = pieces.row[traced]
    half = np.maximum(batch.half[row], 1e-9)
    lo = np.clip(pieces.u0[traced] / half, -1.0, 1.0)
    hi = np.clip(pieces.u1[traced] / half, -1.0, 1.0)
    opaque = batch.opaque[row]
    alphas = brush.opacities(batch.darkness[row])
    out = []
    for k, band in enumerate(brush.bands):
        use = np.flatnonzero(~opaque) if k else np.arange(len(row))
        if not len(use):
            continue
        pts, counts = clip_to_slab(band.points, lo[use], hi[use])
        keep = counts >= 3
        owner = np.repeat(use, counts)
        pts = pts[np.repeat(keep, counts)]
        owner = owner[np.repeat(keep, counts)]
        use, counts = use[keep], counts[keep]
        r = row[owner]
        u = pts[:, 0] * batch.half[r]
        # Opaque: full ink in the outer contour, narrowed to hold the stroke's ink.
        thin = np.where(batch.opaque[r],
                        np.minimum(batch.darkness[r] * brush.outer_coverage(), 1.0), 1.0)
        dv = pts[:, 1] * 2.0 * batch.hw[r] * thin
        x, y = batch.axis(r, u)
        xy = np.stack([x - dv * batch.s[r], y + dv * batch.c[r]], axis=1)
        alpha = np.where(opaque[use], 1.0, alphas[use, k])
        out.append((traced[use], xy, u, counts, alpha))
    return out


def pull_inside(xy: np.ndarray, centre: np.ndarray, inside, steps: int = 8) -> np.ndarray:
    """Outline vertices drawn in towards their centreline points until ``inside``.

    The SVG cuts a piece where its centreline leaves what draws it (the model, the
    tone, the patch); a wide stroke's sides would still reach past that edge, where
    the PNG draws nothing.  Each vertex for which ``inside(points, index)`` (a bool
    per point; ``index`` the vertex) fails moves to the farthest of ``steps`` points
    towards its centre point that passes, or onto the centre point.  A new array.
    """
    out = np.array(xy, dtype=np.float64, copy=True)
    off = np.flatnonzero(~inside(out, np.arange(len(out))))
    if not len(off):
        return out
    p, c = out[off], centre[off]
    best = np.zeros(len(off))
    for t in np.linspace(1.0, 0.0, steps + 1)[1:-1][::-1]:  # nearest the centre first
        ok = inside(c + t * (p - c), off)
        best = np.where(ok, t, best)
    out[off] = c + best[:, None] * (p - c)
    return out


@dataclass
class ToneShapes:
    """One tone's drawn pieces: outlines with their opacity and ink (for a plotter, the
    outlines its pen lines are laid along, :func:`pen_passes`).

    ``ink`` is each piece's ink as the raster lays it: its outline's area
    times its opacity, in drawing pixels squared (what a plotter's pen must
    match, :func:`plotter_passes`).
    """

    shapes: list[np.ndarray] = field(default_factory=list)
    alphas: list[float] = field(default_factory=list)
    ink: list[float] = field(default_factory=list)

    def add(self, shape: np.ndarray, alpha: float, ink: float = 0.0) -> None:
        self.shapes.append(shape)
        self.alphas.append(alpha)
        self.ink.append(ink)

    def keep(self, index: np.ndarray) -> ToneShapes:
        """Only the pieces ``index`` (in that order)."""
        idx = [int(i) for i in index]
        return ToneShapes([self.shapes[i] for i in idx], [self.alphas[i] for i in idx],
                          [self.ink[i] for i in idx])


def outline_ink(batch: StrokeBatch, row: np.ndarray, brush: BrushTrace | None) -> np.ndarray:
    """Mean ink the raster lays inside each of strokes ``row``'s :func:`outlines`.

    A drawn stroke's outline holds its opacity.  An image stroke's outline is its
    whole rectangle, over which the raster lays the image's mean coverage
    (:attr:`BrushTrace.ink`) times the stroke's darkness; its fill opacity
    (:attr:`StrokeBatch.alpha`) is that of the traced outer contour, denser.
    """
    alpha = batch.alpha[row]
    image = batch.image[row]
    if brush is None or not image.any():
        return alpha
    return np.where(image, np.clip(batch.darkness[row] * brush.ink, 0.0, 1.0), alpha)


def polygon_area(poly: np.ndarray) -> float:
    """Area of a closed polygon (n, 2), shoelace."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def pen_ink(centreline: np.ndarray, pen: float) -> float:
    """Ink a round pen of width ``pen`` lays along a centreline (its length and two caps)."""
    length = float(np.hypot(*np.diff(centreline, axis=0).T).sum())
    return length * pen + 0.25 * np.pi * pen * pen


def pen_passes(outline: np.ndarray, n: int) -> np.ndarray:
    """``n`` pen lines across a piece's outline, joined into one path (boustrophedon).

    ``outline`` is the closed outline of :func:`outlines` (its left side, then its
    right side back).  Line ``i`` runs at ``(i + 0.5) / n`` of the way from the left
    side to the right, every other one backwards so the pen never lifts; one line is
    the centreline.
    """
    half = len(outline) // 2
    left, right = outline[:half], outline[half:2 * half][::-1]
    lines = []
    for i in range(max(int(n), 1)):
        f = (i + 0.5) / max(int(n), 1)
        line = left + f * (right - left)
        lines.append(line[::-1] if i % 2 else line)
    return np.concatenate(lines)


def pen_fit(outline: np.ndarray, pen: float) -> int:
    """How many lines of a pen ``pen`` wide fit side by side across the outline's widest."""
    half = len(outline) // 2
    left, right = outline[:half], outline[half:2 * half][::-1]
    widest = float(np.max(np.hypot(*(right - left).T))) if half else 0.0
    return max(1, int(widest / max(pen, 1e-9)))


def plotter_passes(ink: list[float], pen: list[float], most: list[int]) -> np.ndarray:
    """How many pen lines to draw along each piece so that their ink matches the raster's.

    Error diffusion: walking the pieces in their order (a tile's strokes one after
    another, spread over it by the generator), the raster's ink owed is paid in
    whole pen lines, rounded, at most ``most`` for a piece (as many as fit across
    it).  Strokes thinner than the pen get one line or none (fewer strokes); a
    brush wider than the pen is filled with several, side by side.
    """
    counts = np.zeros(len(ink), dtype=np.int64)
    owed = 0.0
    for i, (want, cost, cap) in enumerate(zip(ink, pen, most)):
        owed += want
        n = min(int(cap), max(0, int(np.floor(owed / max(cost, 1e-12) + 0.5))))
        counts[i] = n
        owed -= n * cost
    return counts


def clip_polygon_to_box(poly: np.ndarray, size: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a polygon (n, 2) to the square [0, size]^2."""
    pts = poly
    for axis, bound, keep_below in ((0, 0.0, False), (0, size, True),
                                    (1, 0.0, False), (1, size, True)):
        if len(pts) == 0:
            break
        v = pts[:, axis] - bound
        inside = v <= 0 if keep_below else v >= 0
        nxt = np.roll(pts, -1, axis=0)
        vn = np.roll(v, -1)
        inn = np.roll(inside, -1)
        out = []
        for i in range(len(pts)):
            if inside[i]:
                out.append(pts[i])
            if inside[i] != inn[i]:
                t = v[i] / (v[i] - vn[i])
                out.append(pts[i] + t * (nxt[i] - pts[i]))
        pts = np.array(out).reshape(-1, 2)
    return pts


def tile_offsets(batch_cx: np.ndarray, batch_cy: np.ndarray, radius: np.ndarray,
                 size: float) -> np.ndarray:
    """Which of the 3x3 wrapped copies of each stroke touch the tile [0, size]^2.

    Returns a bool (n, 9) array, copies ordered (dx, dy) in row-major -1..1.
    """
    hits = []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            x, y = batch_cx + dx * size, batch_cy + dy * size
            hits.append((x + radius > 0) & (x - radius < size) & (y + radius > 0)
                        & (y - radius < size))
    return np.stack(hits, axis=1)

