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


def _wrapped_labels(mask: np.ndarray, through: np.ndarray | None = None,
                    reach: int = 0) -> tuple[np.ndarray, int]:
    """8-connected components of ``mask`` on a torus: (labels 1..n, 0 = background; n).

    With ``through`` and ``reach``, pieces of ``mask`` separated by at most
    ``2 * reach`` texels of ``through`` are one component: a new stroke that
    crosses older strokes is cut into pieces by them, and stays one stroke.
    """
    from scipy import ndimage, sparse
    from scipy.sparse.csgraph import connected_components

    eight = np.ones((3, 3), dtype=bool)
    grown = mask
    if through is not None and reach > 0:
        # Grow on a tile padded with its own wrap, so pieces join across the edge too.
        pad = np.pad(mask, reach, mode="wrap")
        allowed = np.pad(through | mask, reach, mode="wrap")
        grown = ndimage.binary_dilation(pad, eight, iterations=reach, mask=allowed)
        grown = grown[reach:-reach, reach:-reach] | mask
    labels, n = ndimage.label(grown, structure=eight)
    if n == 0:
        return labels, 0
    # Join components touching across the wrap: row 0 with the last row and
    # column 0 with the last column, diagonal neighbours included.
    pairs = []
    for a, b in ((labels[0], labels[-1]), (labels[:, 0], labels[:, -1])):
        for shift in (-1, 0, 1):
            bb = np.roll(b, shift)
            both = (a > 0) & (bb > 0)
            pairs.append(np.stack([a[both], bb[both]]))
    edges = np.concatenate(pairs, axis=1)
    if edges.shape[1] == 0:
        return np.where(mask, labels, 0), n
    graph = sparse.coo_matrix((np.ones(edges.shape[1]), (edges[0], edges[1])),
                              shape=(n + 1, n + 1))
    count, joined = connected_components(graph, directed=False)
    # Components are numbered in node order, so the background (node 0, never
    # joined to anything) stays 0 and the numbering is deterministic.
    return np.where(mask, joined[labels], 0), count - 1


def _stroke_labels(mask: np.ndarray, core: np.ndarray,
                   older: np.ndarray) -> tuple[np.ndarray, int]:
    """Strokes among the texels ``mask`` that turn on in one tone: (labels, count).

    Strokes are the components of their cores (the texels at least half as dark
    as they end up); the faint edge texels join the core next to them, so two
    parallel strokes whose edges touch stay two strokes.
    """
    labels, n = _wrapped_labels(mask & core, through=older, reach=STROKE_GAP)
    rows, cols = np.nonzero(mask & (labels == 0))
    if n and len(rows):
        # An edge texel joins the core label found within two texels (the
        # largest, to be deterministic), wrapping around the tile.
        size = mask.shape[0]
        near = np.zeros(len(rows), dtype=labels.dtype)
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                np.maximum(near, labels[(rows + dr) % size, (cols + dc) % size], out=near)
        labels = labels.copy()
        labels[rows, cols] = near
    # Edge texels with no core near them are strokes of their own.
    stray = mask & (labels == 0)
    if stray.any():
        extra, k = _wrapped_labels(stray)
        labels = np.where(stray, extra + n, labels)
        n += k
    return labels, n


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
    n_tones, size, _ = stack.shape
    dark = 1.0 - stack.astype(np.float32) / np.float32(255.0)
    final = dark[-1]
    on = (dark >= TURN_ON * final) & (final > FAINT)
    # First tone a texel is on in (nesting makes `on` monotone); n_tones = never.
    turn_on = np.where(on.any(axis=0), on.argmax(axis=0), n_tones)

    stroke = np.zeros((size, size))
    orderer = EvenOrder(final)
    for t in range(n_tones):
        mask = turn_on == t
        labels, n = _stroke_labels(mask, dark[t] >= 0.5 * final, turn_on < t)
        order = orderer.tone(labels, n)
        if n:
            stroke = np.where(mask, order[labels], stroke)
    # One sortable key: the tone a texel turns on in, then its stroke's order,
    # then darker first (a stroke's core before its edge); never-on texels last.
    key = turn_on.astype(np.float64) * 2.0 + stroke + (1.0 - final) * 1e-3
    order = np.argsort(key.ravel(), kind="stable")
    value = final.ravel().astype(np.float64)[order]
    # Threshold = the ink of every texel before this one, plus half its own.
    before = np.cumsum(value) - 0.5 * value
    thresholds = np.empty(size * size, dtype=np.float64)
    thresholds[order] = before / (size * size)
    return thresholds.astype(np.float32).reshape(size, size), final.copy()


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
VERSION = "2"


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
