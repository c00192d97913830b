"""Procedural stroke stamps, rasterised anti-aliased as coverage on a torus.

A stroke lives in tile coordinates: its centre ``(x, y)`` is in [0, 1) of the
tile, its ``length`` a fraction of the tile edge, its ``width`` in pixels.  At a
level of ``size`` pixels the stroke is ``length * size`` pixels long and still
``width`` pixels wide, which is what lets coarse levels hold fewer strokes
rather than blurred ones.  Pixels that fall off one edge wrap to the other.

Compositing is multiplicative ("saturating"): paper ``p`` under a stroke of
coverage ``c`` becomes ``p * (1 - c)``, so darkness never passes full ink and
overlap costs what it costs on paper.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

STYLES = ("pencil", "ink", "image")


@dataclass
class Stroke:
    """One stroke, in tile coordinates, with the style parameters it was drawn with.

    Attributes
    ----------
    id : int
        Order of introduction; strokes are composited in id order.
    tone, level : int
        The tone column and mip level where the stroke was introduced.  It is
        drawn into that level and every finer one, in that tone and every darker one.
    x, y : float
        Centre in [0, 1) of the tile.
    angle : float
        Direction in degrees, counter-clockwise from the +x axis (y down in the image).
    length : float
        Length as a fraction of the tile edge.
    width : float
        Width in pixels, the same at every level.
    style : str
        ``pencil``, ``ink`` or ``image``.
    darkness : float
        Peak coverage of the stroke, in (0, 1].
    taper : float
        Fraction of the half-length over which each end narrows to a point.
    pressure : tuple of float
        ``(slope, curve)`` of the pressure along the stroke.
    bend : float
        Sagitta of the stroke's arc as a fraction of its length.
    wobble : tuple of float
        ``(amplitude_px, cycles, phase)`` of a small sideways wave.
    """

    id: int
    tone: int
    level: int
    x: float
    y: float
    angle: float
    length: float
    width: float
    style: str = "pencil"
    darkness: float = 1.0
    taper: float = 0.2
    pressure: tuple[float, float] = (0.0, 0.0)
    bend: float = 0.0
    wobble: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        data = {f.name: getattr(self, f.name) for f in _FIELDS}
        data["pressure"] = list(self.pressure)
        data["wobble"] = list(self.wobble)
        if self.extra:
            data["extra"] = copy.deepcopy(self.extra)
        else:
            del data["extra"]
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Stroke:
        data = dict(data)
        data["pressure"] = tuple(data.get("pressure", (0.0, 0.0)))
        data["wobble"] = tuple(data.get("wobble", (0.0, 0.0, 0.0)))
        data.setdefault("extra", {})
        return cls(**data)

    def with_length(self, length: float) -> Stroke:
        """A copy with another length (used to land a coarse level on its target)."""
        return replace(self, length=length, extra=copy.deepcopy(self.extra))


_FIELDS = fields(Stroke)
_NO_IMAGE = np.zeros((1, 1))


def rasterize(stroke: Stroke, size: int, tooth: np.ndarray | None = None,
              grain: float = 0.0, image: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
    """Coverage of ``stroke`` on a ``size`` x ``size`` torus.

    Parameters
    ----------
    stroke : Stroke
        The stroke to draw.
    size : int
        Edge of the level in pixels (a power of two).
    tooth : ndarray, optional
        The paper's tooth at this level, in [0, 1]; graphite catches its peaks.
    grain : float
        How much the tooth modulates coverage (0 = none).
    image : ndarray, optional
        Coverage of a user's stroke image, for ``style == "image"``: rows across
        the stroke, columns along it.

    Returns
    -------
    flat : ndarray of int64
        Unique flat pixel indices (``row * size + col``).
    coverage : ndarray of float64
        Coverage in (0, 1] at those pixels.
    """
    from . import kernels

    if stroke.style == "image" and image is None:
        raise ValueError("an image stroke needs its stroke image")
    if tooth is None or grain <= 0 or stroke.style != "pencil":
        tooth, grain = _NO_IMAGE, 0.0
    slope, curve = stroke.pressure
    amp, cycles, phase = stroke.wobble
    flat, cover, wrapped = kernels.rasterize(
        float(stroke.x), float(stroke.y), float(stroke.angle), float(stroke.length),
        float(stroke.width), kernels.STYLE_CODES[stroke.style], float(stroke.darkness),
        float(stroke.taper), float(slope), float(curve), float(stroke.bend), float(amp),
        float(cycles), float(phase), int(size), _c_array(tooth), float(grain),
        _NO_IMAGE if image is None else _c_array(image), 0.0)
    if wrapped:
        flat, cover = _fold(flat, cover)
    return flat, cover


def _c_array(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _fold(flat: np.ndarray, cover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge coverage that wrapped onto the same pixel, compositing it with itself."""
    if len(flat) == 0:
        return flat, cover
    order = np.argsort(flat, kind="stable")
    flat = flat[order]
    cover = cover[order]
    starts = np.flatnonzero(np.r_[True, flat[1:] != flat[:-1]])
    remain = np.multiply.reduceat(1.0 - cover, starts)
    # A pixel covered once keeps its coverage exactly (1 - (1 - c) may differ from c).
    single = np.diff(np.r_[starts, len(flat)]) == 1
    return flat[starts], np.where(single, cover[starts], 1.0 - remain)


def composite(paper: np.ndarray, flat: np.ndarray, cover: np.ndarray) -> None:
    """Draw coverage into ``paper`` (1 = white) in place, saturating."""
    from . import kernels

    if not (paper.flags.c_contiguous and paper.dtype == np.float64):
        raise ValueError("composite draws into a C-contiguous float64 paper")
    kernels.composite(paper.reshape(-1), flat, cover)


def tone_gain(paper: np.ndarray, flat: np.ndarray, cover: np.ndarray) -> float:
    """Mean darkness the stroke would add to ``paper``, without drawing it.

    Summed in pixel order by a compiled loop (not BLAS, whose kernels differ by CPU).
    """
    from . import kernels

    return kernels.gain(_c_array(paper).reshape(-1), flat, cover) / paper.size


# A Gaussian of sigma 0.7 px out to 3 px (scipy's gaussian_filter taps), written out:
# computing them would take exp(), whose last bit may differ between CPUs.
TOOTH_TAPS = np.array([0.5698457838579462, 0.20539965263338855, 0.009618930814198498,
                       5.85246234399088e-05])


def paper_tooth(seed: int, size: int) -> np.ndarray:
    """The paper's tooth at one level: toroidal, fine-grained, in [0, 1].

    Blurred white noise, scaled to unit deviation.  The same seed and size
    always give the same tooth, on any CPU, so a re-bake reproduces the grain
    exactly.
    """
    from . import kernels

    rng = np.random.default_rng([int(seed), int(size), 0x7007])
    # Uniform noise: blurred, it is as good as Gaussian and needs no transcendental.
    noise = kernels.blur_wrap(rng.random((size, size)) - 0.5, TOOTH_TAPS)
    flat = noise.reshape(-1)
    mean = kernels.sum(flat) / flat.size
    deviation = math.sqrt(kernels.sum((flat - mean) * (flat - mean)) / flat.size)
    noise *= 1.0 / max(deviation, 1e-12)
    return np.clip(0.5 + 0.3 * noise, 0.0, 1.0)


def load_stroke_image(path, data: bytes | None = None,
                      threshold: float | None = None) -> np.ndarray:
    """Coverage of a user's stroke image (a dark stroke on paper), cleaned and cropped.

    The paper is levelled to white, its grain and specks dropped, the image
    cropped to its ink, and a taller-than-wide image turned to run left to
    right (:mod:`tamgen.stroke_image`).  With ``data``, the image is decoded
    from those bytes and ``path`` only names it in messages.
    """
    from .stroke_image import read_stroke_image

    return read_stroke_image(path, data, threshold).cover
