"""Fill a tonal art map: columns light to dark, levels coarse to fine.

Each column starts as a copy of the one before, so every stroke of a lighter
tone stays, in the same place, in every darker tone.  Within a column the
coarsest level is filled first and each stroke is drawn into its level and
every finer one, so every stroke of a coarse level stays in every finer level.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from . import __version__, kernels
from .errors import ParameterError
from .levels import LevelStack
from .pack import STROKE_IMAGE_NAME, Pack
from .params import Params, make_params
from .placement import ScoreFields
from .stroke_image import coverage_png
from .strokes import Stroke, load_stroke_image, tone_gain

# A level that cannot reach its target (e.g. asked for more darkness than the
# strokes can give) stops after this many strokes instead of looping forever.
MAX_STROKES_PER_LEVEL = 200_000

# The version of the generator's output, recorded in every manifest.  Bump it
# with every change that changes the bytes of a pack made from the same seed
# and parameters (tests/test_determinism.py holds the checksum it must match).
# 2: compiled kernels, CPU-independent geometry (tamgen.detmath), uniform paper tooth.
# 3: scores summed coarsest resolution first (so most candidates skip the fine fields).
GENERATOR_VERSION = 3


def generate(preset: str = "pencil", seed: int = 0, params: Params | None = None,
             overrides: dict[str, Any] | None = None,
             progress: Callable[[int], None] | None = None) -> Pack:
    """Generate a pack.

    Parameters
    ----------
    preset : str
        ``pencil``, ``ink`` or ``crosshatch``; the starting parameters.
    seed : int
        Seed of every random choice: the same seed and parameters give a
        byte-identical pack.
    params : Params, optional
        Complete parameters; when given, ``preset`` only names the pack.
    overrides : dict, optional
        Parameter values that replace the preset's (as ``--set`` does).
    progress : callable, optional
        Called with a step count as work completes; ``progress_steps(params)``
        steps in all.

    Returns
    -------
    Pack
        Images, manifest and strokes; write it with :func:`tamgen.write_pack`.
    """
    if params is None:
        params = make_params(preset, overrides)
    else:
        params.validate()
    if not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"seed: {seed!r} must be a whole number >= 0")
    stroke_image = None
    attachments: dict[str, bytes] = {}
    if params.style == "image":
        stroke_image = load_stroke_image(params.stroke_image)
        attachments[STROKE_IMAGE_NAME] = coverage_png(stroke_image)

    images, strokes = _fill(params, seed, stroke_image, progress or (lambda n: None))
    manifest = {
        "format": "tamgen-pack",
        "name": preset,
        "generator": f"tamgen {__version__}",
        "generator_version": GENERATOR_VERSION,
        "preset": preset,
        "seed": seed,
        "params": params.to_json(),
        "targets": params.resolved_targets(),
        "tolerance": 0.02,
    }
    if stroke_image is not None:
        manifest["stroke_image"] = STROKE_IMAGE_NAME
        manifest["params"]["stroke_image"] = STROKE_IMAGE_NAME
    return Pack(images=images, manifest=manifest,
                strokes=[s.to_json() for s in strokes], attachments=attachments)


def _level_steps(params: Params) -> list[int]:
    # A level's work grows with its area (strokes x pixels per stroke), so the
    # bar moves with the work rather than jumping through the small levels.
    sizes = params.level_sizes()
    return [max(1, round(1000 * (s / sizes[0]) ** 2)) for s in sizes]


def progress_steps(params: Params) -> int:
    """How many progress steps :func:`generate` reports."""
    return params.tones * sum(_level_steps(params))


def _fill(params: Params, seed: int, stroke_image: np.ndarray | None,
          progress: Callable[[int], None]) -> tuple[list[list[np.ndarray]], list[Stroke]]:
    rng = np.random.default_rng(seed)
    sizes = params.level_sizes()
    n_levels = len(sizes)
    targets = params.resolved_targets()
    stack = LevelStack.for_params(params, sizes, seed, stroke_image=stroke_image)
    fields = ScoreFields(stack.papers, sizes, [False] * n_levels, params.pyramid_min,
                         params.pyramid_weight)
    strokes: list[Stroke] = []
    columns: list[list[np.ndarray]] = []
    steps = _level_steps(params)
    for tone, target in enumerate(targets):
        for level in range(n_levels - 1, -1, -1):
            done = _fill_level(stack, fields, params, rng, tone, level, target, strokes,
                               _LevelProgress(progress, steps[level]))
            if steps[level] > done:
                progress(steps[level] - done)
        columns.append(stack.snapshot())
    return columns, strokes


class _LevelProgress:
    """Reports a level's share of the bar as its tone approaches the target."""

    def __init__(self, progress: Callable[[int], None], steps: int):
        self.progress, self.steps, self.done = progress, steps, 0
        self.start: float | None = None

    def __call__(self, tone: float, target: float) -> None:
        if self.start is None:
            self.start = tone
            return
        frac = (tone - self.start) / max(target - self.start, 1e-9)
        now = min(self.steps, int(self.steps * min(max(frac, 0.0), 1.0)))
        if now > self.done:
            self.progress(now - self.done)
            self.done = now


def _fill_level(stack: LevelStack, fields: ScoreFields, params: Params,
                rng: np.random.Generator, tone: int, level: int, target: float,
                strokes: list[Stroke], report: _LevelProgress) -> int:
    """Add strokes to ``level`` until it reaches ``target``; returns progress reported."""
    sizes = stack.sizes
    k = params.candidates_for(tone)
    angles = np.array(params.angles_for(tone), dtype=np.float64)
    lmin, lmax = params.length_range
    tones = [stack.darkness(i) for i in range(len(sizes))]
    added = 0
    report(tones[level], target)
    while tones[level] < target and added < MAX_STROKES_PER_LEVEL:
        active = [i <= level and tones[i] < target for i in range(len(sizes))]
        if fields.active != active:
            fields.retarget(stack.papers, active)
        # One draw per stroke: k candidates (x, y, hatch pick, two for the angle's
        # jitter, length), then the chosen stroke's style.
        draws = rng.random(6 * k + len(_STYLE_DRAWS))
        x, y, angle, length, dx, dy = kernels.candidates(
            draws[:6 * k], angles, float(params.angle_jitter), float(lmin), float(lmax))
        best = fields.best(x, y, dx, dy)
        stroke = _styled(params, draws[6 * k:], len(strokes), tone, level, float(x[best]),
                         float(y[best]), float(angle[best]), float(length[best]))
        landed = _land_on_target(stack, stroke, level, tones, target, params.overshoot)
        if landed is None:
            break
        stroke, stamps, gains = landed
        stack.draw_stamps(stamps)
        fields.update(stack.papers, stamps)
        strokes.append(stroke)
        added += 1
        for i in range(level + 1):
            # The gains were measured on these very papers: no need to re-average.
            tones[i] += gains[i]
        report(tones[level], target)
    return report.done


_STYLE_DRAWS = ("darkness", "taper", "slope", "curve", "bend", "bend", "wobble", "cycles",
                "phase")


def _styled(params: Params, draws: np.ndarray, sid: int, tone: int, level: int,
            x: float, y: float, angle: float, length: float) -> Stroke:
    """A stroke at the chosen place with its own style parameters from ``draws``."""
    dmin, dmax = params.darkness_range
    tmin, tmax = params.taper_range
    p = params.pressure
    draws = [float(d) for d in draws]
    return Stroke(
        id=sid, tone=tone, level=level, x=x, y=y, angle=angle, length=length,
        width=float(params.width), style=params.style,
        darkness=dmin + (dmax - dmin) * draws[0],
        taper=tmin + (tmax - tmin) * draws[1],
        pressure=(p * (2 * draws[2] - 1), p * draws[3]),
        bend=params.bend * kernels.normal(draws[4], draws[5]),
        wobble=(params.wobble * (0.5 + 0.5 * draws[6]), 1.0 + 2.0 * draws[7],
                2 * math.pi * draws[8]),
    )


def _land_on_target(stack: LevelStack, stroke: Stroke, level: int, tones: list[float],
                    target: float, overshoot: float
                    ) -> tuple[Stroke, list[tuple[np.ndarray, np.ndarray]], list[float]] | None:
    """Shorten (or lighten) a stroke that would carry a level past its target.

    The stroke goes into ``level`` and every finer one, so none of those may be
    pushed past the target either (levels already past it are beyond help and
    are not counted).  At coarse levels one stroke can add a tenth of the
    tile's tone; without this a level would stop wherever the last stroke
    happened to leave it.  When even the shortest stroke is too much it is
    drawn lighter, as a pencil with less pressure would.

    Returns the stroke with its stamps at levels ``0 .. level`` (ready to
    draw) and the tone it adds to each, or ``None`` when leaving the level as
    it is lands closer to target.
    """
    limit = target + overshoot
    watched = [i for i in range(level + 1) if tones[i] <= limit]

    def trial(candidate: Stroke):
        stamps = [stack.stamp(candidate, i) for i in range(level + 1)]
        gains = [tone_gain(stack.papers[i], *stamps[i]) for i in range(level + 1)]
        excess = max((tones[i] + gains[i] - limit for i in watched), default=-1.0)
        return stamps, gains, excess

    stamps, gains, excess = trial(stroke)
    if excess <= 0:
        return stroke, stamps, gains
    shortest = min(stroke.length, max(stroke.width, 1.0) / stack.sizes[level])
    lo, hi = shortest, stroke.length
    best = stroke.with_length(lo)
    stamps, gains, excess = trial(best)
    if excess > 0:
        lighter = Stroke.from_json(best.to_json())
        scale = min((target - tones[i]) / gains[i] for i in watched if gains[i] > 0)
        lighter.darkness = best.darkness * min(1.0, max(0.05, scale))
        stamps, gains, excess = trial(lighter)
        if abs(tones[level] + gains[level] - target) < target - tones[level]:
            return lighter, stamps, gains
        return None
    best_stamps, best_gains = stamps, gains
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        candidate = stroke.with_length(mid)
        stamps, gains, excess = trial(candidate)
        if excess <= 0:
            lo, best, best_stamps, best_gains = mid, candidate, stamps, gains
        else:
            hi = mid
    return best, best_stamps, best_gains


# -- the same placement for re-baking at another size (tamgen.resize) --------------

def land_stroke(stack: LevelStack, stroke: Stroke, level: int, tones: list[float],
                target: float, overshoot: float, strokes: list[Stroke]) -> bool:
    """Draw ``stroke`` into ``level`` and every finer one as generation would land it.

    Shortened or lightened so that no level goes past ``target`` (see
    :func:`_land_on_target`); ``tones`` is brought up to date and the stroke
    drawn is appended to ``strokes``.  Returns False, drawing nothing, when
    leaving the level as it is lands closer to target.
    """
    landed = _land_on_target(stack, stroke, level, tones, target, overshoot)
    if landed is None:
        return False
    stroke, stamps, gains = landed
    stack.draw_stamps(stamps)
    strokes.append(stroke)
    for i in range(level + 1):
        tones[i] += gains[i]
    return True


def fill_to_target(stack: LevelStack, params: Params, rng: np.random.Generator, tone: int,
                   level: int, target: float, strokes: list[Stroke]) -> None:
    """Add best-of-K strokes to ``level`` until it reaches ``target``, as :func:`generate` does.

    New strokes get ids from ``len(strokes)`` on and are appended to ``strokes``.
    """
    fields = ScoreFields(stack.papers, stack.sizes, [False] * len(stack.sizes),
                         params.pyramid_min, params.pyramid_weight)
    _fill_level(stack, fields, params, rng, tone, level, target, strokes,
                _LevelProgress(lambda n: None, 1))
