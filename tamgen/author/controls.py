"""The author page's controls: every generator parameter, as the command line takes it.

The page sends its controls as plain values (``{"preset": "pencil", "seed": 3,
"values": {"width": 2.2, ...}}``).  The fields that differ from the preset's
become the overrides :func:`tamgen.params.make_params` checks, with the
generator's own rules and messages (:meth:`Request.params`), and the
``tamgen generate`` command line (and ``tamgen batch`` entry) that names the
same overrides, each as generate's option or ``--set KEY=JSON``
(:meth:`Request.args`): that command line makes the same pack byte for byte
(tests/test_author.py runs it).
"""

from __future__ import annotations

import json
import math
import re
import shlex
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError, TamgenError
from ..params import BOUNDS, FIELD_NAMES, PRESETS, Params, load_preset, make_params

# The README's groups ("Generator parameters"), in its order.  Each control:
# (field, label, kind, slider step).  kind: int, float, pair, pow2, choice, hatching, targets.
GROUPS: list[tuple[str, list[tuple[str, str, str, float | None]]]] = [
    ("Tones", [
        ("tones", "tones", "int", 1),
        ("targets", "targets (darkness, light to dark)", "targets", None),
        ("tone_range", "tone range", "pair", 0.01),
    ]),
    ("Strokes", [
        ("style", "style", "choice", None),
        ("length_range", "length (tile fraction)", "pair", 0.01),
        ("width", "width (px)", "float", 0.1),
        ("angle_jitter", "angle jitter (°)", "float", 0.5),
        ("darkness_range", "darkness", "pair", 0.01),
        ("pressure", "pressure", "float", 0.01),
        ("grain", "grain", "float", 0.01),
        ("taper_range", "taper", "pair", 0.01),
        ("bend", "bend", "float", 0.001),
        ("wobble", "wobble (px)", "float", 0.05),
    ]),
    ("Hatching", [
        ("hatching", "hatching schedule", "hatching", None),
    ]),
    ("Candidates", [
        ("candidates", "K candidates", "int", 1),
        ("candidates_dark", "K in the darkest tone (blank: the same)", "int", 1),
    ]),
    ("Sizes", [
        ("size", "size (px)", "pow2", None),
        ("min_size", "coarsest level (px)", "pow2", None),
    ]),
    ("Scoring", [
        ("pyramid_weight", "pyramid weight", "float", 0.1),
        ("pyramid_min", "pyramid coarsest (px)", "pow2", None),
        ("overshoot", "overshoot", "float", 0.001),
    ]),
]
# Sliders need an end; where validate() sets none, this is where the slider stops
# (the number box beside it takes any value the generator accepts).
SLIDER_TOPS = {"candidates": 512, "candidates_dark": 512, "angle_jitter": 30.0, "bend": 0.1,
               "wobble": 3.0, "pyramid_weight": 8.0, "overshoot": 0.05, "width": 8.0}
# Options generate has of its own; every other field goes through --set.
FLAGS = {"tones": "--tones", "targets": "--targets", "size": "--size",
         "min_size": "--min-size", "candidates": "--candidates"}
# Fields the page never sends: the stroke image is an upload, not a path.
NOT_CONTROLS = ("stroke_image",)
PREVIEW_SIZES = (128, 256, 512)
_NAME_RE = re.compile(r"^[\w][\w.+=,@-]{0,99}$")


def schema() -> dict[str, Any]:
    """What the page builds its controls from: groups, limits, every preset's values."""
    from ..strokes import STYLES

    presets = {name: {"description": load_preset(name).get("description", ""),
                      "values": Params(**load_preset(name)["params"]).to_json()}
               for name in PRESETS}
    groups = []
    for title, controls in GROUPS:
        items = []
        for name, label, kind, step in controls:
            lo, hi = BOUNDS.get(name, (None, None))
            item = {"name": name, "label": label, "kind": kind, "step": step,
                    "min": lo, "max": hi, "slider_max": SLIDER_TOPS.get(name, hi)}
            if name == "style":
                item["choices"] = [s for s in STYLES if s != "image"]
            if kind == "pow2":
                low = lo if name != "pyramid_min" else 1
                top = 2048 if name != "pyramid_min" else 256
                item["choices"] = [1 << k for k in range(12) if low <= 1 << k <= top]
            items.append(item)
        groups.append({"title": title, "controls": items})
    assert {c["name"] for g in groups for c in g["controls"]} | set(NOT_CONTROLS) == \
        set(FIELD_NAMES)
    return {"presets": presets, "groups": groups, "preview_sizes": list(PREVIEW_SIZES)}


def _same(a: Any, b: Any) -> bool:
    """Equal as JSON numbers are (6 and 6.0 alike)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _json(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"))


@dataclass
class Request:
    """One generation the page asks for, checked.

    Attributes
    ----------
    preset, seed : str, int
    changed : dict
        The fields that differ from the preset's values (what the command line names).
    stroke_name : str or None
        The uploaded stroke image's file name, as the user's command line names it.
    stroke_path : str or None
        Where the server keeps that upload (never a path the page sent).
    """

    preset: str
    seed: int
    changed: dict[str, Any]
    stroke_name: str | None = None
    stroke_path: str | None = None

    def at_size(self, size: int | None) -> dict[str, Any]:
        """The changed fields, with the size replaced by ``size`` (a preview) when given;
        the coarsest level stays as given unless it would be larger."""
        changed = dict(self.changed)
        if size is not None:
            changed["size"] = size
            given = changed.get("min_size", load_preset(self.preset)["params"].get("min_size"))
            if isinstance(given, int) and given > size:
                changed["min_size"] = size
        return changed

    def params(self, size: int | None = None) -> Params:
        """The checked parameters (at ``size``, a preview, when given), as generate makes them.

        Raises
        ------
        ParameterError
            The generator's own message for a value it refuses.
        """
        overrides = self.at_size(size)
        if self.stroke_path is not None:
            from ..strokes import load_stroke_image

            try:  # as generate checks --stroke
                load_stroke_image(self.stroke_path)
            except TamgenError as exc:
                raise ParameterError(f"--stroke: {exc}") from None
            overrides["style"] = "image"
            overrides["stroke_image"] = self.stroke_path
        return make_params(self.preset, overrides)

    def args(self, stroke: str | None = None, size: int | None = None) -> list[str]:
        """``tamgen generate``'s arguments (without ``-o``), ``stroke`` naming the image."""
        out = ["--preset", self.preset, "--seed", str(self.seed)]
        changed = self.at_size(size)
        for name in FIELD_NAMES:
            if name not in changed:
                continue
            value = changed[name]
            if name == "targets" and isinstance(value, list):
                out += ["--targets", ",".join(_number(v) for v in value)]
            elif name in FLAGS and name != "targets":
                out += [FLAGS[name], _number(value) if isinstance(value, (int, float))
                        and not isinstance(value, bool) else str(value)]
            else:
                out += ["--set", f"{name}={_json(value)}"]
        if stroke is not None:
            out += ["--stroke", stroke]
        return out

    def command_line(self, output: str = "mypack") -> str:
        """The ``tamgen generate`` command line a user runs for the same pack."""
        return shlex.join(["tamgen", "generate", *self.args(self.stroke_name), "-o", output])

    def batch_entry(self, name: str = "mypack") -> str:
        """The same pack as a ``tamgen batch`` spec entry (TOML)."""
        values = dict(self.changed)
        if self.stroke_name is not None:
            values["stroke_image"] = self.stroke_name
            values.pop("style", None)
        lines = ["[[packs]]", f"name = {_toml(name)}", f"preset = {_toml(self.preset)}",
                 f"seed = {self.seed}"]
        if values:
            lines.append("set = { " + ", ".join(f"{k} = {_toml(v)}"
                                                for k, v in values.items()) + " }")
        return "\n".join(lines) + "\n"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _number(value: Any) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return repr(value)
    return str(value)


def _toml(value: Any) -> str:
    """A TOML value (inline), for the batch entry."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ParameterError(f"{value} cannot be written in a batch spec")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string escapes as JSON does
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    if value is None:
        raise ParameterError("a batch spec cannot say 'none': leave the key out")
    raise ParameterError(f"cannot write {type(value).__name__} in a batch spec")


def read_request(body: Any, stroke_path: str | None = None,
                 stroke_name: str | None = None) -> Request:
    """Check the page's controls (only shape: the values are judged by generate's parser).

    Parameters
    ----------
    body : dict
        ``{"preset": str, "seed": int, "values": {field: value}}``; ``values`` may
        hold every field or only some, compared with the preset's.
    stroke_path, stroke_name : str, optional
        The stroke image upload the page refers to, found by the server.
    """
    if not isinstance(body, dict):
        raise ParameterError("the page sent no controls")
    preset = body.get("preset", "pencil")
    if preset not in PRESETS:
        raise ParameterError(f"preset: unknown preset {preset!r}; choose one of "
                             + ", ".join(PRESETS))
    seed = body.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"seed: {seed!r} must be a whole number >= 0")
    values = body.get("values", {})
    if not isinstance(values, dict):
        raise ParameterError("values: the page sent no parameter values")
    base = Params(**load_preset(preset)["params"]).to_json()
    changed: dict[str, Any] = {}
    for name, value in values.items():
        if name not in FIELD_NAMES or name in NOT_CONTROLS:
            raise ParameterError(f"unknown parameter {name!r}")
        if name == "targets" and value is not None and (
                not isinstance(value, list) or not all(_is_number(v) for v in value)):
            raise ParameterError("targets: give increasing darknesses separated by commas, "
                                 "e.g. 0.1,0.3,0.5")
        if name == "hatching" and isinstance(value, list) and not all(
                isinstance(h, dict) and isinstance(h.get("angles"), list)
                and all(_is_number(a) for a in h["angles"]) for h in value):
            raise ParameterError('hatching: every angle must be a number of degrees, e.g. '
                                 '[{"from_tone": 0, "angles": [40]}]')
        if not _same(value, base[name]):
            changed[name] = value
    if "targets" in changed and changed["targets"] is not None:
        changed.pop("tones", None)  # the targets say how many
    elif changed.get("targets", 0) is None:
        changed.pop("targets")
    if stroke_path is not None:
        changed.pop("style", None)  # --stroke makes it the image style
    return Request(preset=preset, seed=seed, changed=changed, stroke_name=stroke_name,
                   stroke_path=stroke_path)


def field_of(message: str) -> str | None:
    """The parameter a message is about ("width: ..." or "'--min-size'"), for the page."""
    head = message.split(":", 1)[0].strip()
    if head in FIELD_NAMES:
        return head
    for name, flag in FLAGS.items():
        if f"'{flag}'" in message:
            return name
    if "--stroke" in message:
        return "stroke_image"
    match = re.match(r"--set '?(\w+)", message)
    return match.group(1) if match and match.group(1) in FIELD_NAMES else None


def plain_name(name: Any, what: str = "name") -> str:
    """A folder name the page gave: one plain component, never a path."""
    if not isinstance(name, str) or not _NAME_RE.match(name) or name in (".", ".."):
        raise ParameterError(f"{what}: {name!r} is not a plain folder name; use letters, "
                             "digits and - _ . (no slashes), e.g. mypack")
    return name
