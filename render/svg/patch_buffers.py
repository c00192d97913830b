"""Which lapped patch the sketch shader draws at each pixel, read back for vector output.

In surface mode every face carries up to three patch layers, and each pixel
shows the one with the least interpolated (frayed) distance beyond the
nearest patch (shaders/surface_sampling.glsl, render/surface/layers.py).  The
SVG writer maps each patch's strokes onto the surface and keeps them where
their patch is the one drawn, so it needs, per pixel, the visible face and
that layer: one single-sampled pass over the mesh with the frame's camera
(``shaders/surface_patch.*``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import camera
from ..gl.programs import build_program

if TYPE_CHECKING:
    from ..scene import Scene
    from ..surface.mapping import SurfaceMap


def dominant_patch(scene: Scene, smap: SurfaceMap) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel, the visible face and the patch drawn over it (top row first).

    Parameters
    ----------
    scene : Scene
        Its context, frame size and view are used; not modified.
    smap : SurfaceMap
        Its mesh (``smap.mesh``, refined or not) is drawn.

    Returns
    -------
    face : ndarray int64 (H, W)
        Visible face of ``smap.mesh``, -1 over the background.
    patch : ndarray int64 (H, W)
        The patch the sketch shader draws there, -1 over the background.
    """
    import moderngl

    mesh = smap.mesh
    ctx = scene.ctx
    w, h = scene.width, scene.height
    yaw, pitch = (float(v) for v in scene.rotation)
    mv, proj, _, _ = camera.view_setup(w, h, yaw, pitch, float(scene.zoom))
    prog = build_program(ctx, "surface_patch")
    corners = np.asarray(mesh.faces, dtype=np.int64).reshape(-1)
    pos = ctx.buffer(np.ascontiguousarray(mesh.positions[corners], np.float32).tobytes())
    # The frayed distances the sketch shader compares (render/surface/layers.py).
    frayed = smap.drawn_layers()[0]
    distance = ctx.buffer(np.ascontiguousarray(frayed.reshape(-1, 3), np.float32).tobytes())
    face_of = ctx.buffer(np.repeat(np.arange(len(mesh.faces), dtype=np.float32), 3).tobytes())
    color = ctx.texture((w, h), 4, dtype="f4")
    depth = ctx.depth_renderbuffer((w, h))
    fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
    vao = ctx.vertex_array(prog, [(pos, "3f", "in_position"), (face_of, "1f", "in_face"),
                                  (distance, "3f", "in_distance")])
    try:
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable_only(moderngl.DEPTH_TEST)
        prog["u_mv"].write(camera.gl_matrix(mv))
        prog["u_proj"].write(camera.gl_matrix(proj))
        vao.render(moderngl.TRIANGLES, vertices=len(corners))
        rg = np.frombuffer(color.read(), dtype=np.float32).reshape(h, w, 4)[::-1]
    finally:
        for obj in (vao, fbo, color, depth, prog, pos, face_of, distance):
            obj.release()
    face = np.rint(rg[:, :, 0]).astype(np.int64) - 1
    on = face >= 0
    layer = np.rint(rg[:, :, 1]).astype(np.int64)
    patch = np.full((h, w), -1, dtype=np.int64)
    patch[on] = smap.patch[face[on], layer[on]]
    return face, patch
