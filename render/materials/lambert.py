"""``LambertMaterial``: plain diffuse shading from ink to paper (the benchmarks' baseline)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..gl.programs import set_uniform
from .base import Frame, Material, unit_rgb

if TYPE_CHECKING:
    import moderngl


class LambertMaterial(Material):
    """Lambert shading: ink where unlit, paper where fully lit; nothing else to set."""

    name = "lambert"

    def program(self, frame: Frame) -> moderngl.Program:
        return frame.program(("lambert",), "lambert", {})

    def apply(self, program: moderngl.Program, frame: Frame) -> None:
        set_uniform(program, "u_paper", unit_rgb(frame.paper))
        set_uniform(program, "u_ink", unit_rgb(frame.ink))
