"""A frame's per-pixel tone and depth, read back for drawing it in vector form.

The SVG writer clips the pack's strokes against the tone the sketch shader
would blend at every pixel, and the lines against the depth the line pass
tests, so a vector drawing has the PNG's tones and visibility by
construction.  Both come from one single-sampled pass over the scene's mesh
with the scene's own camera and light (``shaders/tone.*``), drawn in tiles of
at most :data:`TILE` pixels a side (the frame's own projection, the viewport
shifted under each tile: the same pixels as one pass), so a print-sized frame
needs its two float arrays and one tile of GPU memory, not a whole frame of
multisampled buffers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .. import camera
from ..errors import RenderError
from ..gl.programs import build_program

if TYPE_CHECKING:
    from ..scene import Scene

TILE = 2048  # pixels a side of one GPU pass


def tiles(width: int, height: int, tile: int):
    """``(x0, y0, w, h)`` of the tiles covering a frame, top row first (image rows)."""
    for y0 in range(0, height, tile):
        for x0 in range(0, width, tile):
            yield x0, y0, min(tile, width - x0), min(tile, height - y0)


@dataclass(frozen=True)
class FrameBuffers:
    """One frame's view and its per-pixel buffers, top row first (as the PNG).

    Attributes
    ----------
    width, height : int
        Frame size in pixels.
    tone : ndarray float32 (height, width)
        Continuous tone index (-1 = paper, 0 = the lightest tone .. n_tones - 1)
        where the mesh is, NaN over the background: the sketch shader's tone
        map, contrast, modulation and per-pixel setting.
    depth : ndarray float32 (height, width) or None
        Window depth (0 = near plane, 1 = far plane / background); None once
        the lines are cut (the SVG writer drops it before hatching).
    mv, proj : ndarray (4, 4)
        The frame's model-view and projection matrices (row-major).
    eye : ndarray (3,)
        The camera position in model space.
    """

    width: int
    height: int
    tone: np.ndarray
    depth: np.ndarray | None
    mv: np.ndarray
    proj: np.ndarray
    eye: np.ndarray


def read_frame_buffers(scene: Scene) -> FrameBuffers:
    """Render ``scene``'s mesh once more as tone and depth and read both back.

    Parameters
    ----------
    scene : Scene
        Its mesh, camera, light, ambient, per-pixel, tone mode, contrast and
        texture-tone settings are used, and its pack's measured tones.  Not modified.

    Returns
    -------
    FrameBuffers
    """
    import moderngl

    from tamgen.tone_map import ToneMap

    mesh, pack = scene.mesh, scene.pack
    if mesh is None or pack is None:
        raise RenderError("the scene needs a mesh and a pack; call set_mesh and set_pack")
    ctx = scene.ctx
    w, h = scene.width, scene.height
    yaw, pitch = (float(v) for v in scene.rotation)
    mv, proj, eye, _ = camera.view_setup(w, h, yaw, pitch, float(scene.zoom))
    mesh = scene.shaded_mesh  # the normals the frame is drawn with, split by the smoothing angle
    base_texture = scene.base_color_texture
    modulate = scene.sketch.modulation(scene.mesh, base_texture)
    prog = build_program(ctx, "tone", {"TAM_TONES": pack.n_tones,
                                       "PER_PIXEL": int(bool(scene.per_pixel)),
                                       "TONE_THRESHOLD": int(scene.tone == "threshold"),
                                       "MODULATE": modulate})
    n = len(mesh.positions)
    arrays = {
        "in_position": (mesh.positions, "3f"),
        "in_normal": (mesh.normals, "3f"),
        "in_color": (mesh.colors if mesh.colors is not None else np.ones((n, 3)), "3f"),
        "in_uv": (mesh.uv if mesh.uv is not None else np.zeros((n, 2)), "2f"),
    }
    buffers = {name: ctx.buffer(np.ascontiguousarray(a, np.float32).tobytes())
               for name, (a, _) in arrays.items() if name in prog}
    index = ctx.buffer(np.ascontiguousarray(mesh.faces, np.uint32).tobytes())
    vao = ctx.vertex_array(prog, [(buf, arrays[name][1], name) for name, buf in buffers.items()],
                           index, index_element_size=4)
    uniforms: dict[str, object] = {
        "u_mv": camera.gl_matrix(mv), "u_proj": camera.gl_matrix(proj),
        "u_normal_matrix": camera.gl_matrix(mv[:3, :3]),
        "u_light": tuple(camera.light_direction(*(float(v) for v in scene.light))),
        "u_ambient": float(scene.ambient),
        **ToneMap.from_pack(pack, float(scene.contrast)).uniforms(),
    }
    tone = np.empty((h, w), dtype=np.float32)
    z = np.empty((h, w), dtype=np.float32)
    tw, th = min(w, TILE), min(h, TILE)
    color = ctx.texture((tw, th), 4, dtype="f4")
    depth = ctx.depth_texture((tw, th))
    fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
    try:
        for name, value in uniforms.items():
            if name in prog:
                if isinstance(value, bytes):
                    prog[name].write(value)
                else:
                    prog[name].value = value
        if base_texture is not None and "u_base_color" in prog:
            base_texture.use(location=0)
            prog["u_base_color"].value = 0
        fbo.use()
        for x0, y0, cw, ch in tiles(w, h, TILE):
            # GL's rows run up: the tile's bottom edge is h - y0 - ch rows above the frame's.
            ctx.viewport = (-x0, -(h - y0 - ch), w, h)
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable_only(moderngl.DEPTH_TEST)
            vao.render(moderngl.TRIANGLES)
            rgba = np.frombuffer(fbo.read(viewport=(0, 0, cw, ch), components=4, dtype="f4"),
                                 dtype=np.float32).reshape(ch, cw, 4)[::-1]
            zt = np.frombuffer(fbo.read(viewport=(0, 0, cw, ch), components=1, attachment=-1,
                                        dtype="f4"), dtype=np.float32).reshape(ch, cw)[::-1]
            tone[y0:y0 + ch, x0:x0 + cw] = np.where(rgba[:, :, 1] > 0.5, rgba[:, :, 0], np.nan)
            z[y0:y0 + ch, x0:x0 + cw] = zt
    finally:
        for obj in (vao, fbo, color, depth, prog, index, *buffers.values()):
            obj.release()
    return FrameBuffers(width=w, height=h, tone=tone, depth=z, mv=mv, proj=proj,
                        eye=np.asarray(eye, dtype=np.float64))
