"""A pack redrawn larger, for a frame drawn at a resolution scale (``render --scale``).

A frame drawn at 4x its pixels should be the same drawing at 4x the detail:
strokes 4x as long and as wide on screen, still crisp.  Magnifying the pack's
texture 4x would blur them, so the pack is re-baked from its strokes at the
power-of-two size nearest the magnification (``bake --size``, the ``scale``
mode: the tile scales, stroke width included), and only what is left over
is magnified or minified by the texture coordinates.

The baked pack is kept in tamgen's cache (:mod:`tamgen.cache`), keyed by
everything it is drawn from (images, strokes, stroke image, manifest,
size), so a second render at the same scale reads it back.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np

from .pack import STROKE_IMAGE_NAME, Pack

VERSION = "1"
MAX_SIZE = 2048  # the largest pack bake draws


def baked_size(pack: Pack, magnification: float) -> int:
    """The power-of-two size to draw ``pack`` at for ``magnification`` screen px per texel.

    The pack's own size when it has no strokes to redraw or is not magnified
    by at least sqrt(2); never above :data:`MAX_SIZE`.
    """
    own = pack.sizes[0]
    if not pack.strokes or "params" not in pack.manifest or magnification <= math.sqrt(2.0):
        return own
    steps = round(math.log2(magnification))
    return int(max(own, min(MAX_SIZE, own * 2 ** steps)))


def _key(pack: Pack, size: int) -> str:
    from . import cache

    arrays = {f"t{t}m{m}": img for t, levels in enumerate(pack.images)
              for m, img in enumerate(levels)}
    stroke_image = pack.attachments.get(STROKE_IMAGE_NAME, b"")
    arrays["stroke_image"] = np.frombuffer(stroke_image, dtype=np.uint8)
    params = {"size": size, "manifest": pack.manifest, "strokes": pack.strokes}
    return cache.cache_key("scaled-pack", VERSION, arrays, params)


def scaled_pack(pack: Pack, size: int, progress: Callable[[int], None] | None = None) -> Pack:
    """``pack`` re-baked at ``size`` (:func:`tamgen.bake`, ``scale`` mode), from the cache if there.

    Parameters
    ----------
    pack : Pack
        Made by ``tamgen generate`` (it has strokes and parameters).  Not modified.
    size : int
        A power of two up to :data:`MAX_SIZE`; the pack's own returns ``pack``.
    progress : callable, optional
        Called with 1 after each tone column when it is drawn (``pack.n_tones`` in all).

    Returns
    -------
    Pack
        Named as the source pack, read from its folder.
    """
    from . import cache
    from .baking import bake

    if size == pack.sizes[0]:
        return pack
    key = _key(pack, size)
    hit = cache.load(key)
    baked = _from_entry(hit, pack) if hit is not None else None
    if baked is None:
        baked = bake(pack, size=size, progress=progress, mode="scale")
        entry = {f"t{t}m{m}": img for t, levels in enumerate(baked.images)
                 for m, img in enumerate(levels)}
        entry["shape"] = np.array([baked.n_tones, baked.n_levels], dtype=np.int64)
        entry["manifest"] = _text(baked.manifest)
        entry["strokes"] = _text(baked.strokes)
        cache.store(key, entry)
    elif progress is not None:
        progress(pack.n_tones)
    baked.manifest["name"] = pack.name
    baked.path = pack.path
    baked.attachments = dict(pack.attachments)
    return baked


def _text(value) -> np.ndarray:
    return np.frombuffer(json.dumps(value, sort_keys=True).encode("utf-8"), dtype=np.uint8)


def _from_entry(hit: dict[str, np.ndarray], source: Pack) -> Pack | None:
    """The cached pack, or None when the entry is not whole (then it is drawn again)."""
    try:
        n_tones, n_levels = (int(v) for v in hit["shape"])
        images = [[np.array(hit[f"t{t}m{m}"], dtype=np.uint8) for m in range(n_levels)]
                  for t in range(n_tones)]
        manifest = json.loads(bytes(hit["manifest"]).decode("utf-8"))
        strokes = json.loads(bytes(hit["strokes"]).decode("utf-8"))
    except (KeyError, ValueError, TypeError):
        return None
    if not isinstance(manifest, dict) or not isinstance(strokes, list):
        return None
    return Pack(images=images, manifest=manifest, strokes=strokes)
