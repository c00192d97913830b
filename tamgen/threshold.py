"""Threshold TAMs: the pack's own images, with its strokes turning on one by one between tones.

After Webb, Praun, Finkelstein, Hoppe ("Fine Tone Control in Hardware
Hatching", NPAR 2002): a threshold map decides *when* a texel turns to ink as
the wanted darkness grows, so the tone is continuous and strokes switch
instead of fading in as half-grey ghosts.  What a texel shows is taken from
the pack itself: between two of the pack's tones it shows the lighter tone's
image until the stroke it belongs to turns on, then the darker tone's image.
So at each of the pack's tones the renderer draws that tone's image exactly,
grain, pressure, anti-aliased edges and tapered tails included, and between
two tones only the strokes the darker tone adds change, whole, one after
another.

Per level and per *interval* ``k`` (from tone ``k - 1`` to tone ``k``, with
blank paper before tone 0):

1. The texels the darker tone changes are grouped into its new strokes.  A
   pack made by ``tamgen generate`` carries its strokes (``strokes.json``):
   each changed texel belongs to the new stroke of largest coverage there
   (redrawn as the generator drew it), so strokes that cross or touch stay
   apart.  A pack without strokes (hand-made, or whose images no longer match
   its strokes) is read from its images alone: cores grown through the older
   ink they cross, on the torus (:func:`tamgen.threshold_kernels.interval_labels`).
   Texels no stroke covers (faint edges) join the nearest stroke through
   changed texels.
2. The strokes get an order in which every prefix is spread evenly over the
   tile, placed around the lighter tone's ink (:class:`tamgen.stroke_order.EvenOrder`).
3. Each stroke gets a *span* of the interval: its share of the ink the
   interval adds, one after another in that order, so the spans tile
   ``[0, 1]``.  At fraction ``f`` of the interval a texel shows
   ``mix(lighter, darker, clamp((f - start) / (end - start), 0, 1))``: the
   mean darkness grows linearly from one tone to the next, and on a flat
   face at most one stroke is half on at any moment, on a 1024 px pack as on
   a 256 px one.

Every texel of an interval stores its stroke's ``(start, end)`` (texels the
interval leaves unchanged take a changed neighbour's, so filtering keeps a
stroke's edge with its core).  Renderers keep, per level, one layer per
interval of ``(lighter tone, darker tone, start, end)`` as 16-bit UNORM
(:func:`tone_layers`): the previewer and the web viewer as a 2D array texture,
one fetch per pixel (``shaders/tam_threshold.glsl``); ``tamgen export
--format threshold`` writes the same layers.

The loops are compiled (:mod:`tamgen.threshold_kernels`) and the maps cached
by content (:func:`cached_threshold`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import PackError
from .pack import Pack
from .stroke_order import EvenOrder

# A texel whose lighter tone is at least this dark holds older ink new strokes cross.
FAINT = 0.04
# Read from the images alone, a stroke's core is darker in the darker tone by at
# least this share of its darkness there (new ink, not an overlap on older ink) ...
CORE = 0.5
# ... and by at least this much (not a faint edge).
CORE_MIN = 0.2
# Pieces of one new stroke separated by up to twice this many texels of older
# ink (the strokes it crosses) are kept together as one stroke (images alone).
STROKE_GAP = 2
# strokes.json describes the images when its strokes cover all but this share of
# the ink an interval adds; otherwise the images alone decide.
UNCOVERED = 0.02
# Spans are stored as 16-bit UNORM: 1/65535 steps, thousands of strokes per interval.
UNORM16 = 65535


@dataclass(frozen=True)
class ThresholdMap:
    """When each stroke of a pack turns on, per level and per interval between tones.

    Attributes
    ----------
    spans : list of ndarray
        ``uint16`` (n_tones, size_m, size_m, 2) arrays, finest level first:
        for interval ``k`` (tone ``k - 1``, or paper, to tone ``k``) the
        ``(start, end)`` of the span, in UNORM (``/ 65535``: fractions of the
        interval), of the stroke each texel belongs to.
    strokes : list of list of int
        ``strokes[m][k]``: how many strokes interval ``k`` of level ``m`` turns on.
    source : str
        ``"strokes"`` when the pack's strokes.json grouped the texels of every
        interval, ``"images"`` when the images alone did, ``"mixed"`` otherwise.
    images : list of ndarray
        ``uint8`` (n_tones, size_m, size_m): the pack's tones at every level,
        which :meth:`layers` combines with the spans.
    """

    spans: list[np.ndarray]
    strokes: list[list[int]]
    source: str
    images: list[np.ndarray]

    @property
    def sizes(self) -> list[int]:
        return [int(lv.shape[1]) for lv in self.spans]

    @property
    def n_tones(self) -> int:
        return int(self.spans[0].shape[0])

    def layers(self, level: int) -> np.ndarray:
        """:func:`tone_layers` of ``level``, what a renderer uploads: uint16 (tones, s, s, 4)."""
        return tone_layers(self.images[level], self.spans[level])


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


def _darkness(image: np.ndarray) -> np.ndarray:
    return 1.0 - image.astype(np.float64) / 255.0


def lighter_tone(stack: np.ndarray, k: int) -> np.ndarray:
    """The image an interval starts from: tone ``k - 1``, or blank paper for ``k = 0``."""
    return stack[k - 1] if k > 0 else np.full_like(stack[0], 255)


class _PackStrokes:
    """The strokes of a generated pack, redrawn per level as the generator drew them."""

    def __init__(self, pack: Pack) -> None:
        from .baking import _stroke_image, load_strokes, pack_params
        from .levels import LevelStack

        params = pack_params(pack)
        if list(params.level_sizes()) != list(pack.sizes):
            raise PackError(f"pack {pack.name}: its parameters do not give its level sizes")
        self.strokes = load_strokes(pack, pack.n_tones, pack.n_levels)
        self.stack = LevelStack.for_params(params, params.level_sizes(),
                                           int(pack.manifest.get("seed", 0)),
                                           stroke_image=_stroke_image(pack, params))

    def labels(self, tone: int, level: int) -> np.ndarray:
        """Per texel, the stroke of ``tone`` visible at ``level`` with the most coverage there.

        Strokes numbered 1.. in id order (ties keep the earlier stroke); 0 = none.
        """
        from . import threshold_kernels as kernels

        size = self.stack.sizes[level]
        best = np.zeros(size * size)
        labels = np.zeros(size * size, dtype=np.int64)
        n = 0
        for stroke in self.strokes:
            if stroke.tone != tone or stroke.level < level:
                continue
            flat, cover = self.stack.stamp(stroke, level)
            n += 1
            kernels.stamp_label(labels, best, flat, cover, n)
        return labels.reshape(size, size)


def _pack_strokes(pack: Pack) -> _PackStrokes | None:
    if not pack.strokes:
        return None
    try:
        return _PackStrokes(pack)
    except PackError:
        return None  # strokes.json that does not fit: the images alone decide


def _compact(labels: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels renumbered 1..n in order of their old numbers (strokes with no texel dropped)."""
    present = np.bincount(labels.ravel(), minlength=1) > 0
    present[0] = False
    remap = np.zeros(len(present), dtype=np.int64)
    remap[present] = np.arange(1, int(present.sum()) + 1)
    return remap[labels], int(present.sum())


def interval_labels(prev: np.ndarray, cur: np.ndarray,
                    stroke_labels: np.ndarray | None = None) -> tuple[np.ndarray, int, bool]:
    """The strokes interval ``prev -> cur`` adds: (labels 1..n on changed texels, n, from strokes).

    Parameters
    ----------
    prev, cur : ndarray
        ``uint8`` (size, size) images, ``cur`` nowhere lighter.  Not modified.
    stroke_labels : ndarray, optional
        The new strokes' footprints from strokes.json (see ``_PackStrokes.labels``);
        used when they cover all but :data:`UNCOVERED` of the added ink.
    """
    from . import threshold_kernels as kernels

    prev = np.ascontiguousarray(prev, dtype=np.uint8)
    cur = np.ascontiguousarray(cur, dtype=np.uint8)
    changed = cur < prev
    gain = _darkness(cur) - _darkness(prev)
    if stroke_labels is not None:
        labels = np.where(changed, stroke_labels, 0)
        total = float(gain.sum())
        uncovered = float(gain[changed & (labels == 0)].sum())
        if uncovered <= UNCOVERED * total:
            labels, n = _compact(labels)
            labels = np.ascontiguousarray(labels, dtype=np.int64)
            n = kernels.attach(labels, np.ascontiguousarray(changed), n)
            return labels, int(n), True
    labels, n = kernels.interval_labels(prev, cur, np.float32(FAINT), np.float32(CORE),
                                        np.float32(CORE_MIN), STROKE_GAP)
    return labels, int(n), False


def interval_spans(prev: np.ndarray, cur: np.ndarray, labels: np.ndarray,
                   n: int) -> np.ndarray:
    """``uint16`` (size, size, 2): the (start, end) span of every texel's stroke in the interval.

    The strokes are ordered evenly around ``prev``'s ink (:class:`EvenOrder`);
    each stroke's span is its share of the ink the interval adds, in that
    order.  Unchanged texels take the span of the neighbour that changes most
    (bilinear filtering then keeps a stroke's edge switching with its core),
    or (0, 0).
    """
    from . import threshold_kernels as kernels

    gain = np.ascontiguousarray(_darkness(cur) - _darkness(prev))
    start = np.zeros(n + 1, dtype=np.uint16)
    end = np.zeros(n + 1, dtype=np.uint16)
    if n:
        order = EvenOrder(gain, older=_darkness(prev)).tone(labels, n)
        ink = np.bincount(labels.ravel(), weights=gain.ravel(), minlength=n + 1)[1:]
        total = float(ink.sum())
        ranked = np.argsort(order[1:], kind="stable")
        ends = np.cumsum(ink[ranked]) / total if total > 0 else np.linspace(1 / n, 1, n)
        starts = np.concatenate([[0.0], ends[:-1]])
        end[1 + ranked] = np.round(np.clip(ends, 0.0, 1.0) * UNORM16)
        start[1 + ranked] = np.round(np.clip(starts, 0.0, 1.0) * UNORM16)
    return kernels.texel_spans(np.ascontiguousarray(labels, dtype=np.int64), gain, start, end)


def derive_level(stack: np.ndarray, strokes: list[np.ndarray | None] | None = None
                 ) -> tuple[np.ndarray, list[int], list[bool]]:
    """The spans of every interval of one level.

    Parameters
    ----------
    stack : ndarray
        ``uint8`` (tones, size, size), lightest tone first, 255 = paper; nested.
        Not modified.
    strokes : list of ndarray or None, optional
        Per tone, the footprints of the strokes it adds (from strokes.json).

    Returns
    -------
    (ndarray, list of int, list of bool)
        ``uint16`` (tones, size, size, 2) spans; the stroke count of every
        interval; whether strokes.json grouped it.
    """
    stack = np.ascontiguousarray(stack, dtype=np.uint8)
    n_tones, size = stack.shape[0], stack.shape[1]
    spans = np.zeros((n_tones, size, size, 2), dtype=np.uint16)
    counts, from_strokes = [], []
    for k in range(n_tones):
        prev, cur = lighter_tone(stack, k), stack[k]
        labels, n, used = interval_labels(prev, cur, None if strokes is None else strokes[k])
        spans[k] = interval_spans(prev, cur, labels, n)
        counts.append(n)
        from_strokes.append(used)
    return spans, counts, from_strokes


def derive_threshold(pack: Pack) -> ThresholdMap:
    """Derive when every stroke of a nesting pack turns on, at every level.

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
    drawn = _pack_strokes(pack)
    spans, strokes, used = [], [], []
    for m in range(pack.n_levels):
        footprints = None if drawn is None else [drawn.labels(t, m) for t in range(pack.n_tones)]
        level, counts, from_strokes = derive_level(_stack(pack, m), footprints)
        spans.append(level)
        strokes.append(counts)
        used.extend(from_strokes)
    source = "strokes" if all(used) else ("images" if not any(used) else "mixed")
    return ThresholdMap(spans=spans, strokes=strokes, source=source,
                        images=[_stack(pack, m) for m in range(pack.n_levels)])


def _stack(pack: Pack, level: int) -> np.ndarray:
    return np.stack([pack.images[t][level] for t in range(pack.n_tones)])


# Bump when derive_threshold's results change: cached maps of older code are ignored.
# 3: compiled derivation (tamgen/threshold_kernels.py).
# 4: per interval, the strokes' spans (the texel shows the pack's own tones).
VERSION = "4"


def cached_threshold(pack: Pack) -> ThresholdMap:
    """:func:`derive_threshold`, kept in tamgen's cache keyed by the pack's content.

    The key is a SHA-256 of every image, the strokes, the parameters and stroke
    image they are redrawn with, and :data:`VERSION` (see :mod:`tamgen.cache`),
    so an edited pack or newer code derives afresh; a missing, corrupt or
    unwritable cache only costs the derivation.
    """
    from . import cache

    check_nesting(pack)
    arrays = {f"t{t}m{m}": img for t, levels in enumerate(pack.images)
              for m, img in enumerate(levels)}
    for name, data in sorted(pack.attachments.items()):
        arrays[f"attachment:{name}"] = np.frombuffer(data, dtype=np.uint8)
    params = {"strokes": pack.strokes, "params": pack.manifest.get("params"),
              "seed": pack.manifest.get("seed")}
    key = cache.cache_key("threshold", VERSION, arrays, params)
    hit = cache.load(key)
    n = pack.n_levels
    if hit is not None and all(f"s{m}" in hit for m in range(n)) and "strokes" in hit \
            and "source" in hit:
        spans = [hit[f"s{m}"] for m in range(n)]
        if all(s.dtype == np.uint16 and s.shape == (pack.n_tones, size, size, 2)
               for s, size in zip(spans, pack.sizes)):
            return ThresholdMap(spans=spans, strokes=hit["strokes"].tolist(),
                                source=str(hit["source"]),
                                images=[_stack(pack, m) for m in range(n)])
    tmap = derive_threshold(pack)
    cache.store(key, {**{f"s{m}": lv for m, lv in enumerate(tmap.spans)},
                      "strokes": np.array(tmap.strokes, dtype=np.int64),
                      "source": np.array(tmap.source)})
    return tmap


def tone_layers(stack: np.ndarray, spans: np.ndarray) -> np.ndarray:
    """The layers a renderer samples at one level: ``uint16`` (tones, size, size, 4).

    Layer ``k`` holds, as 16-bit UNORM: R = tone ``k - 1`` (paper for ``k = 0``),
    G = tone ``k`` (8-bit values widened exactly, ``value * 257``), B and A =
    the start and end of the texel's stroke span.

    Parameters
    ----------
    stack : ndarray
        ``uint8`` (tones, size, size) images of the level, lightest first.
    spans : ndarray
        ``uint16`` (tones, size, size, 2), :attr:`ThresholdMap.spans` of the level.
    """
    stack = np.asarray(stack, dtype=np.uint8)
    out = np.empty((*spans.shape[:3], 4), dtype=np.uint16)
    for k in range(stack.shape[0]):
        out[k, ..., 0] = lighter_tone(stack, k).astype(np.uint16) * 257
        out[k, ..., 1] = stack[k].astype(np.uint16) * 257
    out[..., 2:] = spans
    return out


def span_tables(spans: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One interval's spans as each texel's stroke number and the strokes' span tables.

    An interval's spans are a handful of distinct ``(start, end)`` pairs, one
    per stroke, so they travel compactly (the web page and the glTF asset) as
    an index image and two tables: ``start[index] , end[index]`` gives back
    ``spans``.

    Parameters
    ----------
    spans : ndarray
        ``uint16`` (size, size, 2): :attr:`ThresholdMap.spans` of one level and interval.

    Returns
    -------
    index : ndarray
        ``uint16`` (size, size).
    start, end : ndarray
        ``uint16`` tables, one entry per distinct span.
    """
    spans = np.asarray(spans, dtype=np.uint16)
    code = (spans[..., 0].astype(np.uint32) << 16) | spans[..., 1]
    table, index = np.unique(code, return_inverse=True)
    if len(table) > 1 << 16:
        raise PackError(f"a level of this pack has {len(table)} strokes in one tone "
                        "interval, more than a 16-bit stroke index holds (65536); "
                        "use a smaller --size")
    return (index.reshape(code.shape).astype(np.uint16), (table >> 16).astype(np.uint16),
            (table & 0xFFFF).astype(np.uint16))


def tone_layer_index(tone: float, n_tones: int) -> tuple[int, float]:
    """The interval (layer) a tone index in ``[-1, n_tones - 1]`` falls in, and the fraction.

    As ``tamToneLayer`` in ``shaders/tam_threshold.glsl``: layer ``ceil(tone)``
    clamped to ``0 .. n_tones - 1``, fraction ``tone - (layer - 1)``; a tone of
    the pack itself is the end of its own interval (fraction 1).
    """
    t = float(np.clip(tone, -1.0, n_tones - 1))
    layer = int(np.clip(np.ceil(t), 0, n_tones - 1))
    return layer, float(np.clip(t - (layer - 1), 0.0, 1.0))


def stroke_on(start: np.ndarray, end: np.ndarray, fraction: float,
              soft: float = 0.0) -> np.ndarray:
    """How far a texel's stroke is on at ``fraction`` of its interval (``tamStrokeOn``).

    The stroke ramps on across its own span; ``soft`` (the tone's change over
    about a pixel) widens the ramp, centred on the span, where the tone varies
    across the surface.  Exactly off at the interval's start and on at its end.
    """
    start = np.asarray(start, dtype=np.float64)
    end = np.asarray(end, dtype=np.float64)
    width = np.clip(np.maximum(end - start, soft), 1e-6, 1.0)
    lo = np.clip(0.5 * (start + end) - 0.5 * width, 0.0, 1.0 - width)
    return np.clip((fraction - lo) / width, 0.0, 1.0)


def render_level(layers: np.ndarray, tone: float) -> np.ndarray:
    """Paper value (1 = paper, 0 = ink) of every texel of a level drawn at a tone index.

    The CPU reference of ``tamSampleTone``: ``layers`` from :func:`tone_layers`,
    ``tone`` in ``[-1, n_tones - 1]`` (``tamToneIndex`` of the darkness).
    """
    layer, fraction = tone_layer_index(tone, layers.shape[0])
    texels = layers[layer].astype(np.float64) / UNORM16
    on = stroke_on(texels[..., 2], texels[..., 3], fraction)
    return texels[..., 0] + on * (texels[..., 1] - texels[..., 0])
