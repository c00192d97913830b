"""Threshold TAMs (Webb, Praun, Finkelstein, Hoppe: "Fine Tone Control in Hardware Hatching", 2002).

Because a pack's tones nest, every texel of a level turns to ink at some
darkness and stays ink in every darker tone.  A threshold map stores, per
level, that darkness for every texel: a renderer inks a texel where the
wanted darkness exceeds its threshold, with one texture fetch, and the tone
becomes continuous instead of N blended steps, with no half-grey ghosts of
the next tone's strokes.

What a texel shows once it is on is its *ink value*: its darkness in the
pack's darkest tone.  So the strokes keep their own look at every tone --
pencil's graphite grain and pressure, the anti-aliased edges of ink -- and the
darkest tone is reproduced exactly.  The previewer keeps both maps in one
two-channel texture (threshold in R, ink value in G), one fetch per pixel.

How the map is derived from the images alone (any nesting pack, hand-made
ones too):

1. A texel *turns on* in the first tone where it reaches a quarter of its
   darkness in the darkest tone (texels that stay near paper never turn on): a
   stroke's core and its anti-aliased edge turn on with the stroke.
2. The texels that turn on in one tone are grouped into strokes (8-connected
   components, pieces cut apart by older strokes they cross joined again, and
   joined across the toroidal wrap).  The strokes of a tone get an order in
   which every prefix is spread evenly over the tile
   (:class:`tamgen.stroke_order.EvenOrder`), so that between two tones whole
   strokes appear one after another, filling the gaps, instead of all fading
   in together or clumping.
3. Every texel is ordered by (the tone it turns on in, its stroke's order,
   darker first; texels never on last), and its threshold is the ink of all
   texels before it: the cumulative ink value over that order, per texel of
   the level.  Inking every texel below ``D`` then gives mean darkness exactly
   ``D``, at every level, up to the darkest tone.

A renderer keeps edges soft with a narrow linear ramp around the threshold
(:func:`ramp_centre` and ``shaders/tam_threshold.glsl``), placed so that the
mean darkness stays ``D``.

The loops are compiled (:mod:`tamgen.threshold_kernels`): a 1024 px pack
derives in a few tenths of a second (``benchmarks/bench_render.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import PackError
from .pack import Pack
from .stroke_order import EvenOrder

# A texel whose darkest tone stays below this never turns to ink (paper grain).
FAINT = 0.04
# A texel turns on in the first tone where it has this share of its darkest-tone
# darkness: low enough that a thin line split over two rows of texels turns on
# in both (at one half, it breaks into dashes where it crosses between rows).
TURN_ON = 0.25
# Width of the soft ramp around the threshold, in darkness (see ramp_darkness).
DEFAULT_RAMP = 0.03
# Pieces of one new stroke separated by up to twice this many texels of older
# ink (the strokes it crosses) are kept together as one stroke.
STROKE_GAP = 1
# A stroke's core: the texels at least this share as dark as they end up.  Strokes
# are the components of their cores, so two parallel strokes whose faint edges
# touch stay two strokes; an edge texel joins the core within two texels of it.
CORE = 0.5


@dataclass(frozen=True)
class ThresholdMap:
    """Per-level threshold maps of a pack.

    Attributes
    ----------
    levels : list of ndarray
        ``float32`` (size_m, size_m) arrays, finest first: the darkness (0..1)
        at which the texel turns to ink.  Inking every texel below ``D`` (with
        its ink value) gives mean darkness ``D``, up to the darkest tone.
    ink : list of ndarray
        ``float32`` (size_m, size_m) arrays: the darkness a texel shows once on
        (its darkness in the pack's darkest tone).
    """

    levels: list[np.ndarray]
    ink: list[np.ndarray]

    @property
    def sizes(self) -> list[int]:
        return [int(lv.shape[0]) for lv in self.levels]


def check_nesting(pack: Pack) -> None:
    """Raise :class:`PackError` naming the first tone pair that does not nest.

    Nesting: at every level, tone ``t + 1`` is nowhere lighter than tone ``t``.
    """
    for t in range(pack.n_tones - 1):
        for m in range(pack.n_levels):
            lighter = int(np.count_nonzero(pack.images[t + 1][m] > pack.images[t][m]))
            if lighter:
                raise PackError(
                    f"pack {pack.name}: tones {t} and {t + 1} do not nest ({lighter} pixels of "
                    f"tone {t + 1} are lighter than tone {t} at level {m}); a threshold map needs "
                    "nested tones: regenerate the pack with `tamgen generate`")


def derive_level(stack: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The threshold map and ink values of one level.

    Parameters
    ----------
    stack : ndarray
        ``uint8`` (tones, size, size), lightest tone first, 255 = paper; nested.
        Not modified.

    Returns
    -------
    (ndarray, ndarray)
        ``float32`` (size, size) thresholds and ink values.
    """
    from . import threshold_kernels as kernels

    stack = np.ascontiguousarray(stack, dtype=np.uint8)
    n_tones = stack.shape[0]
    # First tone a texel is on in (nesting makes it stay on); n_tones = never.
    turn_on, final = kernels.tone_onsets(stack, np.float32(FAINT), np.float32(TURN_ON))
    # Every texel's slot in the order: its tone's strokes one after another, in
    # the even order, tone after tone; -1 = never on (after every slot).
    slot_of = np.full(final.shape, -1, dtype=np.int64)
    orderer = EvenOrder(final)
    slots = 0
    for t in range(n_tones):
        labels, n = kernels.stroke_labels(stack[t], final, turn_on, t, STROKE_GAP,
                                          np.float32(CORE))
        order = orderer.tone(labels, n)
        if n:
            slot = np.zeros(n + 1, dtype=np.int64)
            slot[1 + np.argsort(order[1:], kind="stable")] = np.arange(n)
            kernels.mark_slots(slot_of, labels, slot, slots)
            slots += n
    # Ordered by slot, then darker first (a stroke's core before its edge), the
    # threshold of a texel is the ink of every texel before it plus half its own.
    return kernels.thresholds(slot_of, slots, final, stack[-1]), final


def derive_threshold(pack: Pack) -> ThresholdMap:
    """Derive the threshold map of every level of a nesting pack.

    Parameters
    ----------
    pack : tamgen.Pack
        Not modified.

    Returns
    -------
    ThresholdMap

    Raises
    ------
    PackError
        When the tones do not nest (naming the first tone pair that breaks it).
    """
    check_nesting(pack)
    levels, ink = [], []
    for m in range(pack.n_levels):
        thresholds, values = derive_level(
            np.stack([pack.images[t][m] for t in range(pack.n_tones)]))
        levels.append(thresholds)
        ink.append(values)
    return ThresholdMap(levels=levels, ink=ink)


# Bump when derive_threshold's results change: cached maps of older code are ignored.
# 3: compiled derivation (tamgen/threshold_kernels.py): other float sums in the
# stroke order's blur, and a stroke's texels strictly before the next stroke's.
VERSION = "3"


def cached_threshold(pack: Pack) -> ThresholdMap:
    """:func:`derive_threshold`, kept in tamgen's cache keyed by the pack's images.

    The key is a SHA-256 of every image and :data:`VERSION`
    (see :mod:`tamgen.cache`), so an edited pack or newer code derives afresh;
    a missing, corrupt or unwritable cache only costs the derivation.
    """
    from . import cache

    check_nesting(pack)
    arrays = {f"t{t}m{m}": img for t, levels in enumerate(pack.images)
              for m, img in enumerate(levels)}
    key = cache.cache_key("threshold", VERSION, arrays, {})
    hit = cache.load(key)
    n = pack.n_levels
    if hit is not None and all(f"h{m}" in hit and f"i{m}" in hit for m in range(n)):
        return ThresholdMap(levels=[hit[f"h{m}"] for m in range(n)],
                            ink=[hit[f"i{m}"] for m in range(n)])
    tmap = derive_threshold(pack)
    cache.store(key, {**{f"h{m}": lv for m, lv in enumerate(tmap.levels)},
                      **{f"i{m}": lv for m, lv in enumerate(tmap.ink)}})
    return tmap


def ramp_centre(darkness: np.ndarray | float, ramp: float = DEFAULT_RAMP) -> np.ndarray:
    """Where to centre the soft ramp so that the mean darkness is ``darkness``.

    A texel with threshold ``h`` is on by ``clamp((s - h) / ramp, 0, 1)``.
    Thresholds spread ink evenly over 0..darkest, so the mean darkness is
    ``s - ramp / 2`` once ``s >= ramp`` and ``s**2 / (2 ramp)`` below; ``s`` is
    the inverse of that (no ink at darkness 0).  The shader does the same.
    """
    d = np.asarray(darkness, dtype=np.float64)
    return np.where(d < 0.5 * ramp, np.sqrt(2.0 * ramp * np.maximum(d, 0.0)), d + 0.5 * ramp)


def render_level(thresholds: np.ndarray, ink: np.ndarray, darkness: float,
                 ramp: float = DEFAULT_RAMP) -> np.ndarray:
    """Darkness of every texel of a level drawn at ``darkness`` (the CPU reference)."""
    s = ramp_centre(darkness, ramp)
    return np.clip((s - thresholds) / ramp, 0.0, 1.0) * ink
