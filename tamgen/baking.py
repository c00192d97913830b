"""Re-render a pack from its ``strokes.json``.

At the pack's own size this repeats the generator's drawing exactly and so
reproduces every image bit for bit.  At another size the strokes are redrawn
and every level re-fitted to its tone (:mod:`tamgen.resize`), with levels down
to the pack's minimum size.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .errors import PackError, ParameterError
from .levels import LevelStack, to_uint8
from .pack import STROKE_IMAGE_NAME, Pack, load_pack
from .params import Params, params_from_json, size_problem
from .strokes import STYLES, Stroke, load_stroke_image


def pack_params(pack: Pack) -> Params:
    """The generator parameters recorded in a pack's manifest."""
    data = pack.manifest.get("params")
    if not isinstance(data, dict) or pack.strokes is None:
        # Name what is missing: a pack that lost its manifest still has its strokes.
        missing = [name for name, absent in (
            ("manifest.json (with the generator's parameters)",
             pack.manifest.get("hand_made") or "params" not in pack.manifest),
            ("strokes.json", pack.strokes is None)) if absent]
        raise PackError(f"pack {pack.name} has no {' and no '.join(missing)}; only a pack made "
                        "by `tamgen generate`, with both files, can be re-baked: regenerate it "
                        "or copy the missing file back")
    try:
        return params_from_json(copy.deepcopy(data))
    except ParameterError as exc:
        raise PackError(f"pack {pack.name} has unusable parameters ({exc}); "
                        "regenerate it") from None


def load_strokes(pack: Pack, n_tones: int, n_levels: int, sizes: list[int] | None = None,
                 width_scale: float = 1.0) -> list[Stroke]:
    """The pack's strokes in drawing order, checked.

    Parameters
    ----------
    pack : Pack
        A pack with a ``strokes.json``.
    n_tones, n_levels : int
        The tones and levels the strokes must fit.
    sizes : list of int, optional
        Edge of every level they will be drawn into, finest first (the pack's
        own by default), and ``width_scale`` the factor on their width there:
        the drawing work this takes is checked against the limit
        (:mod:`tamgen.work`) before anything is drawn.
    width_scale : float
        See ``sizes``.

    Raises
    ------
    PackError
        A stroke that is malformed, cannot be drawn or does not fit the pack.
    WorkLimitError
        Drawing them would take more work than the limit allows.
    """
    from .work import check_work, stroke_work

    try:
        strokes = [Stroke.from_json(s) for s in pack.strokes or []]
    except (TypeError, KeyError, ValueError) as exc:
        raise PackError(f"pack {pack.name}: strokes.json has a malformed stroke ({exc}); "
                        "regenerate the pack") from None
    size = pack.sizes[0] if pack.images else 0
    for s in strokes:
        why = stroke_problem(s, size)
        if why is not None:
            raise PackError(f"pack {pack.name}: strokes.json has a stroke that cannot be "
                            f"drawn ({why}); regenerate the pack")
    strokes.sort(key=lambda s: s.id)
    last_tone = 0
    for s in strokes:
        if not (0 <= s.tone < n_tones and 0 <= s.level < n_levels) or s.tone < last_tone:
            raise PackError(f"pack {pack.name}: stroke {s.id} (tone {s.tone}, level {s.level}) "
                            "does not fit the pack; regenerate it")
        last_tone = s.tone
    if sizes is None:
        sizes = pack.sizes[:n_levels]
    check_work(f"redrawing the {len(strokes)} strokes of pack {pack.name} at "
               f"{max(sizes, default=0)} px", stroke_work(strokes, sizes, width_scale),
               "regenerate the pack with `tamgen generate`")
    return strokes


def stroke_problem(stroke: Stroke, size: int) -> str | None:
    """What makes a stroke read from a file undrawable at a ``size`` px tile, or None.

    Every number is finite and in the range generation gives it, so a crafted
    strokes.json cannot make one stroke cover gigapixels or loop forever.
    """
    def number(v: object) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    def whole(v: object) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    sid = stroke.id if whole(stroke.id) else "?"
    if not (whole(stroke.id) and whole(stroke.tone) and whole(stroke.level)):
        return f"stroke {sid}: id, tone and level must be whole numbers"
    if stroke.style not in STYLES:
        return f"stroke {sid}: unknown style {str(stroke.style)[:20]!r}"
    scalars = {"x": (-1.0, 2.0), "y": (-1.0, 2.0), "angle": (-1e6, 1e6), "length": (0.0, 2.0),
               "width": (0.0, max(1.0, float(size))), "darkness": (0.0, 1.0),
               "taper": (0.0, 1.0), "bend": (-10.0, 10.0)}
    for name, (lo, hi) in scalars.items():
        value = getattr(stroke, name)
        if not number(value) or not lo <= value <= hi:
            return f"stroke {sid}: {name} {str(value)[:20]} is not a number from {lo:g} to {hi:g}"
    if (len(stroke.pressure) != 2 or len(stroke.wobble) != 3
            or not all(number(v) and abs(v) <= 1e3 for v in (*stroke.pressure, *stroke.wobble))):
        return f"stroke {sid}: pressure and wobble must be 2 and 3 numbers"
    return None


def bake(pack: Pack | str | Path, size: int | None = None,
         progress: Callable[[int], None] | None = None, mode: str = "scale") -> Pack:
    """Re-render ``pack`` from its strokes.

    Parameters
    ----------
    pack : Pack or path-like
        A pack made by ``tamgen generate``.
    size : int, optional
        Edge of the finest level; defaults to the pack's own.  At another
        size every level keeps its tone (within the generator's tolerance)
        and the levels run down to the pack's ``min_size``.
    progress : callable, optional
        Called with 1 after each tone column.
    mode : str
        At another size: ``scale`` (the tile scales, stroke width included:
        the same picture at another resolution) or ``keep-width`` (strokes keep
        their width in pixels: the pack's levels of the new sizes are kept,
        finer ones added with new strokes).

    Returns
    -------
    Pack
        A new pack; the input is not modified.
    """
    from .resize import MODES

    # The arguments first: a mistyped size needs no pack read.
    if size is not None:
        if (isinstance(size, (int, float, np.integer, np.floating)) and not isinstance(size, bool)
                and float(size).is_integer()):
            size = int(size)  # 512.0 or numpy's 512 is 512
        why = size_problem(size)
        if why is not None:
            raise ParameterError(f"size: {why}")
    if mode not in MODES:
        raise ParameterError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    if not isinstance(pack, Pack):
        pack = load_pack(pack)
    params = pack_params(pack)
    own = params.size
    size = own if size is None else size
    image = _stroke_image(pack, params)
    n_tones = int(pack.manifest.get("tones", pack.n_tones))
    if size == own:
        sizes, width_scale = params.level_sizes(), 1.0
    else:
        # rebake_at_size draws the strokes at the new size, wider in scale mode.
        sizes = params.level_sizes(size)
        width_scale = size / own if mode == "scale" else 1.0
    strokes = load_strokes(pack, n_tones, len(params.level_sizes()), sizes, width_scale)
    if size != own:
        from .resize import rebake_at_size

        baked = rebake_at_size(pack, params, strokes, size, mode=mode, stroke_image=image,
                               progress=progress)
    else:
        baked = _replay(pack, params, strokes, n_tones, image, progress)
    # The stroke image goes under tamgen's own name, whatever the source pack held.
    baked.attachments = ({} if image is None
                         else {STROKE_IMAGE_NAME: pack.attachments[STROKE_IMAGE_NAME]})
    # The images are now drawn by this tamgen's generator.
    from .generator import GENERATOR_VERSION
    baked.manifest["generator_version"] = GENERATOR_VERSION
    return baked


def _stroke_image(pack: Pack, params: Params) -> np.ndarray | None:
    """The user's stroke image an image-style pack carries (read by :func:`load_pack`)."""
    if params.style != "image":
        return None
    return pack_stroke_image(pack)


def pack_stroke_image(pack: Pack) -> np.ndarray:
    """Coverage of the stroke image ``pack`` carries, as the generator drew with it.

    Raises PackError when the pack carries none.
    """
    data = pack.attachments.get(STROKE_IMAGE_NAME)
    if data is None:
        raise PackError(f"pack {pack.name} was drawn with a stroke image that it does "
                        f"not carry ({STROKE_IMAGE_NAME}); regenerate it")
    return load_stroke_image(f"{STROKE_IMAGE_NAME} of pack {pack.name}", data=data)


def replay_columns(pack: Pack) -> list[list[np.ndarray]]:
    """The pack's images redrawn from its strokes at its own size (what :func:`bake`
    draws, without building a pack): bit for bit the generator's."""
    params = pack_params(pack)
    image = _stroke_image(pack, params)
    n_tones = int(pack.manifest.get("tones", pack.n_tones))
    strokes = load_strokes(pack, n_tones, len(params.level_sizes()), params.level_sizes())
    return _draw_columns(pack, params, strokes, n_tones, image, None)


def _draw_columns(pack: Pack, params: Params, strokes: list[Stroke], n_tones: int,
                  image: np.ndarray | None,
                  progress: Callable[[int], None] | None) -> list[list[np.ndarray]]:
    seed = int(pack.manifest.get("seed", 0))
    stack = LevelStack.for_params(params, params.level_sizes(), seed, stroke_image=image)
    n_levels = len(stack.sizes)
    columns: list[list[np.ndarray]] = [[None] * n_levels for _ in range(n_tones)]

    def draw(levels: range, report: Callable[[int], None] | None) -> None:
        i = 0
        for tone in range(n_tones):
            while i < len(strokes) and strokes[i].tone == tone:
                stack.draw(strokes[i], levels)
                i += 1
            for m in levels:
                columns[tone][m] = to_uint8(stack.papers[m])
            if report is not None:
                report(1)

    # Every level is drawn on its own, stroke by stroke in id order as generation drew
    # it, so levels can be drawn at once: the finest (most of the work) on one thread,
    # the rest on another (the kernels release the GIL).
    groups = [range(0, 1), range(1, n_levels)] if n_levels > 1 else [range(0, 1)]
    with ThreadPoolExecutor(max_workers=len(groups)) as pool:
        jobs = [pool.submit(draw, levels, progress if k == 0 else None)
                for k, levels in enumerate(groups)]
        for job in jobs:
            job.result()
    return columns


def _replay(pack: Pack, params: Params, strokes: list[Stroke], n_tones: int,
            image: np.ndarray | None, progress: Callable[[int], None] | None) -> Pack:
    """The pack redrawn at its own size, stroke by stroke: bit for bit the same."""
    columns = _draw_columns(pack, params, strokes, n_tones, image, progress)
    manifest = copy.deepcopy(pack.manifest)
    for key in ("measured", "files", "sizes"):
        manifest.pop(key, None)
    return Pack(images=columns, manifest=manifest, strokes=copy.deepcopy(pack.strokes))
