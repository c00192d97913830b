"""Re-bake a pack at another size so that every level keeps its tone.

Strokes live in tile units, so a stroke set can be drawn at any size, but its
tone does not follow: where strokes that were apart share pixels, or fall
through the paper's tooth differently, overlap saturates differently, and a
level the pack never had (its levels run down to the pack's ``min_size``
whatever the new size) has no strokes of its own.  So the strokes are redrawn
the way the generator placed them, tone by tone and coarse level to fine, and
every (tone, level) is fitted to its target with the generator's own tools:

* the pack's strokes of that tone and level are drawn in their order while the
  level is below target, the one that would carry it past shortened or
  lightened (:func:`tamgen.generator.land_stroke`), the rest dropped;
* a level still below target gets new best-of-K strokes
  (:func:`tamgen.generator.fill_to_target`).

Every stroke still goes into its level and every finer one, and into its tone
and every darker one, so nesting holds; the random choices are seeded from
the pack's seed and the new size, so the result is deterministic.

Two ways to change the size:

* ``scale`` (default): the tile scales, stroke width included (a 256 px pack
  baked at 1024 px has strokes 4x as wide in pixels): the same picture at
  another resolution.
* ``keep-width``: strokes keep their width in pixels, as between the levels of
  one pack: the pack's levels of the new sizes are kept as they are (bit for
  bit), finer levels are added with new strokes, and levels finer than the
  new size are dropped.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable

import numpy as np

from .generator import fill_to_target, land_stroke
from .levels import LevelStack
from .pack import Pack
from .params import Params
from .strokes import Stroke

MODES = ("scale", "keep-width")


def rebake_at_size(pack: Pack, params: Params, strokes: list[Stroke], size: int,
                   mode: str = "scale", stroke_image: np.ndarray | None = None,
                   progress: Callable[[int], None] | None = None) -> Pack:
    """Draw ``pack`` at ``size`` with every level fitted to its tone.

    Parameters
    ----------
    pack : Pack
        The source pack (not modified).
    params : Params
        Its parameters.
    strokes : list of Stroke
        Its strokes in drawing order.
    size : int
        The new finest level in pixels.
    mode : str
        ``scale`` or ``keep-width`` (see the module doc).
    stroke_image : ndarray, optional
        Coverage of the pack's stroke image, for image strokes.
    progress : callable, optional
        Called with 1 after each tone column.

    Returns
    -------
    Pack
        Levels from ``size`` down to the pack's ``min_size`` (or ``size`` alone
        when that is smaller).
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, not {mode!r}")
    own = params.size
    factor = size / own
    new = copy.deepcopy(params)
    new.size = size
    new.min_size = min(params.min_size, size)
    if mode == "scale":
        new.width = params.width * factor
    sizes = new.level_sizes()
    shift = 0 if mode == "scale" else int(round(math.log2(factor)))
    seed = int(pack.manifest.get("seed", 0))
    cells: dict[tuple[int, int], list[Stroke]] = {}
    for stroke in strokes:
        level = stroke.level + shift
        if level < 0:
            continue  # it lived only in levels finer than the new size
        level = min(level, len(sizes) - 1)
        moved = Stroke.from_json(stroke.to_json())
        moved.level = level
        if mode == "scale":
            moved.width = stroke.width * factor
        cells.setdefault((stroke.tone, level), []).append(moved)

    stack = LevelStack.for_params(new, sizes, seed, stroke_image=stroke_image)
    rng = np.random.default_rng([seed, size, MODES.index(mode), 0xBA4E])
    drawn: list[Stroke] = []
    columns: list[list[np.ndarray]] = []
    for tone, target in enumerate(new.resolved_targets()):
        for level in range(len(sizes) - 1, -1, -1):
            tones = [stack.darkness(i) for i in range(len(sizes))]
            for stroke in cells.get((tone, level), []):
                if tones[level] >= target:
                    break
                stroke.id = len(drawn)
                if not land_stroke(stack, stroke, level, tones, target, new.overshoot, drawn):
                    break
            if tones[level] < target:
                fill_to_target(stack, new, rng, tone, level, target, drawn)
        columns.append(stack.snapshot())
        if progress is not None:
            progress(1)

    manifest = copy.deepcopy(pack.manifest)
    for key in ("measured", "files", "sizes"):
        manifest.pop(key, None)
    manifest["params"] = {**manifest.get("params", {}), "size": size,
                          "min_size": new.min_size, "width": new.width}
    manifest["baked_from"] = {"size": own, "mode": mode, "strokes": len(strokes)}
    return Pack(images=columns, manifest=manifest, strokes=[s.to_json() for s in drawn])
