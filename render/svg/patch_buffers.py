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
from ..surface.layers import fray
from .frame_buffers import TILE, tiles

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
    face : ndarray int32 (H, W)
        Visible face of ``smap.mesh``, -1 over the background.
    patch : ndarray int32 (H, W)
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
    frayed = fray(smap.distance, smap.patch, mesh.positions[mesh.faces])
    distance = ctx.buffer(np.ascontiguousarray(frayed.reshape(-1, 3), np.float32).tobytes())
    face_of = ctx.buffer(np.repeat(np.arange(len(mesh.faces), dtype=np.float32), 3).tobytes())
    face = np.empty((h, w), dtype=np.int32)
    layer = np.empty((h, w), dtype=np.int32)
    tw, th = min(w, TILE), min(h, TILE)
    color = ctx.texture((tw, th), 4, dtype="f4")
    depth = ctx.depth_renderbuffer((tw, th))
    fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
    vao = ctx.vertex_array(prog, [(pos, "3f", "in_position"), (face_of, "1f", "in_face"),
                                  (distance, "3f", "in_distance")])
    try:
        prog["u_mv"].write(camera.gl_matrix(mv))
        prog["u_proj"].write(camera.gl_matrix(proj))
        fbo.use()
        for x0, y0, cw, ch in tiles(w, h, TILE):  # as frame_buffers draws its tiles
            ctx.viewport = (-x0, -(h - y0 - ch), w, h)
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable_only(moderngl.DEPTH_TEST)
            vao.render(moderngl.TRIANGLES, vertices=len(corners))
            rg = np.frombuffer(fbo.read(viewport=(0, 0, cw, ch), components=4, dtype="f4"),
                               dtype=np.float32).reshape(ch, cw, 4)[::-1]
            face[y0:y0 + ch, x0:x0 + cw] = np.rint(rg[:, :, 0]) - 1
            layer[y0:y0 + ch, x0:x0 + cw] = np.rint(rg[:, :, 1])
    finally:
        for obj in (vao, fbo, color, depth, prog, pos, face_of, distance):
            obj.release()
    on = face >= 0
    patch = np.full((h, w), -1, dtype=np.int32)
    patch[on] = smap.patch[face[on], layer[on]]
    return face, patch
