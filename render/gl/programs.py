"""GL programs compiled from the shader files (``tamgen.shaders``).

The shader text and its ``#include`` / ``#define`` preprocessing live with the
files in :mod:`tamgen.shaders`; this module only hands the result to GL.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tamgen.shaders import preprocess, shader_source

if TYPE_CHECKING:
    import moderngl

__all__ = ["build_program", "set_uniform"]


def build_program(ctx: moderngl.Context, name: str,
                  defines: dict[str, int | float | str] | None = None) -> moderngl.Program:
    """Compile ``shaders/<name>.vert`` + ``shaders/<name>.frag`` with ``defines``."""
    return ctx.program(
        vertex_shader=preprocess(shader_source(f"{name}.vert"), defines),
        fragment_shader=preprocess(shader_source(f"{name}.frag"), defines),
    )


def set_uniform(prog: moderngl.Program, name: str, value: Any) -> None:
    """Set a uniform if the compiled program kept it (drivers drop unused ones)."""
    if name in prog:
        member = prog[name]
        if isinstance(value, bytes):
            member.write(value)
        elif isinstance(value, tuple) and len(value) == 1 and member.array_length == 1:
            member.value = value[0]  # a one-element array (a one-tone pack) takes a scalar
        else:
            member.value = value
