"""GLSL ES 3.00 (WebGL2) versions of the previewer's shaders, generated from ``shaders/``.

The browser viewer and the three.js material never carry shader code of
their own: at export time every program is taken from the same files the
moderngl previewer compiles (``#include`` expanded by
:func:`tamgen.shaders.preprocess`) and translated here, so the two
cannot drift apart.  The translation is textual and generic; it covers what
GLSL 3.30 core has and GLSL ES 3.00 lacks or spells differently:

* ``#version 330 [core]`` becomes ``#version 300 es``, followed by default
  precisions (``highp`` everywhere: depth and tone arithmetic need it; the
  fragment stage has no default float precision at all in ES);
* ``noperspective`` varyings (ES has no interpolation qualifier for them)
  are emulated exactly: the vertex stage writes ``value * w`` and ``w``,
  both interpolated perspective-correctly, and the fragment stage divides,
  which is linear interpolation in screen space;
* features WebGL2 cannot offer are switched off through their defines
  (:data:`ES_DEFINES`: multisampled textures cannot be sampled, so the line
  shader reads a resolved depth texture).

Everything else (sampler arrays indexed by constants, ``texelFetch``,
``textureSize``, array varyings) is common to both languages.  Defines are
inserted after the ``#version`` line exactly as the previewer does, by
:func:`insert_defines` here or by the page's JavaScript.
"""

from __future__ import annotations

import re
from importlib import resources

from tamgen.shaders import preprocess, shader_source

ES_VERSION = "#version 300 es"
# Defines forced in ES: WebGL2 has no sampler2DMS (GLSL ES 3.10+ only).
ES_DEFINES: dict[str, int] = {"MSAA": 0}
PRECISION = "\n".join(
    f"precision highp {t};" for t in ("float", "int", "sampler2D", "sampler2DArray",
                                      "sampler3D", "samplerCube"))
STAGES = ("vert", "frag")

_VERSION = re.compile(r"^\s*#version\s+\d+(\s+\w+)?\s*$")
_NOPERSPECTIVE = re.compile(
    r"^(?P<indent>\s*)noperspective\s+(?P<dir>in|out)\s+(?P<type>\w+)\s+(?P<name>\w+)\s*;",
    re.MULTILINE)
_MAIN = re.compile(r"\bvoid\s+main\s*\(\s*(void)?\s*\)")


class TranslationError(ValueError):
    """A shader uses something the ES translation cannot express."""


def program_names() -> list[str]:
    """Every program in ``shaders/``: names with both a ``.vert`` and a ``.frag`` file."""
    files = {p.name for p in resources.files("tamgen.shaders").iterdir()}
    return sorted(n[:-5] for n in files if n.endswith(".vert") and f"{n[:-5]}.frag" in files)


def to_es(source: str, stage: str) -> str:
    """Translate one preprocessed GLSL 3.30 stage (includes expanded) into GLSL ES 3.00.

    Parameters
    ----------
    source : str
        The stage's text; its first line is ``#version 330`` (possibly after
        inserted defines, which stay in place after the new version line).
    stage : {"vert", "frag"}

    Returns
    -------
    str
        ``#version 300 es``, any defines, the default precisions, the body.
    """
    if stage not in STAGES:
        raise TranslationError(f"unknown shader stage {stage!r}")
    lines = source.split("\n")
    if not lines or not _VERSION.match(lines[0]):
        raise TranslationError("a shader must start with its #version line")
    body = "\n".join(lines[1:])
    body, varyings = _emulate_noperspective(body, stage)
    # Defines the previewer inserted stay first, ahead of the precision lines.
    head = []
    rest = body.split("\n")
    while rest and rest[0].startswith("#define "):
        head.append(rest.pop(0))
    return "\n".join([ES_VERSION, *head, PRECISION, *rest]) + _main_wrapper(varyings, stage)


def _emulate_noperspective(body: str, stage: str) -> tuple[str, list[tuple[str, str]]]:
    found: list[tuple[str, str]] = []

    def declare(m: re.Match[str]) -> str:
        kind, name, indent = m.group("type"), m.group("name"), m.group("indent")
        direction = m.group("dir")
        if (direction == "out") != (stage == "vert"):
            raise TranslationError(f"noperspective {direction} {name} in a {stage} shader")
        found.append((kind, name))
        # The original name becomes a plain global the shader reads or writes as before.
        return (f"{indent}{direction} {kind} {name}_np; {direction} float {name}_npw; "
                f"{kind} {name};")

    body = _NOPERSPECTIVE.sub(declare, body)
    if found:
        if len(_MAIN.findall(body)) != 1:
            raise TranslationError("a shader with noperspective varyings needs exactly one main()")
        body = _MAIN.sub("void tam_es_main()", body)
    return body, found


def _main_wrapper(varyings: list[tuple[str, str]], stage: str) -> str:
    if not varyings:
        return ""
    if stage == "vert":
        copy = "".join(f"    {n}_np = {n} * gl_Position.w;\n    {n}_npw = gl_Position.w;\n"
                       for _, n in varyings)
        return f"\nvoid main() {{\n    tam_es_main();\n{copy}}}\n"
    copy = "".join(f"    {n} = {n}_np / {n}_npw;\n" for _, n in varyings)
    return f"\nvoid main() {{\n{copy}    tam_es_main();\n}}\n"


def es_source(name: str, stage: str, defines: dict[str, int | float | str] | None = None,
              *, version: bool = True) -> str:
    """The GLSL ES 3.00 text of ``shaders/<name>.<stage>``.

    Parameters
    ----------
    name : str
        Program name (``sketch``, ``toon``, ``lines``, ...).
    stage : {"vert", "frag"}
    defines : dict, optional
        Inserted after the version line, as the previewer does; ``None``
        leaves them to the caller (the page inserts each pack's tone count).
        :data:`ES_DEFINES` are always set.
    version : bool
        Keep the ``#version`` line; three.js writes its own, so its material
        takes the text without it.
    """
    merged = {**(defines or {}), **ES_DEFINES}
    text = to_es(preprocess(shader_source(f"{name}.{stage}"), merged), stage)
    if not version:
        text = text.split("\n", 1)[1]
    return text


def insert_defines(source: str, defines: dict[str, int | float | str]) -> str:
    """Insert ``#define`` lines after the ``#version`` line (what the page's JS does too)."""
    first, _, rest = source.partition("\n")
    head = "".join(f"#define {k} {v}\n" for k, v in defines.items())
    if first.startswith("#version"):
        return f"{first}\n{head}{rest}"
    return head + source


def flag_defines(name: str) -> dict[str, list[int]]:
    """The switches a program's sources test in ``#if`` / ``#elif``, with their values.

    A name compared with ``== k`` takes the values 0..k (e.g. ``MODULATE``),
    any other one 0 and 1 (``PER_PIXEL``, ``MESH_UV``), also when the source
    gives it a 0 or 1 default (``#ifndef TWO_SIDED`` / ``#define TWO_SIDED 1``).
    Numeric settings (``TAM_TONES``), macros the source defines outright and the
    ES-forced ones are left out.
    """
    values: dict[str, set[int]] = {}
    defaulted: set[str] = set(ES_DEFINES)
    for stage in STAGES:
        text = preprocess(shader_source(f"{name}.{stage}"))
        switches = set(re.findall(r"^\s*#\s*ifndef\s+(\w+)\s*\n\s*#\s*define\s+\1\s+[01]\s*$",
                                  text, re.MULTILINE))
        defaulted.update(set(re.findall(r"^\s*#\s*define\s+(\w+)", text, re.MULTILINE))
                         - switches)
        for expr in re.findall(r"^\s*#\s*(?:el)?if\s+(.*)$", text, re.MULTILINE):
            expr = expr.split("//")[0]
            for ident in re.findall(r"[A-Za-z_]\w*", expr):
                values.setdefault(ident, {0, 1})
            for ident, k in re.findall(r"([A-Za-z_]\w*)\s*==\s*(\d+)", expr):
                values[ident].update(range(int(k) + 1))
    return {k: sorted(v) for k, v in sorted(values.items())
            if k not in defaulted and k != "defined"}


def all_sources(extra_defines: dict[str, int | float | str] | None = None) -> dict[str, str]:
    """``{"sketch.vert": text, ...}`` for every program, defines left to the page."""
    return {f"{name}.{stage}": es_source(name, stage, extra_defines)
            for name in program_names() for stage in STAGES}
