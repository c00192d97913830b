"""A user's stroke image (``--stroke``) traced once, and laid along every stroke.

The raster draws an image stroke by stretching the image over it: rows across
the stroke's width, columns along its length, each pixel the bilinear lookup
of the image at its ``(u, dv)`` (tamgen/kernels.py).  So a tapered,
lens-shaped brush gives tapered, lens-shaped strokes with the brush's own
soft edge and dense core.

Here the image is traced once per pack as a few nested ink contours
(:class:`BrushTrace`: iso-lines of its coverage, marching squares on the same
bilinear surface the raster samples).  Each contour becomes one filled path
per stroke, laid along the stroke exactly as the raster maps the image: a
contour point at image column ``q`` and row ``r`` lands at
``axis(u) + dv * (-sin, cos)`` with ``u = (q / (W - 1) - 0.5) * length`` and
``dv = (r / (H - 1) - 0.5) * width``, so it bends, wobbles and shears with the
stroke's path.

The contours' opacities stack to the ink of the bands between them (black at
opacity ``a`` over paper ``p`` gives ``p (1 - a)``, the raster's
multiplicative ink), and the outer band also carries the faint ink outside
the lowest contour, so a stroke's SVG holds exactly the raster's ink: the
mean tone is kept by construction, not by tuning.

A contour made of several pieces (a dry brush's gaps, a hole) is written as
one path: its loops joined by slits walked there and back, which enclose
nothing; the layers that hold them fill ``evenodd``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

BANDS = 3  # nested contours per stroke: soft edge, body, dense core
TOLERANCE_PX = 0.15  # largest distance of the simplified trace from the contour (pixels)
SMOOTH_PX = 0.6  # the image is traced as seen blurred by this much at the largest stroke
SPACING_PX = 16.0  # trace points at most this far apart: the arc and wobble bend it, < 0.05 px off
MIN_LOOP_SHARE = 0.002  # loops smaller than this share of their band are dropped (grain)


@dataclass(frozen=True)
class BrushBand:
    """One traced contour of the brush.

    Attributes
    ----------
    points : ndarray (n, 2)
        One closed polyline (its loops joined by slits), as ``(along, across)``:
        ``along`` -1 .. 1 from the stroke's start to its end, ``across``
        -0.5 .. 0.5 stroke widths (image row 0 at -0.5).  The last point is not
        repeated.
    level : float
        The coverage of the iso-line.
    coverage : float
        Coverage of the paper inside this contour and every one outside it
        together (before the stroke's darkness).
    area : float
        Share of the stroke's rectangle inside the contour.
    """

    points: np.ndarray
    level: float
    coverage: float
    area: float


@dataclass(frozen=True)
class BrushTrace:
    """A stroke image traced as nested contours, outermost first.

    Attributes
    ----------
    bands : tuple of BrushBand
    ink : float
        Mean coverage of the stroke's rectangle as the raster integrates the
        image (its bilinear surface: edge rows and columns count half).
    """

    bands: tuple[BrushBand, ...]
    ink: float

    @classmethod
    def from_image(cls, cover: np.ndarray, length_px: float = 256.0, width_px: float = 8.0,
                   bands: int = BANDS) -> BrushTrace:
        """Trace ``cover`` (rows across the stroke, columns along it; 0..1 coverage).

        Parameters
        ----------
        cover : ndarray (H, W)
            The stroke image's coverage (:func:`tamgen.strokes.load_stroke_image`).
            Not modified.
        length_px, width_px : float
            The largest stroke the trace will be drawn at, in pixels: the
            simplification keeps the contour within :data:`TOLERANCE_PX` there.
        bands : int
            Nested contours to trace (1: a single outline).
        """
        from skimage.measure import approximate_polygon, find_contours

        cover = np.clip(np.asarray(cover, dtype=np.float64), 0.0, 1.0)
        h, w = cover.shape
        weight = _trapezoid(h)[:, None] * _trapezoid(w)[None, :]
        total = float((weight * cover).sum())
        ink = total / float(weight.sum())
        # Image units (rows, cols) to drawing pixels of the largest stroke.
        scale = np.array([width_px / max(h - 1, 1), length_px / max(w - 1, 1)])
        top = float(np.quantile(cover[cover > 0], 0.98)) if (cover > 0).any() else 0.0
        levels = [top * (k + 0.5) / bands for k in range(bands)]
        # Contours of the image seen at the drawing's pixel scale: grain finer than a
        # pixel of the largest stroke would only add points.  Zero outside the image:
        # the raster draws nothing past its edge rows.
        from scipy.ndimage import gaussian_filter

        seen = gaussian_filter(cover, np.minimum(SMOOTH_PX / scale, 1.0), mode="nearest")
        padded = np.pad(seen, 1)
        traced = []
        for level in levels:
            loops = []
            for c in find_contours(padded, level):
                c = np.clip(c - 1.0, [0.0, 0.0], [h - 1.0, w - 1.0])
                c = approximate_polygon(c * scale, TOLERANCE_PX) / scale
                if len(c) >= 4:
                    loops.append(c[:-1] if np.array_equal(c[0], c[-1]) else c)
            areas = np.array([_signed_area(c) for c in loops])
            if not loops or abs(areas.sum()) <= 0:
                break
            # Outer boundaries and holes of one level wind opposite ways: their sum is
            # the area inside.  Specks of grain are left to the band around them.
            big = np.abs(areas) >= MIN_LOOP_SHARE * np.abs(areas).max()
            loops = [_densify(c, scale) for c, keep in zip(loops, big) if keep]
            area = abs(float(areas[big].sum()))
            traced.append((level, loops, area))
        if not traced:
            raise ValueError("the stroke image holds no ink to trace")
        # Each band's coverage: the mean of the image between its contour and the next.
        # The outer band also takes the ink below its own contour, so the bands hold
        # the image's whole ink.
        n = len(traced)
        area = np.array([a for _, _, a in traced])
        ring = area - np.r_[area[1:], 0.0]
        value = np.zeros(n)
        for k in range(n):
            lo = traced[k][0]
            hi = traced[k + 1][0] if k + 1 < n else np.inf
            sel = (seen >= lo) & (seen < hi)
            wsum = float(weight[sel].sum())
            value[k] = float((weight * seen)[sel].sum()) / wsum if wsum > 0 else lo
        value = np.maximum.accumulate(value)
        inner = float((ring[1:] * value[1:]).sum())
        value[0] = min((total - inner) / max(ring[0], 1e-12), value[1] if n > 1 else 1.0)
        value = np.clip(value * (total / max(float((ring * value).sum()), 1e-12)), 0.0, 1.0)
        # Ink the clamps took goes back inside, densest band first, keeping the bands
        # darker inwards (their opacities stay positive).
        short = total - float((ring * value).sum())
        for k in range(n - 1, -1, -1):
            if short <= 1e-12 or ring[k] <= 0:
                continue
            cap = 1.0 if k == n - 1 else value[k + 1]
            add = min(short, (cap - value[k]) * ring[k])
            value[k] += add / ring[k]
            short -= add
        rect = float((h - 1) * (w - 1)) if h > 1 and w > 1 else 1.0
        out = []
        for (level, loops, a), v in zip(traced, value):
            pts = _join(loops)
            along = 2.0 * pts[:, 1] / max(w - 1, 1) - 1.0
            across = pts[:, 0] / max(h - 1, 1) - 0.5
            out.append(BrushBand(points=np.stack([along, across], axis=1), level=level,
                                 coverage=float(v), area=a / rect))
        return cls(bands=tuple(out), ink=ink)

    def opacities(self, darkness: np.ndarray) -> np.ndarray:
        """Fill opacity of every band (columns) for strokes of ``darkness`` (rows).

        Inside band ``k`` the stacked opacities leave ``1 - darkness * coverage_k``
        of the paper, as the raster's ink there.
        """
        d = np.clip(np.asarray(darkness, dtype=np.float64), 0.0, 1.0)[:, None]
        cov = np.array([b.coverage for b in self.bands])[None, :]
        left = 1.0 - d * cov
        before = np.concatenate([np.ones_like(d), left[:, :-1]], axis=1)
        return np.clip(1.0 - left / np.maximum(before, 1e-12), 0.0, 1.0)

    def outer_coverage(self) -> float:
        """Mean coverage inside the outermost contour: the ink of one solid outline."""
        return min(self.ink / max(self.bands[0].area, 1e-12), 1.0)


def clip_to_slab(poly: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 chunk: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """A closed polygon cut to ``lo[i] <= x <= hi[i]`` for every i (Liang-Barsky per edge).

    Returns every cut polygon's points one after the other and how many each has.
    The slab is convex and unbounded in y, so each edge keeps one segment; where
    the polygon leaves and comes back it does so across the same side, and the
    cut joins them along it.
    """
    p = poly
    q = np.roll(poly, -1, axis=0)
    x0, dx = p[:, 0][None, :], (q[:, 0] - p[:, 0])[None, :]
    pts_out, counts_out = [], []
    for a in range(0, len(lo), chunk):
        lo_c, hi_c = lo[a:a + chunk, None], hi[a:a + chunk, None]
        whole = (lo_c[:, 0] <= poly[:, 0].min()) & (hi_c[:, 0] >= poly[:, 0].max())
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (lo_c - x0) / dx, (hi_c - x0) / dx
        flat = dx == 0
        inside = (x0 >= lo_c) & (x0 <= hi_c)
        t_in = np.where(flat, np.where(inside, 0.0, 1.0), np.maximum(np.minimum(ta, tb), 0.0))
        t_out = np.where(flat, np.where(inside, 1.0, 0.0), np.minimum(np.maximum(ta, tb), 1.0))
        some = t_in <= t_out
        d = (q - p)[None, :, :]
        enter = p[None] + t_in[..., None] * d
        leave = p[None] + t_out[..., None] * d
        mask = np.stack([some & (t_in > 0.0), some], axis=2)
        both = np.stack([enter, leave], axis=2)  # (m, n, 2 points, 2 coords)
        mask[whole] = False
        mask[whole, :, 1] = True  # a whole polygon: each edge's end, i.e. the vertices
        both[whole, :, 1] = np.roll(poly, -1, axis=0)[None]
        m = mask.reshape(len(lo_c), -1)
        pts_out.append(both.reshape(len(lo_c), -1, 2)[m])
        counts_out.append(m.sum(axis=1))
    return np.concatenate(pts_out), np.concatenate(counts_out).astype(np.int64)


def _trapezoid(n: int) -> np.ndarray:
    weights = np.ones(n)
    if n > 1:
        weights[[0, -1]] = 0.5
    return weights


def _signed_area(poly: np.ndarray) -> float:
    y, x = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _densify(loop: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Points added so no edge spans more than SPACING_PX of the largest stroke."""
    nxt = np.roll(loop, -1, axis=0)
    span = np.hypot(*((nxt - loop) * scale).T)
    parts = np.maximum(np.ceil(span / SPACING_PX).astype(np.int64), 1)
    edge = np.repeat(np.arange(len(loop)), parts)
    t = (np.arange(len(edge)) - np.repeat(np.r_[0, np.cumsum(parts)[:-1]], parts)) \
        / parts[edge]
    return loop[edge] + t[:, None] * (nxt[edge] - loop[edge])


def _join(loops: list[np.ndarray]) -> np.ndarray:
    """Loops as one closed polyline: each loop closed, the slits walked back at the end."""
    if len(loops) == 1:
        return loops[0]
    parts = [np.vstack([loop, loop[:1]]) for loop in loops]
    back = np.array([loop[0] for loop in loops[-2:0:-1]]).reshape(-1, 2)
    return np.vstack([*parts, back])


_CACHE: dict[tuple[bytes, float, float, int], BrushTrace] = {}


def pack_brush(pack, length_px: float | None = None,
               width_px: float | None = None) -> BrushTrace | None:
    """The traced stroke image of an image-style pack (None for drawn strokes).

    Parameters
    ----------
    pack : Pack
    length_px, width_px : float, optional
        How large the pack's longest stroke is drawn, in drawing pixels (default:
        at its finest level, one pixel per texel).  The trace keeps the detail
        that size shows, no more: a coarse level's strokes take fewer points.

    Traced once per stroke image and (power-of-two rounded) size, kept for the process.
    """
    params = pack.manifest.get("params") or {}
    if params.get("style") != "image":
        return None
    from ..baking import pack_stroke_image

    image = pack_stroke_image(pack)
    if length_px is None:
        length_px = float((params.get("length_range") or [0.3, 1.0])[1]) * pack.sizes[0]
    if width_px is None:
        width_px = float(params.get("width", 8.0))
    length, width = _rounded_up(length_px), _rounded_up(width_px)
    key = (hashlib.sha256(np.ascontiguousarray(image).tobytes()).digest()
           + repr(image.shape).encode(), length, width, BANDS)
    if key not in _CACHE:
        _CACHE[key] = BrushTrace.from_image(image, length, width)
    return _CACHE[key]


def _rounded_up(px: float) -> float:
    """``px`` up to a power of two (at least 4): a few traces cover every zoom."""
    return float(2.0 ** np.ceil(np.log2(max(float(px), 4.0))))
