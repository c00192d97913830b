"""GPU textures: a pack's tones with its own mip chain, and cartoon ramps."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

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
    levels = _LevelDefiner.of(ctx)
    for k in range(n_tex):
        # GL flips rows relative to numpy; a tile is toroidal, so that is harmless,
        # but flip anyway so a texel read back matches the PNG row for row.
        images = [np.ascontiguousarray(pack_level_rgb(pack, k, m)[::-1])
                  for m in range(pack.n_levels)]
        tex = ctx.texture((size0, size0), TONES_PER_TEXTURE, data=images[0].tobytes())
        if levels is not None:
            tex.use(location=0)
            levels.define(_GL_TEXTURE_2D, images[1:], _GL_RGB, _GL_UNSIGNED_BYTE)
        else:
            # Without the loader, moderngl's only way to allocate the levels that
            # write(level=m) reaches: generate them, then overwrite each one.
            tex.build_mipmaps(base=0, max_level=pack.n_levels - 1)
            for m in range(1, pack.n_levels):
                tex.write(images[m].tobytes(), level=m)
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
    texture, so the pack's coarser levels go in through ``glTexImage3D`` from the
    context's own loader (:class:`_LevelDefiner`); a context without one keeps
    GL's generated levels (averaged: right at the pack's tones, blurred between them).
    """
    import moderngl

    def texels(m: int) -> np.ndarray:
        # Rows flipped per layer, as upload_pack flips them.
        return np.ascontiguousarray(tmap.layers(m)[:, ::-1])

    size0, layers, levels = tmap.sizes[0], tmap.n_tones, len(tmap.sizes)
    tex = ctx.texture_array((size0, size0, layers), 4, data=texels(0).tobytes(), dtype="nu2")
    definer = _LevelDefiner.of(ctx)
    if definer is not None:
        tex.use(location=0)
        definer.define(_GL_TEXTURE_2D_ARRAY, [texels(m) for m in range(1, levels)], _GL_RGBA,
                       _GL_UNSIGNED_SHORT)
    else:
        tex.build_mipmaps(base=0, max_level=levels - 1)
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = tex.repeat_y = True
    return tex


class _LevelDefiner:
    """Defines a texture's mip levels one by one, each with its own image (raw GL).

    moderngl allocates levels only through ``build_mipmaps`` (``glGenerateMipmap``),
    and on llvmpipe that compiles a blit shader for each texture format in each
    process: 0.15 s a format, 0.3 s of a warm ``tamgen render`` for levels that
    are overwritten at once.  ``glTexImage2D``/``3D`` allocate and fill a level in
    one call instead.  moderngl does not learn of the levels (its ``read`` and
    ``write`` still refuse ``level > 0``: :func:`read_level` reads them through
    GL too); GL samples them like any other.
    """

    def __init__(self, functions: dict[str, Any]):
        self.gl = functions

    @classmethod
    def of(cls, ctx: moderngl.Context) -> _LevelDefiner | None:
        """The definer for ``ctx``, or None when its loader lacks an entry point."""
        import ctypes

        from ..gl.context import gl_function

        uint, sint, ptr = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
        signatures = {
            "glTexImage2D": (uint, sint, sint, sint, sint, sint, uint, uint, ptr),
            "glTexImage3D": (uint, sint, sint, sint, sint, sint, sint, uint, uint, ptr),
            "glTexParameteri": (uint, uint, sint),
            "glGetTexLevelParameteriv": (uint, sint, uint, ptr),
            "glPixelStorei": (uint, sint),
            "glBindBuffer": (uint, uint),
        }
        functions = {name: gl_function(ctx, name, args) for name, args in signatures.items()}
        return None if None in functions.values() else cls(functions)

    def define(self, target: int, images: list[np.ndarray], fmt: int, gl_type: int) -> None:
        """Levels ``1 ..`` of the texture bound to ``target``: ``images[m - 1]``.

        Each image is C-contiguous, ``(size, size, channels)`` for a 2D texture or
        ``(layers, size, size, channels)`` for an array; level 0 is already there
        and sets the internal format.  The base and maximum level then bound the
        chain to these levels, so GL never samples below the coarsest.
        """
        import ctypes

        gl = self.gl
        internal = ctypes.c_int(0)
        gl["glGetTexLevelParameteriv"](target, 0, _GL_TEXTURE_INTERNAL_FORMAT,
                                       ctypes.addressof(internal))
        gl["glBindBuffer"](_GL_PIXEL_UNPACK_BUFFER, 0)
        gl["glPixelStorei"](_GL_UNPACK_ALIGNMENT, 1)
        for m, image in enumerate(images, start=1):
            data = image.ctypes.data
            if target == _GL_TEXTURE_2D_ARRAY:
                layers, size = image.shape[0], image.shape[1]
                gl["glTexImage3D"](target, m, internal.value, size, size, layers, 0, fmt,
                                   gl_type, data)
            else:
                size = image.shape[0]
                gl["glTexImage2D"](target, m, internal.value, size, size, 0, fmt, gl_type,
                                   data)
        gl["glTexParameteri"](target, _GL_TEXTURE_BASE_LEVEL, 0)
        gl["glTexParameteri"](target, _GL_TEXTURE_MAX_LEVEL, len(images))


_GL_TEXTURE_2D = 0x0DE1
_GL_TEXTURE_2D_ARRAY = 0x8C1A
_GL_TEXTURE_BASE_LEVEL = 0x813C
_GL_TEXTURE_MAX_LEVEL = 0x813D
_GL_TEXTURE_INTERNAL_FORMAT = 0x1003
_GL_PIXEL_UNPACK_BUFFER = 0x88EC
_GL_PIXEL_PACK_BUFFER = 0x88EB
_GL_UNPACK_ALIGNMENT = 0x0CF5
_GL_PACK_ALIGNMENT = 0x0D05
_GL_RGB = 0x1907
_GL_RGBA = 0x1908
_GL_UNSIGNED_BYTE = 0x1401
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
    """Read back one mip level of a TAM texture as (size, size, 3) uint8, numpy row order.

    Through ``glGetTexImage``: moderngl reads only the levels it made itself
    (see :class:`_LevelDefiner`).
    """
    import ctypes

    from ..gl.context import gl_function

    w = max(1, tex.width >> level)
    h = max(1, tex.height >> level)
    n = tex.components
    uint, sint, ptr = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
    get_image = gl_function(tex.ctx, "glGetTexImage", (uint, sint, uint, uint, ptr))
    pixel_store = gl_function(tex.ctx, "glPixelStorei", (uint, sint))
    bind_buffer = gl_function(tex.ctx, "glBindBuffer", (uint, uint))
    if None in (get_image, pixel_store, bind_buffer) or n not in (3, 4):
        data = np.frombuffer(tex.read(level=level), dtype=np.uint8).reshape(h, w, n)
        return data[::-1].copy()
    data = np.empty((h, w, n), dtype=np.uint8)
    tex.use(location=0)
    bind_buffer(_GL_PIXEL_PACK_BUFFER, 0)
    pixel_store(_GL_PACK_ALIGNMENT, 1)
    get_image(_GL_TEXTURE_2D, level, _GL_RGB if n == 3 else _GL_RGBA, _GL_UNSIGNED_BYTE,
              data.ctypes.data)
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
