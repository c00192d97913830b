"""The frame's depth as the line pass tests it, probed on the GPU.

:func:`render.chains.visible_runs` cuts line chains where the surface hides
them, testing points every half pixel along the lines.  Against a depth array
that needs the multisampled depth resolved and read back every frame, which on
a software rasteriser costs more than drawing the lines.  :class:`GpuDepthProbe`
answers the same test with a transform-feedback pass over just the sample
points (``shaders/line_visibility.vert``), reading the multisampled depth where
it lies.  The SVG writer keeps using a depth array (``render/frame_buffers.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .programs import preprocess, shader_source

if TYPE_CHECKING:
    import moderngl

_DEPTH_UNIT = 12


def build_probe_program(ctx: moderngl.Context, msaa: bool) -> moderngl.Program:
    """The transform-feedback program :class:`GpuDepthProbe` runs (cache it per context)."""
    source = preprocess(shader_source("line_visibility.vert"), {"MSAA": int(msaa)})
    return ctx.program(vertex_shader=source, varyings=["out_visible"])


class GpuDepthProbe:
    """A depth texture that tests line samples for visibility.

    Parameters
    ----------
    ctx : moderngl.Context
    depth : moderngl.Texture
        The frame's depth attachment (multisampled when ``msaa``).
    program : moderngl.Program
        From :func:`build_probe_program` for this context and ``msaa``.

    Attributes
    ----------
    shape : (int, int)
        Height and width, like the depth array it stands in for.
    """

    def __init__(self, ctx: moderngl.Context, depth: moderngl.Texture,
                 program: moderngl.Program) -> None:
        self.ctx, self.depth, self.program = ctx, depth, program
        self.shape = (depth.height, depth.width)

    def visible(self, samples: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Whether each sample passes the hidden-line test.

        Parameters
        ----------
        samples : ndarray (N, >=3)
            Image x, y (pixels, y down) and window depth of each sample.
        normal : ndarray (N, 2)
            The line's unit normal at each sample, in pixels.

        Returns
        -------
        ndarray bool (N,)
        """
        import moderngl

        n = len(samples)
        if n == 0:
            return np.zeros(0, dtype=bool)
        prog = self.program
        data = np.empty((n, 5), dtype=np.float32)
        data[:, :3] = samples[:, :3]
        data[:, 3:] = normal
        ctx = self.ctx
        vbo = ctx.buffer(data.tobytes())
        out = ctx.buffer(reserve=4 * n)
        vao = ctx.vertex_array(prog, [(vbo, "3f 2f", "in_sample", "in_normal")])
        try:
            self.depth.use(location=_DEPTH_UNIT)
            prog["u_depth"].value = _DEPTH_UNIT
            prog["u_size"].value = (self.shape[1], self.shape[0])
            vao.transform(out, mode=moderngl.POINTS, vertices=n)
            return np.frombuffer(out.read(), dtype=np.float32) > 0.5
        finally:
            vao.release()
            vbo.release()
            out.release()
