"""GLSL programs from the files in the ``shaders`` package.

The sources are package data read through importlib.resources, so an
installed (non-editable) tamgen renders too.  A tiny preprocessor adds
``#define`` lines after ``#version`` and expands ``#include "file"``.
"""

from __future__ import annotations

import functools
import re
from importlib import resources
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import moderngl

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


@functools.cache
def shader_source(name: str) -> str:
    """The text of ``shaders/<name>``."""
    return resources.files("tamgen.shaders").joinpath(name).read_text(encoding="utf-8")


def preprocess(source: str, defines: dict[str, int | float | str] | None = None) -> str:
    """Expand includes (each file once) and insert ``defines`` after ``#version``."""
    seen: set[str] = set()

    def expand(match: re.Match[str]) -> str:
        name = match.group(1)
        if name in seen:
            return ""
        seen.add(name)
        return _INCLUDE.sub(expand, shader_source(name))

    body = _INCLUDE.sub(expand, source)
    lines = body.split("\n")
    head = [f"#define {k} {v}" for k, v in (defines or {}).items()]
    if lines and lines[0].startswith("#version"):
        return "\n".join([lines[0], *head, *lines[1:]])
    return "\n".join([*head, *lines])


def build_program(ctx: moderngl.Context, name: str,
                  defines: dict[str, int | float | str] | None = None) -> moderngl.Program:
    """Compile ``shaders/<name>.vert`` + ``shaders/<name>.frag`` with ``defines``."""
    return ctx.program(
        vertex_shader=preprocess(shader_source(f"{name}.vert"), defines),
        fragment_shader=preprocess(shader_source(f"{name}.frag"), defines),
    )
