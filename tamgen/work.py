"""Drawing work a pack's strokes will take, checked before any is drawn (issue 25).

Every stroke in a ``strokes.json`` is checked on its own (:func:`tamgen.baking.stroke_problem`:
width up to the tile, length up to two tiles), and a pack may list up to
:data:`tamgen.pack.MAX_STROKES` of them.  Within those bounds a crafted list
still makes the redrawing unbounded: 2000 strokes 256 px wide and two tiles
long (a 740 KB file) kept ``inspect`` busy 81 s and ``export -f svg`` 177 s, and
the limit allows a thousand times that.  A bound on coverage would refuse real
packs (a light-stroke pack covers its tile 771 times), so the bound is on work.

:func:`stroke_work` counts the pixels the rasteriser visits: for every stroke,
at every level that draws it (its own and each finer one), the window
``tamgen.kernels._rasterize`` searches (computed with the kernel's own
formulas), plus :data:`STAMP_OVERHEAD` for the call itself.  Every command that
redraws strokes reads them through :func:`tamgen.baking.load_strokes`, which
checks the total with :func:`check_work` before the first stroke is drawn.
The SVG export also writes every stroke of tones 0..t into tile (t, m), work
that grows with the tones and not with pixels: :func:`svg_tile_work` counts it
against the same limit before the first tile is written.

The limit is :data:`DEFAULT_LIMIT` work units, or ``TAMGEN_WORK_LIMIT`` when set:
a number such as ``5e10`` or ``50G`` (decimal units), or ``off`` for no check.

Measured at a load of 5-6 on this 2-core machine (all figures in the issue's
closing note): ``bake`` and ``inspect`` draw about 1e7 units a second
(1.3e7 for the 2000-stroke crafted pack, 1.2e7-2.2e7 for a light-stroke 64 px pack),
the threshold export about 1.7e7 and ``export -f svg`` about 4e6 (its tile
writing, counted by :func:`svg_tile_work`, 2.5e5-1.7e6 a second: a light-stroke
64 px pack estimates 2.0e8 units of tiles and took 199 s, the pencil preset at
2048 px 7.8e7 and 308 s).  The default
limit of 1e9 units is some 100 s of ``bake`` at that load.  Every pack tamgen
generates stays well under it: the bundled presets generated at 2048 px
estimate at most 1.2e8 units and a light-stroke pack (``darkness_range`` 0.01,
64 px, 19,000 strokes) 1.5e8, while the crafted pack's 2000 strokes, as wide as
the tile and two tiles long, estimate 1.6e9 and are refused in about 10 ms.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np

from .errors import TamgenError
from .limits import env_limit

ENV = "TAMGEN_WORK_LIMIT"
#: Work units (rasteriser pixels) allowed without ``TAMGEN_WORK_LIMIT``.
DEFAULT_LIMIT = 1_000_000_000
#: Work of one stamp besides its pixels (the call, the composite), in pixel units.
STAMP_OVERHEAD = 4000
#: Work of writing one stroke into one SVG tile, in the same units (the SVG export writes
#: every stroke of tones 0..t into tile (t, m): 0.7-1.5 ms a stroke and tile at load 3-6).
SVG_TILE_COST = 1500
_UNITS = {"": 1, "K": 10**3, "M": 10**6, "G": 10**9, "T": 10**12}


class WorkLimitError(TamgenError):
    """Drawing work more than the limit allows (exit 1)."""


def parse_work(text: str) -> int:
    """Units of ``5e10``, ``50G``, ``2000M`` or ``123456`` (decimal units)."""
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?(?:e\d+)?)\s*([KMGT]?)\s*", text, re.IGNORECASE)
    if match is None:
        raise TamgenError(f"{ENV}={text!r} is not an amount of work; give e.g. 5e11, 500G "
                          "or off")
    return int(float(match.group(1)) * _UNITS[match.group(2).upper()])


def work_limit() -> tuple[int | None, str]:
    """The limit in work units (None: no check) and where it comes from, for the message."""
    return env_limit(ENV, parse_work, lambda: (DEFAULT_LIMIT, "the default limit"))


def stroke_work(strokes: Sequence, sizes: Sequence[int], width_scale: float = 1.0) -> int:
    """Pixels the rasteriser visits drawing ``strokes`` into levels of ``sizes``.

    Parameters
    ----------
    strokes : sequence of Stroke
        Checked strokes (:func:`tamgen.baking.stroke_problem`).
    sizes : sequence of int
        Edge of every level, finest first; a stroke of ``level`` L is drawn into
        levels 0..L.
    width_scale : float
        Factor on every stroke's width (a re-bake at another size in ``scale`` mode).

    Returns
    -------
    int
        The window pixels summed over strokes and levels, plus
        :data:`STAMP_OVERHEAD` for each stamp.
    """
    if not strokes or not sizes:
        return 0
    f = np.array([(s.length, s.width, s.angle, s.bend, s.wobble[0], s.wobble[1], s.level)
                  for s in strokes], dtype=np.float64)
    length, width, angle, bend, amp, cycles, level = f.T
    width = width * width_scale
    rad = np.radians(angle)
    c, s = np.abs(np.cos(rad)), np.abs(np.sin(rad))
    ca, cb = np.maximum(c, s), np.minimum(c, s)
    total = 0.0
    top = np.minimum(level, len(sizes) - 1)
    for m, size in enumerate(sizes):
        drawn = top >= m
        if not drawn.any():
            continue
        # As in kernels._rasterize: the window is n_major columns by n_minor rows.
        length_px = length[drawn] * size
        bend_px = np.abs(bend[drawn]) * length_px
        band = 0.5 * width[drawn] + 0.75 + np.abs(amp[drawn])
        reach = band + bend_px
        tilt = (4.0 * np.abs(bend[drawn]) + 2 * math.pi * np.abs(amp[drawn]) * cycles[drawn]
                / np.maximum(length_px, 1e-9))
        a, b = ca[drawn], cb[drawn]
        follow = tilt <= 0.5
        across = np.where(follow,
                          band / np.maximum(a * (1.0 - 0.5 * tilt * tilt) - b * tilt, 0.25),
                          reach / a) + 1.0
        n_major = 2.0 * (0.5 * length_px * a + reach) + 2.0
        n_minor = np.ceil(2.0 * across) + 1.0
        total += float(np.sum(n_major * n_minor)) + STAMP_OVERHEAD * int(drawn.sum())
    return int(total)


def svg_tile_work(strokes: Sequence, n_levels: int, n_tones: int) -> int:
    """Work of writing ``strokes`` into a pack's SVG tiles and layer sheets.

    A stroke of tone T introduced at level L is written into the tiles of tones
    T..n_tones-1 and one layer sheet, at each of levels 0..L:
    :data:`SVG_TILE_COST` units each.
    """
    if not strokes or n_levels <= 0:
        return 0
    tone = np.array([s.tone for s in strokes], dtype=np.float64)
    level = np.array([s.level for s in strokes], dtype=np.float64)
    writes = (np.minimum(level, n_levels - 1) + 1.0) * (n_tones - tone + 1.0)
    return int(SVG_TILE_COST * float(np.sum(writes)))


def format_work(n: float) -> str:
    """``6.7e10``: work units, to two figures."""
    return f"{n:.1e}".replace("e+0", "e").replace("e+", "e")


def check_work(what: str, work: int, smaller: str) -> None:
    """Refuse drawing estimated at ``work`` units when that passes the limit.

    Parameters
    ----------
    what : str
        The work, for the message ("redrawing the 2000 strokes of pack evil").
    work : int
        Its estimate (:func:`stroke_work`).
    smaller : str
        How to ask for less ("regenerate the pack").

    Raises
    ------
    WorkLimitError
        One line: the estimate, the limit, how to ask for less and how to lift it.
    """
    limit, source = work_limit()
    if limit is None or work <= limit:
        return
    lift = f"to draw it anyway, set {ENV}={_round_up(work)} (or off)"
    raise WorkLimitError(f"{what} would take about {format_work(work)} units of drawing work "
                         f"(rasteriser pixels), more than {format_work(limit)} ({source}); "
                         f"{smaller}; {lift}")


def _round_up(n: int) -> str:
    return f"{-(-n // 10**9)}G"


__all__ = ["DEFAULT_LIMIT", "ENV", "STAMP_OVERHEAD", "SVG_TILE_COST", "WorkLimitError",
           "check_work", "format_work", "parse_work", "stroke_work", "svg_tile_work", "work_limit"]
