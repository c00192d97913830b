"""The frame's depth as the line pass tests it, probed on the GPU.

:func:`tamgen.render.lines.chains.visible_runs` cuts line chains where the surface hides
them, testing points every half pixel along the lines.  Against a depth array
that needs the multisampled depth resolved and read back every frame, which on
a software rasteriser costs more than drawing the lines.  :class:`GpuDepthProbe`
answers the same test with a transform-feedback pass over just the sample
points (``shaders/line_visibility.vert``), reading the multisampled depth where
it lies.  The SVG writer keeps using a depth array (``render/svg/frame_buffers.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from tamgen.shaders import preprocess, shader_source

if TYPE_CHECKING:
    import moderngl

_DEPTH_UNIT = 12


def build_probe_program(ctx: moderngl.Context, msaa: bool) -> moderngl.Program:
    """The transform-feedback program :class:`GpuDepthProbe` runs (cache it per context)."""
    source = preprocess(shader_source("line_visibility.vert"), {"MSAA": int(msaa)})
    return ctx.program(vertex_shader=source, varyings=["out_visible"])


class GpuDepthProbe:
    """A depth texture that tests line samples for visibility.

    Keep one per scene: its buffers are reused from frame to frame and grow as
    needed, so a frame creates no GL objects.  :meth:`release` frees them.

    Parameters
    ----------
    ctx : moderngl.Context
    depth : moderngl.Texture
        The frame's depth attachment (multisampled when ``msaa``); see :meth:`use_depth`.
    program : moderngl.Program
        From :func:`build_probe_program` for this context and ``msaa``.

    Attributes
    ----------
    shape : (int, int)
        Height and width, like the depth array it stands in for.
    """

    def __init__(self, ctx: moderngl.Context, depth: moderngl.Texture,
                 program: moderngl.Program) -> None:
        self.ctx, self.program = ctx, program
        self._capacity = 0
        self._buffers: tuple[moderngl.Buffer, moderngl.Buffer, moderngl.VertexArray] | None = None
        self.use_depth(depth)

    def use_depth(self, depth: moderngl.Texture) -> None:
        """Test against ``depth`` from now on (the scene's targets were rebuilt)."""
        self.depth = depth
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
        data = np.empty((len(samples), 5), dtype=np.float32)
        data[:, :3] = samples[:, :3]
        data[:, 3:] = normal
        return self.test(data)

    def test(self, packed: np.ndarray) -> np.ndarray:
        """:meth:`visible` of samples packed as float32 rows ``x, y, z, normal x, normal y``."""
        import moderngl

        n = len(packed)
        if n == 0:
            return np.zeros(0, dtype=bool)
        vbo, out, vao = self._reserve(n)
        vbo.write(np.ascontiguousarray(packed, dtype=np.float32))
        prog = self.program
        self.depth.use(location=_DEPTH_UNIT)
        prog["u_depth"].value = _DEPTH_UNIT
        prog["u_size"].value = (self.shape[1], self.shape[0])
        vao.transform(out, mode=moderngl.POINTS, vertices=n)
        return np.frombuffer(out.read(size=4 * n), dtype=np.float32) > 0.5

    def _reserve(self, n: int) -> tuple[moderngl.Buffer, moderngl.Buffer, moderngl.VertexArray]:
        """Buffers for at least ``n`` samples, grown by doubling."""
        if self._buffers is None or n > self._capacity:
            self.release()
            capacity = max(n, 4096, 2 * self._capacity)
            ctx = self.ctx
            vbo = ctx.buffer(reserve=20 * capacity, dynamic=True)
            out = ctx.buffer(reserve=4 * capacity, dynamic=True)
            vao = ctx.vertex_array(self.program, [(vbo, "3f 2f", "in_sample", "in_normal")])
            self._buffers, self._capacity = (vbo, out, vao), capacity
        return self._buffers

    def release(self) -> None:
        """Free the probe's buffers (it can still be used: they are made again)."""
        if self._buffers is not None:
            vbo, out, vao = self._buffers
            vao.release()
            vbo.release()
            out.release()
            self._buffers = None
