"""``HoldoutMaterial``: the surface hides what is behind it but draws no colour of its own.

A compositing holdout: the frame shows its background and the lines the
surface does not hide, which is the lines pass an illustrator lays over the
shading (``render --passes``).  Over a ``"transparent"`` background the
frame is the lines alone, with alpha.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import Frame, Material

if TYPE_CHECKING:
    import moderngl


class HoldoutMaterial(Material):
    """Depth only: the mesh hides lines behind it and leaves the background showing."""

    name = "holdout"

    def program(self, frame: Frame) -> moderngl.Program:
        return frame.program(("lambert",), "lambert", {})

    def draw(self, program: moderngl.Program, frame: Frame) -> None:
        fbo = frame.ctx.fbo
        mask = fbo.color_mask
        fbo.color_mask = (False, False, False, False)
        fbo.use()  # moderngl applies a framebuffer's mask when it is bound
        try:
            super().draw(program, frame)
        finally:
            fbo.color_mask = mask
            fbo.use()
