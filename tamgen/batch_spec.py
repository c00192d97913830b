"""Batch specs: a TOML or JSON file listing packs, expanded and checked up front.

A spec has an optional ``defaults`` table and a list ``packs``::

    [defaults]
    preset = "pencil"
    set = { size = 256 }

    [[packs]]
    name = "wood"                          # a folder name
    seed = 7
    set = { width = 2.0, tones = 8 }       # any generator parameter

    [[packs]]
    name = "ink-{seed}"                    # {key} is the value a range chose
    preset = "ink"
    seed = { from = 1, to = 4 }            # 4 packs: seeds 1, 2, 3, 4

    [[packs]]
    name = "sweep"                         # no {key}: names get -width1.2, ...
    set = { width = { from = 1.2, to = 2.0, steps = 3 } }

A range is a table with ``values = [...]``, or ``from`` and ``to`` with
``steps`` (how many, evenly spaced) or ``step`` (the increment; 1 for whole
numbers); ends are included.  A seed may also be a plain list.  Several ranges
in one entry give every combination.  Every expanded pack is checked with the
generator's own parameter rules before anything runs, so a mistake is one line
naming the entry and the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .errors import ParameterError, TamgenError
from .params import FIELD_NAMES, PRESETS, Params, make_params

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover - Python 3.10 reads TOML through the tomli backport
    pass

TOP_KEYS = ("defaults", "packs")
ENTRY_KEYS = ("name", "preset", "seed", "set")
DEFAULT_KEYS = ("preset", "seed", "set")
RANGE_KEYS = ("values", "from", "to", "steps", "step")
# A typo in a range (to = 1e6) should not start a million packs.
MAX_PACKS = 10_000
# A spec of 10,000 entries is a few MB.
MAX_SPEC_BYTES = 16 << 20
# Names become folders beside index.json: no separators, no hidden names.
_NAME_RE = re.compile(r"[\w][\w.+=,@-]*")
_RESERVED = {"index.json", "index.png"}
# A pack's name is a folder name, and its temporary sibling (.NAME.tmp-PID-XXXXXXXX) must
# fit in the file system's 255 bytes too.
MAX_NAME_BYTES = 200


class SpecError(ParameterError):
    """A batch spec that cannot be run: a usage mistake (exit 2)."""


@dataclass
class BatchJob:
    """One pack of a batch, expanded from a spec entry and checked.

    Attributes
    ----------
    name : str
        The pack's folder name inside the batch folder.
    entry : str
        The spec entry it was expanded from.
    preset : str
        Starting parameters.
    seed : int
        The generator's seed.
    overrides : dict
        Parameter overrides, as passed to :func:`tamgen.params.make_params`
        (a stroke image's path resolved against the spec's folder).
    swept : dict
        The values the entry's ranges chose for this pack (``seed`` included).
    params : Params
        The complete, checked parameters.
    """

    name: str
    entry: str
    preset: str
    seed: int
    overrides: dict[str, Any]
    swept: dict[str, Any]
    params: Params = field(repr=False)

    def fingerprint(self) -> str:
        """A digest of everything that decides the pack's bytes.

        A stroke image counts by its content, not its path, so moving the spec
        does not make finished packs look stale; a new generator version
        (bytes that would differ) does.
        """
        params = self.params.to_json()
        if params.get("stroke_image"):
            params["stroke_image"] = hashlib.sha256(
                Path(params["stroke_image"]).read_bytes()).hexdigest()
        from . import generator

        blob = json.dumps({"preset": self.preset, "seed": self.seed, "params": params,
                           "tamgen": __version__,
                           "generator": getattr(generator, "GENERATOR_VERSION", None)},
                          sort_keys=True)
        return hashlib.sha256(blob.encode("utf-8")).hexdigest()

    def to_json(self) -> dict[str, Any]:
        """What the batch index records about this pack."""
        return {"name": self.name, "entry": self.entry, "preset": self.preset,
                "seed": self.seed, "swept": dict(self.swept)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> BatchJob:
        """Rebuild a job sent to a worker process (parameters re-checked)."""
        return cls(name=data["name"], entry=data["entry"], preset=data["preset"],
                   seed=data["seed"], overrides=data["overrides"], swept=data["swept"],
                   params=make_params(data["preset"], data["overrides"]))

    def to_worker(self) -> dict[str, Any]:
        """Plain data to send to a worker process."""
        return {**self.to_json(), "overrides": self.overrides}


def read_spec(path: str | Path) -> list[BatchJob]:
    """Read, expand and check a batch spec.

    Parameters
    ----------
    path : path-like
        A ``.toml`` or ``.json`` file.

    Returns
    -------
    list of BatchJob
        Every pack, in the spec's order (ranges expand in place).

    Raises
    ------
    SpecError
        One line naming the file, the entry and the key at fault.
    """
    path = Path(path)
    data = _parse(path)
    where = path.name

    def fail(message: str) -> SpecError:
        return SpecError(f"{where}: {message}")

    if not isinstance(data, dict):
        raise fail("the spec must be a table with a list `packs`")
    for key in data:
        if key not in TOP_KEYS:
            raise fail(f"unknown key {key!r} at the top; known: {', '.join(TOP_KEYS)}")
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise fail("defaults: must be a table of preset, seed and set")
    for key in defaults:
        if key not in DEFAULT_KEYS:
            raise fail(f"defaults: unknown key {key!r}; known: {', '.join(DEFAULT_KEYS)}")
    entries = data.get("packs")
    if not isinstance(entries, list) or not entries:
        raise fail("no packs: list them as [[packs]] tables (TOML) or a \"packs\" array (JSON)")

    jobs: list[BatchJob] = []
    seen: dict[str, str] = {}
    for i, entry in enumerate(entries):
        label = f"packs[{i}]"
        if isinstance(entry, dict) and isinstance(entry.get("name"), str) and entry["name"]:
            label = f"pack {_shown_name(entry['name'])}"
        for job in _expand(entry, defaults, label, path.parent, fail):
            if job.name in seen:
                raise fail(f"{label}: name: {job.name!r} is also made by {seen[job.name]}; "
                           "give every pack its own name (use {seed} or other keys)")
            seen[job.name] = label
            jobs.append(job)
            if len(jobs) > MAX_PACKS:
                raise fail(f"{label}: more than {MAX_PACKS} packs; check the ranges")
    return jobs


def _parse(path: Path) -> Any:
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise SpecError(f"{path.name}: give a .toml or .json spec")
    from .documents import DocumentError, parse_json, parse_toml, read_text

    try:
        text = read_text(path, MAX_SPEC_BYTES)
    except FileNotFoundError:
        raise SpecError(f"spec {path} does not exist") from None
    except DocumentError as exc:
        raise SpecError(f"spec {path} {exc}") from None
    try:
        return parse_toml(text) if suffix == ".toml" else parse_json(text)
    except DocumentError as exc:
        raise SpecError(f"{path.name}: {str(exc).removeprefix('is ')}") from None


def _expand(entry: Any, defaults: dict[str, Any], label: str, base: Path,
            fail) -> list[BatchJob]:
    if not isinstance(entry, dict):
        raise fail(f"{label}: an entry must be a table with a name")
    for key in entry:
        if key not in ENTRY_KEYS:
            raise fail(f"{label}: unknown key {key!r}; known: {', '.join(ENTRY_KEYS)}")
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        raise fail(f"{label}: name: every pack needs a name (its folder)")
    preset = entry.get("preset", defaults.get("preset", "pencil"))
    if preset not in PRESETS:
        raise fail(f"{label}: preset: unknown preset {preset!r}; choose one of "
                   + ", ".join(PRESETS))
    seed_value = entry.get("seed", defaults.get("seed", 0))
    sets = {}
    for source, where in ((defaults.get("set", {}), "defaults"), (entry.get("set", {}), label)):
        if not isinstance(source, dict):
            raise fail(f"{where}: set: must be a table of parameter = value")
        for key, value in source.items():
            if key.replace("-", "_") not in FIELD_NAMES:
                raise fail(f"{where}: set.{key}: unknown parameter; known: "
                           + ", ".join(FIELD_NAMES))
            sets[key.replace("-", "_")] = value

    axes: list[tuple[str, list[Any]]] = []
    seeds = _values(seed_value, "seed", label, fail, allow_list=True)
    for seed in seeds:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise fail(f"{label}: seed: {seed!r} must be a whole number >= 0")
    fixed: dict[str, Any] = {}
    if len(seeds) > 1 or isinstance(seed_value, (dict, list)):
        axes.append(("seed", seeds))
    for key, value in sets.items():
        if isinstance(value, dict):
            axes.append((key, _values(value, f"set.{key}", label, fail)))
        else:
            fixed[key] = value
    if "stroke_image" in fixed or "stroke_image" in dict(axes):
        fixed.setdefault("style", "image")

    jobs = []
    combos = list(itertools.product(*(values for _, values in axes)))
    if len(combos) > MAX_PACKS:
        raise fail(f"{label}: its ranges make {len(combos)} packs (more than {MAX_PACKS}); "
                   "check the ranges")
    for combo in combos:
        swept = {key: value for (key, _), value in zip(axes, combo)}
        seed = swept.get("seed", seeds[0])
        overrides = {**fixed, **{k: v for k, v in swept.items() if k != "seed"}}
        if "stroke_image" in overrides:
            overrides["stroke_image"] = _stroke_path(overrides["stroke_image"], base, label, fail)
        pack_name = _pack_name(name, swept, {"seed": seed, "preset": preset, **overrides},
                               label, fail, several=len(combos) > 1)
        where = f"{label}" if pack_name == name else f"{label} ({pack_name})"
        try:
            params = make_params(preset, overrides)
        except ParameterError as exc:
            raise fail(f"{where}: {_as_set_key(str(exc))}") from None
        except TamgenError as exc:  # the stroke image, read for its aspect ratio
            raise fail(f"{where}: set.stroke_image: {exc}") from None
        if params.style == "image":
            _check_stroke_image(params.stroke_image, where, fail)
        jobs.append(BatchJob(name=pack_name, entry=name, preset=preset, seed=int(seed),
                             overrides=overrides, swept=swept, params=params))
    return jobs


def _as_set_key(message: str) -> str:
    """``width: ...`` from the parameter checks, as the spec spells it: ``set.width: ...``."""
    message = message.removeprefix("--set ")
    key, sep, rest = message.partition(": ")
    if sep and key.replace("-", "_") in FIELD_NAMES:
        return f"set.{key.replace('-', '_')}: {rest}"
    return message


def _values(value: Any, key: str, label: str, fail, allow_list: bool = False) -> list[Any]:
    """The values a key takes: one, a list (seeds only) or a range table."""
    if allow_list and isinstance(value, list):
        if not value:
            raise fail(f"{label}: {key}: an empty list makes no packs")
        return list(value)
    if not isinstance(value, dict):
        return [value]
    for k in value:
        if k not in RANGE_KEYS:
            raise fail(f"{label}: {key}: unknown range key {k!r}; a range takes values = [...], "
                       "or from, to and steps (or step)")
    if "values" in value:
        if len(value) > 1:
            raise fail(f"{label}: {key}: give either values or from/to, not both")
        if not isinstance(value["values"], list) or not value["values"]:
            raise fail(f"{label}: {key}: values must be a non-empty list")
        return list(value["values"])
    lo, hi = value.get("from"), value.get("to")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (lo, hi)):
        raise fail(f"{label}: {key}: a range needs numbers from and to, "
                   "e.g. { from = 1, to = 4 }")
    if "steps" in value and "step" in value:
        raise fail(f"{label}: {key}: give steps (how many) or step (the increment), not both")
    whole = isinstance(lo, int) and isinstance(hi, int)
    if "steps" in value:
        steps = value["steps"]
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise fail(f"{label}: {key}: steps must be a whole number >= 1")
        if steps == 1:
            return [lo]
        out = [lo + (hi - lo) * i / (steps - 1) for i in range(steps)]
        if whole and all(float(v).is_integer() for v in out):
            return [int(v) for v in out]
        return [round(float(v), 10) for v in out]
    step = value.get("step", 1 if whole else None)
    if (step is None or isinstance(step, bool) or not isinstance(step, (int, float))
            or step <= 0):
        raise fail(f"{label}: {key}: a range of fractional numbers needs steps or a "
                   "step > 0, e.g. { from = 1.2, to = 2.0, steps = 5 }")
    if hi < lo:
        raise fail(f"{label}: {key}: from ({lo}) is past to ({hi})")
    count = math.floor((hi - lo) / step + 1e-9) + 1
    if count > MAX_PACKS:
        raise fail(f"{label}: {key}: the range has {count} values (more than {MAX_PACKS})")
    if whole and isinstance(step, int):
        return [lo + i * step for i in range(count)]
    return [round(lo + i * step, 10) for i in range(count)]


def _format(value: Any) -> str:
    if isinstance(value, float):
        return format(value, "g")
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def _pack_name(template: str, swept: dict[str, Any], keys: dict[str, Any], label: str,
               fail, several: bool) -> str:
    if "{" in template:
        try:
            name = template.format_map({k: _format(v) for k, v in keys.items()})
        except (KeyError, ValueError, IndexError) as exc:
            raise fail(f"{label}: name: {template!r} uses {exc} which is not a key of the "
                       "entry; use {seed}, {preset} or a key of set") from None
    elif several:
        name = template + "".join(f"-{k}{_format(v)}" for k, v in swept.items())
    else:
        name = template
    size = len(name.encode("utf-8", "surrogatepass"))
    if size > MAX_NAME_BYTES:
        raise fail(f"{label}: name: {size} bytes is too long for the name of a pack's "
                   f"folder; keep it to {MAX_NAME_BYTES} bytes")
    if not _NAME_RE.fullmatch(name) or name in _RESERVED:
        raise fail(f"{label}: name: {_shown_name(name)} is not a usable folder name; use "
                   "letters, digits and - _ . + = , @ (no / and not starting with a dot)")
    return name


def _shown_name(name: str) -> str:
    """A name for a message, cut short: a crafted one may be thousands of characters."""
    text = repr(name)
    return text if len(text) <= 60 else text[:50] + "...' (" + f"{len(name)} characters)"


def _stroke_path(value: Any, base: Path, label: str, fail) -> str:
    """A spec's stroke image: a file inside the spec's folder, named relative to it.

    A spec travels with its images, and one downloaded from anywhere must not
    make tamgen read a file elsewhere on disk (and copy it into a pack): an
    absolute path, ``..``, ``~`` or a link that leads out of the folder is refused.
    """
    if not isinstance(value, str) or not value:
        raise fail(f"{label}: set.stroke_image: give the path of a stroke image")
    relative = Path(value)
    if (relative.is_absolute() or relative.drive or ".." in relative.parts
            or value.startswith("~") or "\0" in value):
        raise fail(f"{label}: set.stroke_image: {value!r} is outside the spec's folder; "
                   "copy the image beside the spec (or into a folder below it) and name it "
                   "relative to the spec, e.g. \"pen.png\"")
    path = base / relative
    try:
        inside = path.resolve().is_relative_to(base.resolve())
    except (OSError, RuntimeError):
        inside = False
    if not inside:
        raise fail(f"{label}: set.stroke_image: {value!r} is a link that leads outside the "
                   "spec's folder; copy the image itself beside the spec")
    if path.exists() and not path.is_file():
        raise fail(f"{label}: set.stroke_image: {value!r} is not a regular file; "
                   "give a PNG or JPEG of a dark stroke on white")
    return str(path)


def _check_stroke_image(path: str | None, where: str, fail) -> None:
    from .strokes import load_stroke_image

    try:
        load_stroke_image(path)
    except TamgenError as exc:
        raise fail(f"{where}: set.stroke_image: {exc}") from None
