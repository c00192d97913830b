"""Threshold TAMs (Webb, Praun, Finkelstein, Hoppe: "Fine Tone Control in Hardware Hatching", 2002).

Because a pack's tones nest, every texel of a level turns to ink at some
darkness and stays ink in every darker tone.  A threshold map stores, per
level, that darkness for every texel: a renderer inks a texel where the
wanted darkness exceeds its threshold, with one texture fetch, and the tone
becomes continuous instead of N blended steps, with no half-grey ghosts of
the next tone's strokes.

How the map is derived from the images alone (any nesting pack, hand-made
ones too):

1. A texel *turns on* in the first tone where it is at least half as dark as
   a full stroke: the 50% contour of the anti-aliased strokes.
2. The texels that turn on in one tone are grouped into strokes (8-connected
   components, joined across the toroidal wrap), and the strokes of a tone get
   a staggered order, spread evenly over the tile, so that between two tones
   whole strokes appear one after another instead of all fading in together.
3. Ordering every texel by (tone it turns on in, stroke order, darker first;
   texels never on last, darker first) and replacing the order by its rank gives thresholds
   spread evenly over 0..1: the fraction of texels with a threshold below ``D``
   is ``D``, so full ink on those texels has mean darkness exactly ``D``, at
   every level.

A renderer keeps edges soft with a narrow linear ramp around the threshold
(:func:`ramp_darkness` and ``shaders/tam_threshold.glsl``), offset so that the
mean darkness stays exactly ``D``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import PackError
from .pack import Pack

# A texel whose darkest tone stays below this never turns to ink (paper grain).
FAINT = 0.04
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
        at which the texel turns to ink.  Thresholds are spread evenly, so the
        fraction of texels below ``D`` is ``D``.
    tones : list of float
        The pack's measured darkness of every tone at its finest level,
        lightest first (``tones[-1]`` is the darkest a render reaches).
    """

    levels: list[np.ndarray]
    tones: list[float]

    @property
    def sizes(self) -> list[int]:
        return [int(lv.shape[0]) for lv in self.levels]

    @property
    def darkest(self) -> float:
        return float(self.tones[-1])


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


def _stroke_order(labels: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Order in [0, 1) of components 1..n (index 0 unused), spread evenly over the tile.

    The tile is cut into cells holding a few strokes each; within a cell the
    strokes take turns at random, and every cell advances at the same rate, so
    the strokes that appear between two tones are spread over the tile (as the
    generator spread them) rather than clumped.
    """
    order = np.zeros(n + 1)
    if n == 0:
        return order
    size = labels.shape[0]
    grid = int(np.clip(np.sqrt(n / 4.0), 1, 16))
    index = np.arange(size)
    rows = np.bincount(labels.ravel(), weights=np.repeat(index, size), minlength=n + 1)
    cols = np.bincount(labels.ravel(), weights=np.tile(index, size), minlength=n + 1)
    area = np.maximum(np.bincount(labels.ravel(), minlength=n + 1), 1)
    cell = ((rows / area * grid // size).astype(np.int64) * grid
            + (cols / area * grid // size).astype(np.int64))[1:]
    jitter = rng.random(n)
    # Rank of every stroke within its cell, as a fraction of the cell's strokes.
    by_cell = np.lexsort((jitter, cell))
    counts = np.bincount(cell, minlength=grid * grid)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.empty(n)
    rank[by_cell] = np.arange(n) - starts[cell[by_cell]]
    order[1:] = (rank + rng.random(n)) / counts[cell]
    return order


def derive_level(stack: np.ndarray, seed: int = 0) -> np.ndarray:
    """The threshold map of one level.

    Parameters
    ----------
    stack : ndarray
        ``uint8`` (tones, size, size), lightest tone first, 255 = paper; nested.
        Not modified.
    seed : int
        Seed of the stroke order between tones (fixed: same pack, same map).

    Returns
    -------
    ndarray
        ``float32`` (size, size) thresholds, evenly spread over (0, 1).
    """
    n_tones, size, _ = stack.shape
    rng = np.random.default_rng(seed)
    dark = 1.0 - stack.astype(np.float32) / np.float32(255.0)
    final = dark[-1]
    # A texel is on where it is at least half as dark as a full stroke (the
    # pack's near-darkest texels): the 50% contour of an anti-aliased stroke,
    # for ink and for pencil's lighter graphite alike.
    full = max(float(np.percentile(final, 98.0)), FAINT)
    on = dark >= 0.5 * full
    # First tone a texel is on in (nesting makes `on` monotone); n_tones = never.
    turn_on = np.where(on.any(axis=0), on.argmax(axis=0), n_tones)
    at_turn_on = np.take_along_axis(dark, np.minimum(turn_on, n_tones - 1)[None], axis=0)[0]

    stroke = np.zeros((size, size))
    for t in range(n_tones):
        mask = turn_on == t
        labels, n = _wrapped_labels(mask, through=turn_on < t, reach=STROKE_GAP)
        if n:
            stroke = np.where(mask, _stroke_order(labels, n, rng)[labels], stroke)
    # One sortable key: the tone a texel turns on in, then its stroke's order,
    # then darker first (a stroke's core before its edge).  Texels that are
    # never on come last, darkest first.
    key = turn_on.astype(np.float64) * 2.0 + stroke + (1.0 - at_turn_on) * 1e-3
    never = turn_on == n_tones
    key[never] = n_tones * 2.0 + (1.0 - final[never])
    order = np.argsort(key.ravel(), kind="stable")
    rank = np.empty(size * size, dtype=np.float64)
    rank[order] = np.arange(size * size)
    return ((rank + 0.5) / (size * size)).astype(np.float32).reshape(size, size)


def derive_threshold(pack: Pack, seed: int = 0) -> ThresholdMap:
    """Derive the threshold map of every level of a nesting pack.

    Parameters
    ----------
    pack : tamgen.Pack
        Not modified.
    seed : int
        Seed of the order in which strokes appear between two tones.

    Returns
    -------
    ThresholdMap

    Raises
    ------
    PackError
        When the tones do not nest (naming the first tone pair that breaks it).
    """
    check_nesting(pack)
    levels = [derive_level(np.stack([pack.images[t][m] for t in range(pack.n_tones)]),
                           seed=seed + m) for m in range(pack.n_levels)]
    tones = [float(v) for v in measured_tones(pack)]
    return ThresholdMap(levels=levels, tones=tones)


def measured_tones(pack: Pack) -> np.ndarray:
    """Mean darkness of every tone at the finest level, lightest first (float64)."""
    return np.array([float(pack.darkness(t, 0).mean()) for t in range(pack.n_tones)])


def ramp_darkness(darkness: np.ndarray | float, ramp: float = DEFAULT_RAMP) -> np.ndarray:
    """Where to centre the soft ramp so that mean ink equals ``darkness``.

    A texel with threshold ``h`` gets ink ``clamp((s - h) / ramp, 0, 1)``.  With
    thresholds spread evenly over 0..1 the mean ink is ``s - ramp / 2`` once
    ``s >= ramp`` and ``s**2 / (2 ramp)`` below, so ``s`` is the inverse of that:
    exact tone, no ink at darkness 0.  The shader does the same.
    """
    d = np.asarray(darkness, dtype=np.float64)
    return np.where(d < 0.5 * ramp, np.sqrt(2.0 * ramp * np.maximum(d, 0.0)), d + 0.5 * ramp)


def ink(thresholds: np.ndarray, darkness: float, ramp: float = DEFAULT_RAMP) -> np.ndarray:
    """Ink coverage (0 = paper, 1 = ink) of every texel at ``darkness`` (CPU reference)."""
    s = ramp_darkness(darkness, ramp)
    return np.clip((s - thresholds) / ramp, 0.0, 1.0)
