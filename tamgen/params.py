"""Generator parameters, presets (data files) and ``--set KEY=VALUE`` overrides."""

from __future__ import annotations

import difflib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field, fields
from importlib import resources
from typing import Any

import numpy as np

from .errors import ParameterError
from .strokes import STYLES

MIN_WIDTH, MAX_WIDTH = 0.1, 32.0  # stroke width in px (BOUNDS["width"])


def _default_hatching() -> list[dict[str, Any]]:
    return [{"from_tone": 0, "angles": [40.0]},
            {"from_tone": 3, "angles": [130.0]},
            {"from_tone": 5, "angles": [40.0, 130.0, 85.0]}]


@dataclass
class Params:
    """Everything that decides a pack, besides the seed.

    Attributes
    ----------
    style : str
        Stroke style: ``pencil``, ``ink`` or ``image`` (a user's stroke image).
    tones : int
        Number of tone columns.
    targets : list of float or None
        Darkness of every tone, increasing, in (0, 1); ``None`` spaces ``tones``
        targets evenly over ``tone_range``.
    tone_range : list of float
        Lightest and darkest target when ``targets`` is not given.
    size : int
        Edge of the finest level in pixels (power of two, 32 to 2048).
    min_size : int
        Edge of the coarsest level (power of two); every level in between is real.
    candidates : int
        Random candidates drawn for every stroke placed (best of K).
    candidates_dark : int or None
        Candidates for the darkest tone; tones in between taper linearly.
    length_range : list of float
        Stroke length as a fraction of the tile edge.
    width : float
        Stroke width in pixels, the same at every level.
    angle_jitter : float
        Standard deviation of the stroke direction around its hatch angle, degrees.
    hatching : list of dict
        Cross-hatching schedule: from tone ``from_tone`` on, new strokes take one
        of ``angles`` (degrees).
    darkness_range : list of float
        Peak coverage of a stroke is drawn from this range.
    taper_range : list of float
        Fraction of the half-length over which ends narrow.
    pressure : float
        How much pressure varies along a stroke (0 = constant).
    bend : float
        Standard deviation of a stroke's arc, as a fraction of its length.
    wobble : float
        Amplitude in pixels of a small sideways wave.
    grain : float
        How much the paper's tooth shows through pencil strokes.
    pyramid_weight : float
        Weight of each coarser image-pyramid term relative to the one above;
        higher values push strokes apart more strongly.
    pyramid_min : int
        Coarsest image-pyramid resolution used in scoring.
    overshoot : float
        How far past its target a level may land before the last stroke is shortened.
    stroke_image : str or None
        Path of a user's stroke image (``style = image``).
    """

    style: str = "pencil"
    tones: int = 6
    targets: list[float] | None = None
    tone_range: list[float] = field(default_factory=lambda: [0.1, 0.8])
    size: int = 256
    min_size: int = 8
    candidates: int = 128
    candidates_dark: int | None = None
    length_range: list[float] = field(default_factory=lambda: [0.3, 1.0])
    width: float = 1.6
    angle_jitter: float = 4.0
    hatching: list[dict[str, Any]] = field(default_factory=_default_hatching)
    darkness_range: list[float] = field(default_factory=lambda: [0.7, 0.95])
    taper_range: list[float] = field(default_factory=lambda: [0.15, 0.3])
    pressure: float = 0.25
    bend: float = 0.012
    wobble: float = 0.25
    grain: float = 0.35
    pyramid_weight: float = 2.0
    pyramid_min: int = 4
    overshoot: float = 0.004
    stroke_image: str | None = None

    # -- derived ----------------------------------------------------------
    def resolved_targets(self) -> list[float]:
        """The darkness target of every tone."""
        if self.targets is not None:
            return [float(v) for v in self.targets]
        lo, hi = self.tone_range
        if self.tones == 1:
            return [float(hi)]
        return [round(float(v), 6) for v in np.linspace(lo, hi, self.tones)]

    def level_sizes(self, size: int | None = None) -> list[int]:
        """Edge of every level, finest first."""
        size = self.size if size is None else size
        n = int(round(np.log2(self.size // self.min_size))) + 1
        return [size >> m for m in range(n)]

    def candidates_for(self, tone: int) -> int:
        if self.candidates_dark is None or self.tones == 1:
            return self.candidates
        frac = tone / (self.tones - 1)
        return max(1, int(round(self.candidates + frac * (self.candidates_dark - self.candidates))))

    def angles_for(self, tone: int) -> list[float]:
        angles = [0.0]
        for step in sorted(self.hatching, key=lambda h: h["from_tone"]):
            if tone >= step["from_tone"]:
                angles = [float(a) for a in step["angles"]]
        return angles

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    # -- checking ---------------------------------------------------------
    def validate(self, loaded: bool = False) -> Params:
        """Check every field; raise ParameterError naming the field and the fix.

        Every number is bounded, not only its sign: a crafted ``--set`` or pack
        must not make the generator allocate gigabytes or place strokes that add
        no ink for minutes.  ``loaded`` checks the parameters a pack records,
        whose width :func:`tamgen.bake` may have scaled with the tile.
        """
        def bad(name: str, why: str) -> None:
            raise ParameterError(f"{name}: {why}")

        _coerce(self)
        if self.style not in STYLES:
            bad("style", f"unknown style {self.style!r}; choose one of {', '.join(STYLES)}")
        if self.style == "image" and not self.stroke_image:
            bad("style", "the image style needs a stroke image: set stroke_image to its path "
                "(--stroke PATH on the command line)")
        why = size_problem(self.size)
        if why is not None:
            bad("size", why)
        if not _is_pow2(self.min_size) or not 1 <= self.min_size <= self.size:
            bad("min_size", f"{_shown(self.min_size)} must be a power of two from 1 to the size "
                f"({self.size}); try 8")
        if self.targets is not None:
            t = self.targets
            if (not isinstance(t, list) or not 1 <= len(t) <= MAX_TONES
                    or not all(_is_number(v) for v in t)):
                bad("targets", f"give 1 to {MAX_TONES} increasing darknesses, e.g. 0.1,0.3,0.5")
            if any(not 0.0 < v < 1.0 for v in t):
                bad("targets", "every target must be a darkness strictly between 0 and 1")
            if any(b <= a for a, b in itertools.pairwise(t)):
                bad("targets", "targets must increase from light to dark, e.g. 0.1,0.3,0.5")
            self.tones = len(t)
        if not 1 <= self.tones <= MAX_TONES:
            bad("tones", f"{self.tones} is out of range; use 1 to {MAX_TONES} tones")
        lo, hi = _pair(self.tone_range, "tone_range")
        if not 0.0 < lo <= hi < 1.0:
            bad("tone_range", "give two darknesses 0 < light <= dark < 1")
        for name in ("candidates", "candidates_dark"):
            value = getattr(self, name)
            if value is not None and not 1 <= value <= MAX_CANDIDATES:
                bad(name, f"{_shown(value)} is out of range; use 1 to {MAX_CANDIDATES} "
                    "candidates per stroke (100 or more looks best)")
        lmin, lmax = _pair(self.length_range, "length_range")
        if not MIN_LENGTH <= lmin <= lmax <= 1.0:
            bad("length_range", f"give two tile fractions {MIN_LENGTH} <= shortest <= longest "
                "<= 1, e.g. [0.3, 1.0]")
        if loaded:
            if not 0.0 < self.width <= self.size:
                bad("width", f"{_shown(self.width)} px is not a width from 0 to the tile "
                    f"({self.size} px)")
        elif not 0.1 <= self.width <= 32:
            bad("width", f"{_shown(self.width)} px is out of range; use 0.1 to 32 px")
        dmin, dmax = _pair(self.darkness_range, "darkness_range")
        if not 0.0 < dmin <= dmax <= 1.0:
            bad("darkness_range", "give two coverages 0 < min <= max <= 1")
        tmin, tmax = _pair(self.taper_range, "taper_range")
        if not 0.0 < tmin <= tmax <= 1.0:
            bad("taper_range", "give two fractions 0 < min <= max <= 1")
        _check_hatching(self.hatching, bad)
        for name, top, unit in _BOUNDED:
            value = getattr(self, name)
            if not 0.0 <= value <= top:  # NaN fails too
                bad(name, f"{_shown(value)} is out of range; use 0 to {top:g}{unit}")
        if not _is_pow2(self.pyramid_min) or self.pyramid_min > self.size:
            bad("pyramid_min", f"{_shown(self.pyramid_min)} must be a power of two from 1 to "
                f"the size ({self.size})")
        self._check_work(bad)
        return self

    def _check_work(self, bad) -> None:
        """Refuse parameters whose strokes add so little ink that a level would never fill.

        A stroke covers about (mean length x tile) x width pixels at its mean
        darkness; the darkest target over that is how many strokes the finest
        level needs, overlap aside.  ``length_range = [1e-300, 1e-300]`` needed
        600,000 strokes that added nothing (85 s) before the generator gave up.
        """
        lmin, lmax = self.length_range
        dmin, dmax = self.darkness_range
        ink = 0.5 * (lmin + lmax) * self.size * self.width * 0.5 * (dmin + dmax)
        darkest = max(self.resolved_targets())
        needed = darkest * self.size * self.size / max(ink, 1e-300)
        if needed > MAX_STROKES_ESTIMATE:
            bad("length_range", f"strokes this short, thin or light ({lmin:g}-{lmax:g} of the "
                f"tile, {self.width:g} px, darkness {dmin:g}-{dmax:g}) would need about "
                f"{needed:.3g} strokes to fill a {self.size} px level, more than "
                f"{MAX_STROKES_ESTIMATE}; make them longer, wider or darker")


# Bounds of the numbers a pack is made from (see Params.validate).
MIN_SIZE, MAX_SIZE = 32, 2048
MAX_TONES = 64
MAX_CANDIDATES = 10_000
MIN_LENGTH = 0.002
# A level needing more strokes than this (by Params._check_work's estimate)
# could not be filled; generator.MAX_STROKES_PER_LEVEL is the hard stop.
MAX_STROKES_ESTIMATE = 200_000
# (field, largest value, unit for the message); all of them are >= 0.
_BOUNDED = (("pressure", 1.0, ""), ("grain", 1.0, ""), ("bend", 1.0, " of a stroke's length"),
            ("wobble", 32.0, " px"), ("angle_jitter", 90.0, " degrees"),
            ("overshoot", 0.5, ""), ("pyramid_weight", 100.0, ""))
_MAX_HATCHING_STEPS = 64
_MAX_ANGLES = 16


def size_problem(size: Any) -> str | None:
    """What is wrong with ``size`` as the finest level's edge, or None when it is fine.

    Shared by generation and :func:`tamgen.bake`, so that both say "not a power of
    two" only of a number that is not one (4096 is one, but out of range).
    """
    if not _is_pow2(size):
        return (f"{_shown(size)} is not a power of two; use a power of two from {MIN_SIZE} to "
                f"{MAX_SIZE} (try 256)")
    if not MIN_SIZE <= size <= MAX_SIZE:
        return (f"{size} is out of range; use a power of two from {MIN_SIZE} to {MAX_SIZE} "
                "(try 256)")
    return None


def _is_number(value: Any) -> bool:
    """A finite int or float (not a bool)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _shown(value: Any) -> str:
    """A value for a message, cut short: a crafted one may be megabytes long."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _check_hatching(hatching: Any, bad) -> None:
    example = ('give a list like [{"from_tone": 0, "angles": [40]}, '
               '{"from_tone": 3, "angles": [130]}]')
    if (not isinstance(hatching, list) or not 1 <= len(hatching) <= _MAX_HATCHING_STEPS
            or not all(isinstance(h, dict) for h in hatching)):
        bad("hatching", example)
    for step in hatching:
        tone, angles = step.get("from_tone"), step.get("angles")
        if not (isinstance(tone, int) and not isinstance(tone, bool) and 0 <= tone < MAX_TONES
                and isinstance(angles, list) and 1 <= len(angles) <= _MAX_ANGLES
                and all(_is_number(a) and abs(a) <= 3600 for a in angles)):
            bad("hatching", f"{_shown(step)}: every step needs a from_tone from 0 to "
                f"{MAX_TONES - 1} and 1 to {_MAX_ANGLES} angles in degrees; " + example)


# The ranges validate() checks, as data: a user interface shows them as its controls
# limits (tamgen author) while the messages stay validate()'s own.  (low, high), None
# unbounded; a pair field's bounds hold for both its values; sizes and pyramid_min must
# also be powers of two (pyramid_min no larger than the size), tone_range, targets,
# darkness_range and taper_range exclude 0 (and tone_range and targets 1).
BOUNDS: dict[str, tuple[Any, Any]] = {
    "tones": (1, MAX_TONES), "size": (MIN_SIZE, MAX_SIZE), "min_size": (1, MAX_SIZE),
    "candidates": (1, MAX_CANDIDATES), "candidates_dark": (1, MAX_CANDIDATES),
    "width": (MIN_WIDTH, MAX_WIDTH), "pyramid_min": (1, None),
    **{name: (0.0, top) for name, top, _ in _BOUNDED},
    "targets": (0.0, 1.0), "tone_range": (0.0, 1.0), "length_range": (MIN_LENGTH, 1.0),
    "darkness_range": (0.0, 1.0), "taper_range": (0.0, 1.0),
}


def _is_pow2(n: Any) -> bool:
    return isinstance(n, int) and not isinstance(n, bool) and n > 0 and n & (n - 1) == 0


def _pair(value: Any, name: str) -> tuple[float, float]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(_is_number(v) for v in value)):
        raise ParameterError(f"{name}: give two numbers, e.g. [0.3, 1.0]")
    return float(value[0]), float(value[1])


PRESETS = ("pencil", "ink", "crosshatch")


def load_preset(name: str) -> dict[str, Any]:
    """The parameters stored in the preset file ``name``."""
    if name not in PRESETS:
        raise ParameterError(f"preset: unknown preset {name!r}; choose one of "
                             + ", ".join(PRESETS))
    text = (resources.files("tamgen.presets") / f"{name}.json").read_text(encoding="utf-8")
    return json.loads(text)


FIELD_NAMES = tuple(f.name for f in fields(Params))


def params_from_json(data: Any) -> Params:
    """The parameters a pack's manifest records, checked as generation checks them.

    The width may differ from the generator's range: :func:`tamgen.bake` scales
    it with the tile.  Raises ParameterError naming the field at fault.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{_shown(data)} is not a table of generator parameters")
    for key in data:
        if key not in FIELD_NAMES:
            raise ParameterError(f"unknown parameter {_shown(key)}")
    params = Params(**data)
    return params.validate(loaded=True)


def make_params(preset: str = "pencil", overrides: dict[str, Any] | None = None) -> Params:
    """Parameters of ``preset`` with ``overrides`` applied, checked."""
    data = load_preset(preset)["params"]
    for key, value in (overrides or {}).items():
        key = key.replace("-", "_")
        if key not in FIELD_NAMES:
            near = difflib.get_close_matches(key, FIELD_NAMES, n=1)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise ParameterError(f"unknown parameter {key!r}; {hint}known: "
                                 + ", ".join(FIELD_NAMES))
        data[key] = value
    params = Params(**data)
    _coerce(params)
    given = {key.replace("-", "_") for key in (overrides or {})}
    if params.style == "image" and params.stroke_image and "width" not in given:
        params.validate()
        params.width = width_from_stroke_image(params.stroke_image, params.length_range,
                                               params.size)
    return params.validate()


def width_from_stroke_image(path: str, length_range: list[float], size: int) -> float:
    """Stroke width in px that keeps a stroke image's aspect ratio.

    The image (cropped to its ink, running left to right) is stretched to each
    stroke's length while the width is the same for every stroke, so the width
    is the image's height / width times the mean stroke length at the finest
    level: a 600 x 30 px pen stroke at 256 px with lengths 0.3-1.0 of the tile
    is 0.05 * 0.65 * 256 = 8.3 px wide.  Clamped to the valid 0.1-32 px.

    Parameters
    ----------
    path : str
        The stroke image.
    length_range : list of float
        Shortest and longest stroke, as fractions of the tile.
    size : int
        The finest level in px.
    """
    from .strokes import load_stroke_image

    width = stroke_image_width(load_stroke_image(path), length_range, size)
    return float(min(MAX_WIDTH, max(MIN_WIDTH, round(width, 3))))


def stroke_image_width(cover: np.ndarray, length_range: list[float], size: int) -> float:
    """The width (px, unclamped) that keeps the cleaned stroke image's aspect ratio."""
    rows, cols = cover.shape
    return rows / cols * 0.5 * (length_range[0] + length_range[1]) * size


def _coerce(params: Params) -> None:
    """Accept 256.0 for an int field and 1 for a float field, nothing looser."""
    for f in fields(Params):
        value = getattr(params, f.name)
        if f.type in ("int", "int | None") and isinstance(value, float) and value.is_integer():
            setattr(params, f.name, int(value))
        elif f.type == "float" and isinstance(value, int) and not isinstance(value, bool):
            setattr(params, f.name, float(value))
        value = getattr(params, f.name)
        kind = f.type.split(" |")[0]
        ok = {"int": lambda v: isinstance(v, int) and not isinstance(v, bool),
              "float": lambda v: isinstance(v, float),
              "str": lambda v: isinstance(v, str)}.get(kind)
        if ok is not None and not (ok(value) or (value is None and "None" in f.type)):
            raise ParameterError(f"{f.name}: {value!r} is not a valid {kind}")


def parse_set(items: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """``["width=2", "hatching=[...]"]`` to a dict; values are JSON, else strings."""
    from .documents import MAX_DEPTH, depth

    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set {_shown(item)}: write KEY=VALUE, e.g. --set width=2.0")
        try:
            value = json.loads(raw)
            too_deep = depth(value) > MAX_DEPTH
        except json.JSONDecodeError:
            value, too_deep = raw, False
        except RecursionError:  # nested past the parser's own limit
            too_deep = True
        if too_deep:
            raise ParameterError(f"--set {_shown(key.strip())}: the value nests lists or tables "
                                 f"more than {MAX_DEPTH} deep; no parameter takes that")
        out[key.strip()] = value
    return out
