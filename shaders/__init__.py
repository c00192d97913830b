"""The GLSL shaders, shipped as package data, and the text loader every user of them shares.

The previewer (``tamgen.render.gl.programs``), the exported GLSL snippets
(``tamgen.export``) and the web viewer (``tamgen.render.web``) all read the
files through :func:`shader_source` and expand them with :func:`preprocess`,
so a snippet is the previewer's own code, not a copy.  This package imports
nothing of tamgen's: it is text, below the core.

The sources are read through importlib.resources, so an installed
(non-editable) tamgen renders too.  The preprocessor adds ``#define`` lines
after ``#version`` and expands ``#include "file"`` (each file once).
"""

from __future__ import annotations

import functools
import re
from importlib import resources

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


@functools.cache
def shader_source(name: str) -> str:
    """The text of ``shaders/<name>``."""
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")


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
