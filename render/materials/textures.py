"""GPU textures: a pack's tones with its own mip chain, and cartoon ramps."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tamgen.pack import channel_image

from ..errors import RenderError

if TYPE_CHECKING:
    import moderngl

    from tamgen.pack import Pack
    from tamgen.threshold import ThresholdMap

TONES_PER_TEXTURE = 3  # Praun's layout: three tones in the R, G, B of one texture
MAX_TAM_TEXTURES = 8  # tam_sampling.glsl unrolls up to 8 textures = 24 tones


@dataclass
class PackTextures:
    """A pack on the GPU: tone ``t`` is channel ``t % 3`` of ``textures[t // 3]``."""

    textures: list[moderngl.Texture]
    n_tones: int
    n_levels: int
    tile_px: int

    def release(self) -> None:
        for tex in self.textures:
            tex.release()


def pack_level_rgb(pack: Pack, k: int, level: int) -> np.ndarray:
    """The RGB image of texture ``k`` at ``level``: three tones, unused channels paper."""
    return channel_image(pack, level, TONES_PER_TEXTURE * k, TONES_PER_TEXTURE)


def upload_pack(ctx: moderngl.Context, pack: Pack) -> PackTextures:
    """Upload every tone of ``pack`` with the pack's levels as the explicit mip chain.

    Parameters
    ----------
    ctx : moderngl.Context
    pack : tamgen.Pack
        Not modified.

    Returns
    -------
    PackTextures
    """
    import moderngl

    n_tex = -(-pack.n_tones // TONES_PER_TEXTURE)
    if n_tex > MAX_TAM_TEXTURES:
        most = TONES_PER_TEXTURE * MAX_TAM_TEXTURES
        raise RenderError(f"pack {pack.name} has {pack.n_tones} tones; the previewer draws "
                          f"at most {most}: make it with --tones {most} or fewer, or see "
                          f"every tone in its web export (tamgen export {pack.name} "
                          "--format web)")
    textures = []
    size0 = pack.sizes[0]
    for k in range(n_tex):
        # GL flips rows relative to numpy; a tile is toroidal, so that is harmless,
        # but flip anyway so a texel read back matches the PNG row for row.
        level0 = np.ascontiguousarray(pack_level_rgb(pack, k, 0)[::-1])
        tex = ctx.texture((size0, size0), TONES_PER_TEXTURE, data=level0.tobytes())
        # moderngl only lets write(level=m) reach levels it has allocated, and
        # build_mipmaps is its only way to allocate them; it also sets
        # GL_TEXTURE_BASE_LEVEL/MAX_LEVEL to the pack's levels, so GL never
        # samples below the pack's coarsest tile.  Every generated level is
        # overwritten with the pack's own image right after.
        tex.build_mipmaps(base=0, max_level=pack.n_levels - 1)
        for m in range(pack.n_levels):
            img = np.ascontiguousarray(pack_level_rgb(pack, k, m)[::-1])
            tex.write(img.tobytes(), level=m)
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        tex.repeat_x = True
        tex.repeat_y = True
        textures.append(tex)
    return PackTextures(textures=textures, n_tones=pack.n_tones, n_levels=pack.n_levels,
                        tile_px=size0)


def upload_thresholds(ctx: moderngl.Context, tmap: ThresholdMap) -> moderngl.TextureArray:
    """Upload a threshold map as a 16-bit RGBA array texture, the pack's levels as mip chain.

    Layer ``k`` is interval ``k`` of :func:`tamgen.threshold.tone_layers` (lighter
    tone, darker tone, the stroke's span): one fetch reads all four
    (``shaders/tam_threshold.glsl``).  moderngl writes only level 0 of an array
    texture, so the pack's coarser levels go in through ``glTexSubImage3D``
    from the context's own loader; a context without one keeps GL's generated
    levels (averaged: right at the pack's tones, blurred between them).
    """
    import ctypes

    import moderngl

    from ..gl.context import gl_function

    def texels(m: int) -> np.ndarray:
        # Rows flipped per layer, as upload_pack flips them.
        return np.ascontiguousarray(tmap.layers(m)[:, ::-1])

    size0, layers, levels = tmap.sizes[0], tmap.n_tones, len(tmap.sizes)
    tex = ctx.texture_array((size0, size0, layers), 4, data=texels(0).tobytes(), dtype="nu2")
    tex.build_mipmaps(base=0, max_level=levels - 1)  # allocate; see upload_pack
    uint, sint, ptr = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
    sub_image = gl_function(ctx, "glTexSubImage3D", (uint, sint, sint, sint, sint, sint, sint,
                                                     sint, uint, uint, ptr))
    bind_buffer = gl_function(ctx, "glBindBuffer", (uint, uint))
    if sub_image is not None and levels > 1:
        tex.use(location=0)
        if bind_buffer is not None:
            bind_buffer(_GL_PIXEL_UNPACK_BUFFER, 0)
        for m in range(1, levels):
            data = texels(m)
            size = tmap.sizes[m]
            sub_image(_GL_TEXTURE_2D_ARRAY, m, 0, 0, 0, size, size, layers, _GL_RGBA,
                      _GL_UNSIGNED_SHORT, data.ctypes.data)
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = tex.repeat_y = True
    return tex


_GL_TEXTURE_2D_ARRAY = 0x8C1A
_GL_PIXEL_UNPACK_BUFFER = 0x88EC
_GL_RGBA = 0x1908
_GL_UNSIGNED_SHORT = 0x1403


def upload_base_color(ctx: moderngl.Context, image: np.ndarray) -> moderngl.Texture:
    """Upload a mesh's base-colour texture (H, W, 3) uint8, top row first, with mipmaps."""
    import moderngl

    rgb = np.ascontiguousarray(image[::-1, :, :3], dtype=np.uint8)
    tex = ctx.texture((rgb.shape[1], rgb.shape[0]), 3, data=rgb.tobytes(), alignment=1)
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = tex.repeat_y = True
    return tex


def read_level(tex: moderngl.Texture, level: int) -> np.ndarray:
    """Read back one mip level of a TAM texture as (size, size, 3) uint8, numpy row order."""
    w = max(1, tex.width >> level)
    h = max(1, tex.height >> level)
    n = tex.components
    data = np.frombuffer(tex.read(level=level), dtype=np.uint8).reshape(h, w, n)
    return data[::-1].copy()


def ramp_texture(ctx: moderngl.Context, colors: np.ndarray) -> moderngl.Texture:
    """A ``n x 1`` NEAREST, clamped ramp from ``colors`` (n, 3) uint8, shadow first."""
    import moderngl

    colors = np.ascontiguousarray(colors, dtype=np.uint8).reshape(1, -1, 3)
    tex = ctx.texture((colors.shape[1], 1), 3, data=colors.tobytes())
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.repeat_x = False
    tex.repeat_y = False
    return tex
