"""Checked settings of the scene and its parts: a bad value fails where it is set.

``scene.mode = "cartoon"`` or ``material.tone = "dither"`` raises at once,
with the allowed values, instead of at the next ``render()``.  The error is a
:class:`SettingError`: a ``ValueError`` for Python code, and a
:class:`tamgen.TamgenError` so that the command line reports it in one line.
The message names the setting as it was written (``Scene.tone`` through the
scene's shorthand, ``SketchMaterial.tone`` on the material itself).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from typing import Any

from .colors import parse_color
from .errors import RenderError


class SettingError(RenderError, ValueError):
    """A Scene attribute was given a value it cannot take; the message lists what it can."""


class _Named:
    """A descriptor that knows the attribute name it was given in its class."""

    name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name


class Checked(_Named):
    """A data descriptor that passes every assigned value through ``check(label, value)``.

    ``label`` is ``Owner.name`` (the class the setting belongs to, then its
    name): the words the error message uses.
    """

    def __init__(self, check: Callable[[str, Any], Any]) -> None:
        self.check = check

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        return obj.__dict__[self.name]

    def __set__(self, obj: Any, value: Any) -> None:
        self.assign(obj, value, f"{type(obj).__name__}.{self.name}")

    def assign(self, obj: Any, value: Any, label: str) -> None:
        """Check ``value`` and store it on ``obj``; a mistake's message names ``label``."""
        obj.__dict__[self.name] = self.check(label, value)


def settings_of(cls: type) -> dict[str, Checked]:
    """The checked settings a class declares (its own and its bases'), by name."""
    found: dict[str, Checked] = {}
    for klass in reversed(cls.__mro__):
        found.update({k: v for k, v in vars(klass).items() if isinstance(v, Checked)})
    return found


def flag() -> Checked:
    """True or False (0 and 1 too), kept as a bool."""
    def check(name: str, value: Any) -> bool:
        if value not in (True, False):  # bool, numpy bool, 0 or 1
            raise SettingError(f"{name} must be True or False, not {value!r}")
        return bool(value)
    return Checked(check)


def choice(values: Sequence[str]) -> Checked:
    """One of ``values``."""
    def check(name: str, value: Any) -> Any:
        if value not in values:
            allowed = ", ".join(repr(v) for v in values)
            raise SettingError(f"{name} must be one of {allowed}, not {value!r}")
        return value
    return Checked(check)


def pair() -> Checked:
    """Two numbers, kept as a tuple of floats."""
    def check(name: str, value: Any) -> tuple[float, float]:
        try:
            a, b = (float(v) for v in value)
        except (TypeError, ValueError):
            raise SettingError(f"{name} must be two numbers, e.g. (30.0, 20.0), "
                               f"not {value!r}") from None
        return a, b
    return Checked(check)


def number(low: float | None = None, high: float | None = None, *, low_open: bool = False,
           high_open: bool = False, optional: bool = False) -> Checked:
    """A number within ``low``..``high`` (open ends excluded), or None if ``optional``."""
    def check(name: str, value: Any) -> Any:
        if value is None and optional:
            return None
        try:
            x = float(value)
        except (TypeError, ValueError):
            x = float("nan")
        below = low is not None and (x <= low if low_open else x < low)
        above = high is not None and (x >= high if high_open else x > high)
        if x != x or below or above:
            lo = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
            hi = "" if high is None else f"{'<' if high_open else '<='} {high:g}"
            rule = " and ".join(p for p in (lo, hi) if p)
            raise SettingError(f"{name} must be a number {rule}, not {value!r}")
        return value
    return Checked(check)


def integer(low: int, high: int) -> Checked:
    """A whole number within ``low``..``high``, kept as an int."""
    def check(name: str, value: Any) -> int:
        if (isinstance(value, bool) or not isinstance(value, numbers.Real)
                or not low <= value <= high or value != int(value)):
            raise SettingError(f"{name} must be a whole number from {low} to {high}, "
                               f"not {value!r}")
        return int(value)
    return Checked(check)


def instance(kind: type) -> Checked:
    """An instance of ``kind`` (a part of the scene: its camera, lighting or lines)."""
    def check(name: str, value: Any) -> Any:
        if not isinstance(value, kind):
            raise SettingError(f"{name} must be a {kind.__name__}, not {value!r}")
        return value
    return Checked(check)


def color(optional: bool = False) -> Checked:
    """A colour (``#RRGGBB``, a CSS name or an (r, g, b) triple), or None if ``optional``."""
    def check(name: str, value: Any) -> Any:
        if value is None and optional:
            return None
        try:
            parse_color(value)
        except RenderError as exc:
            raise SettingError(f"{name}: {exc}") from None
        return value
    return Checked(check)


def background() -> Checked:
    """A colour, ``"transparent"`` (a frame with alpha) or None (the paper colour)."""
    colour = color(optional=True).check

    def check(name: str, value: Any) -> Any:
        if isinstance(value, str) and value.strip().lower() == "transparent":
            return "transparent"
        try:
            return colour(name, value)
        except SettingError:
            raise SettingError(f"{name} must be a colour (#RRGGBB or a CSS name), "
                               f"'transparent' or None, not {value!r}") from None
    return Checked(check)


# -- shorthands: the scene's flat names for its parts' settings ---------------------

class PartSetting(_Named):
    """``scene.<name>``: a shorthand for a setting of one of the scene's parts.

    Reading gives the part's value; assigning checks it as the part does, with
    the message naming ``Scene.<name>`` (the words the caller wrote).
    """

    def __init__(self, part: str, setting: str) -> None:
        self.part, self.setting = part, setting

    def __get__(self, scene: Any, owner: type | None = None) -> Any:
        if scene is None:
            return self
        return getattr(getattr(scene, self.part), self.setting)

    def __set__(self, scene: Any, value: Any) -> None:
        part = getattr(scene, self.part)
        settings_of(type(part))[self.setting].assign(part, value, f"Scene.{self.name}")


class MaterialSetting(_Named):
    """``scene.<name>``: a shorthand for a setting that materials declare (``scene.tone``).

    Assigning sets it on the scene's material of every kind that declares it
    (``per_pixel`` is sketch's and toon's), so switching :attr:`Scene.mode`
    keeps it; reading gives the current material's value, else the first kind's.
    """

    def __init__(self, kinds: tuple[str, ...]) -> None:
        self.kinds = kinds

    def __get__(self, scene: Any, owner: type | None = None) -> Any:
        if scene is None:
            return self
        kind = scene.mode if scene.mode in self.kinds else self.kinds[0]
        return getattr(scene.material_of(kind), self.name)

    def __set__(self, scene: Any, value: Any) -> None:
        for kind in self.kinds:
            material = scene.material_of(kind)
            settings_of(type(material))[self.name].assign(
                material, value, f"Scene.{self.name}")


def material_shorthands(materials: dict[str, type]) -> dict[str, MaterialSetting]:
    """One shorthand per setting name any registered material declares."""
    kinds: dict[str, list[str]] = {}
    for kind, cls in materials.items():
        for name in settings_of(cls):
            kinds.setdefault(name, []).append(kind)
    return {name: MaterialSetting(tuple(found)) for name, found in kinds.items()}
