"""An SVG document for people and plotters: Inkscape layers, paper, real units.

Only plain paths are written: no raster ``<image>``, no ``clipPath``, no
``mask`` and no background fill that would hide other layers.  Coordinates are
integers in hundredths of the document's unit (mm for drawings, px for pack
tiles), so files are compact and byte-identical for the same input; the
``viewBox`` maps them onto ``width`` x ``height`` in that unit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import UsageMistake
from ..ownership import XML_SIGNATURE

SUBUNITS = 100  # integer coordinates per document unit
PX_MM = 25.4 / 96.0  # CSS pixel in millimetres (Inkscape's default resolution)
PAPER_SIZES = {
    "A5": (148.0, 210.0),
    "A4": (210.0, 297.0),
    "A3": (297.0, 420.0),
    "A2": (420.0, 594.0),
    "letter": (215.9, 279.4),
    "legal": (215.9, 355.6),
    "tabloid": (279.4, 431.8),
}
_CUSTOM = re.compile(r"\s*(\d+(?:\.\d+)?)\s*[xX]\s*(\d+(?:\.\d+)?)\s*mm\s*")


class SvgOptionError(UsageMistake):
    """A paper, margin or other SVG option that cannot work: a usage mistake (exit 2)."""


def parse_paper(text: str) -> tuple[float, float, bool]:
    """A paper name or ``WxHmm`` as (width mm, height mm, named).

    Named sizes are portrait; :func:`layout` turns them to match the frame.

    Raises
    ------
    SvgOptionError
        For an unknown name or a malformed size.
    """
    for name, size in PAPER_SIZES.items():
        if text.strip().lower() == name.lower():
            return size[0], size[1], True
    match = _CUSTOM.fullmatch(text)
    if match:
        w, h = float(match.group(1)), float(match.group(2))
        if w > 0 and h > 0:
            return w, h, False
    raise SvgOptionError(f"unknown paper size {text!r}; use one of "
                         f"{', '.join(PAPER_SIZES)} or WxHmm (e.g. 200x150mm)")


def is_paper_size(text: str) -> bool:
    """Whether ``text`` names a paper size (and so is not a colour)."""
    return (text.strip().lower() in {k.lower() for k in PAPER_SIZES}
            or _CUSTOM.fullmatch(text) is not None)


@dataclass(frozen=True)
class Page:
    """Where a frame lands on the page.

    Attributes
    ----------
    width_mm, height_mm : float
        The page.
    scale : float
        Millimetres per frame pixel.
    offset : (float, float)
        Position of the frame's top-left corner on the page, mm.
    """

    width_mm: float
    height_mm: float
    scale: float
    offset: tuple[float, float]

    def to_page(self, xy: np.ndarray) -> np.ndarray:
        """Frame pixels (n, 2) to page millimetres (a new array)."""
        return np.asarray(xy, dtype=np.float64) * self.scale + np.asarray(self.offset)


def layout(frame_w: int, frame_h: int, paper: str | None = None,
           margin_mm: float | None = None, pixel_mm: float = PX_MM) -> Page:
    """Fit a frame on paper (centred, inside the margin) or size the page to it.

    Parameters
    ----------
    frame_w, frame_h : int
        The frame in pixels.
    paper : str, optional
        ``A4``, ``A3``, ``letter``, ... or ``WxHmm``; named sizes turn to landscape
        for a landscape frame.  Without it the page is the frame at 96 px per inch.
    margin_mm : float, optional
        Blank border; 10 mm on paper by default, none without paper.
    pixel_mm : float
        Without paper: millimetres per frame pixel (96 px per inch; a frame
        drawn at ``--scale S`` takes ``PX_MM / S``, the 1x drawing's page).

    Raises
    ------
    SvgOptionError
        For an unknown paper, a negative margin or one that leaves no room.
    """
    margin = (10.0 if paper is not None else 0.0) if margin_mm is None else float(margin_mm)
    if not margin >= 0.0:
        raise SvgOptionError(f"margin {margin_mm} must be zero or more millimetres")
    if paper is None:
        w, h = frame_w * pixel_mm + 2 * margin, frame_h * pixel_mm + 2 * margin
        return Page(w, h, pixel_mm, (margin, margin))
    w, h, named = parse_paper(paper)
    if named and (frame_w > frame_h) != (w > h):
        w, h = h, w
    room_w, room_h = w - 2 * margin, h - 2 * margin
    if room_w <= 1.0 or room_h <= 1.0:
        raise SvgOptionError(f"a margin of {margin:g} mm leaves no room on {w:g}x{h:g} mm "
                             f"paper; use a margin below {min(w, h) / 2 - 1:g} mm")
    scale = min(room_w / frame_w, room_h / frame_h)
    return Page(w, h, scale, ((w - frame_w * scale) / 2, (h - frame_h * scale) / 2))


def to_subunits(xy: np.ndarray) -> np.ndarray:
    """Document units to the integer coordinates written."""
    return np.rint(np.asarray(xy, dtype=np.float64) * SUBUNITS).astype(np.int64)


def path_data(points: list[np.ndarray], closed: bool) -> list[str]:
    """``d`` attributes of integer polylines (each (n, 2) int64)."""
    if not points:
        return []
    lengths = [len(p) for p in points]
    text = np.concatenate(points).astype(str)
    flat = [f"{a} {b}" for a, b in text.tolist()]
    out, i = [], 0
    end = "Z" if closed else ""
    for n in lengths:
        out.append("M" + flat[i] + "L" + " ".join(flat[i + 1:i + n]) + end)
        i += n
    return out


@dataclass
class Layer:
    """An Inkscape layer: a group of paths sharing a style.

    Attributes
    ----------
    name : str
        The layer's label (``silhouettes``, ``tone 3``, ...).
    style : dict
        Presentation attributes of the group (fill, stroke, widths...).
    paths : list of str
        ``d`` attributes, drawn in this order.
    per_path : dict of str to list of float
        Attributes that differ from path to path (``fill-opacity`` of filled
        outlines, ``stroke-width`` of depth-scaled lines in integer units), one
        value per path.
    """

    name: str
    style: dict[str, str]
    paths: list[str] = field(default_factory=list)
    per_path: dict[str, list[float]] = field(default_factory=dict)


def _fmt(value: float) -> str:
    return f"{value:.4f}".rstrip("0").rstrip(".")


def write_document(layers: list[Layer], width: float, height: float, unit: str,
                   title: str) -> str:
    """The SVG text of ``layers`` on a ``width`` x ``height`` page in ``unit``.

    Parameters
    ----------
    layers : list of Layer
        Drawn bottom first; empty layers are kept so a plotter's pen list is stable.
    width, height : float
        Page size in ``unit``.
    unit : str
        ``"mm"`` or ``"px"``.
    title : str
        The document's ``<title>``.
    """
    vw, vh = round(width * SUBUNITS), round(height * SUBUNITS)
    out = ['<?xml version="1.0" encoding="UTF-8" standalone="no"?>',
           XML_SIGNATURE,  # lets --force tell tamgen's drawing from a user's file
           '<svg xmlns="http://www.w3.org/2000/svg" '
           'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
           f'version="1.1" width="{_fmt(width)}{unit}" height="{_fmt(height)}{unit}" '
           f'viewBox="0 0 {vw} {vh}">',
           f"<title>{_escape(title)}</title>"]
    for i, layer in enumerate(layers):
        attrs = " ".join(f"{k}={quoteattr(xml_text(v))}" for k, v in layer.style.items())
        out.append(f'<g inkscape:groupmode="layer" id="layer{i + 1}" '
                   f"inkscape:label={quoteattr(xml_text(layer.name))} {attrs}>")
        names = list(layer.per_path)
        for i, d in enumerate(layer.paths):
            attrs = "".join(f'{n}="{_fmt(layer.per_path[n][i])}" ' for n in names)
            out.append(f'<path {attrs}d="{d}"/>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


# What XML 1.0 forbids anywhere in a document, even escaped: control characters
# (a tab, a newline and a carriage return aside), surrogates and U+FFFE/U+FFFF.
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def xml_text(text: str) -> str:
    """``text`` without the characters XML cannot hold (a ``--name`` or a file name may)."""
    return _NOT_XML.sub("", str(text))


def _escape(text: str) -> str:
    text = xml_text(text)
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def width_attr(width: float) -> str:
    """A stroke width in document units, as written (integer coordinates)."""
    return _fmt(width * SUBUNITS)
