"""The threshold tone for surface coordinates, sampled ahead at a ladder of darknesses.

On screen coordinates at stroke scale 1 every pixel reads one texel centre,
so one fetch of the threshold map is exact.  Surface coordinates never land
on texel centres: a pixel needs the threshold tone *filtered* (bilinear
within a level, blended between levels, anisotropic on GPUs), and filtering
the thresholds before thresholding shifts the tone (a stroke's texel
averaged with the paper beside it turns on late: the face-on quad drew 0.18
for a wanted 0.24, and strokes broke into speckle).  Filtering after
thresholding is exact but costs four texel reads per level in the shader
(llvmpipe: about 2.1x a Lambert frame against 1.5x).

So the tone is drawn ahead: for ``n`` darknesses ``D_j`` up to the darkest
tone, every level of the pack is thresholded at ``D_j`` by the tone
construction's own CPU reference (:func:`tamgen.threshold.render_level`),
and the ``n`` images of a level are stacked into one tall texture (slice
``j`` in rows ``j * size`` to ``(j + 1) * size``), whose mip level ``m`` is
exactly the stack of level ``m``'s slices.  The shader then reads the
result with GL's own filter (trilinear, anisotropic where the GPU offers it):
one fetch, filtered after thresholding.  Between two slices it either takes
the nearer (the fast setting: one fetch) or blends the two (two fetches).
Neighbouring slices differ by a few strokes, so the filter's reach across a
slice's top or bottom row into the next slice changes nothing visible.

A texture edge is limited, so the stack is at most :data:`MAX_EDGE` texels
tall: a 256 px pack gets 32 slices, a 1024 px pack 8.  That edge is what
SwiftShader's and many phones' WebGL2 offer (desktop GL gives 16384), so the
previewer, the web viewer and three.js draw the same ladder.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import moderngl

    from tamgen.threshold import ThresholdMap

SLICES = 64              # most slices (a step of 1/80 at darkest 0.8)
MIN_SLICES = 8
MAX_EDGE = 8192          # tallest stack, on every renderer (see the module docstring)


@dataclass(frozen=True)
class ToneSlices:
    """The threshold tone of every level at ``darkness`` (see the module docstring).

    Attributes
    ----------
    darkness : ndarray float64 (n,)
        The darkness of each slice, increasing, the last the darkest tone's.
    levels : list of ndarray
        ``uint8`` (n * size_m, size_m) per level, finest first, in GL row order
        (slice 0's bottom row first); 255 = paper.
    """

    darkness: np.ndarray
    levels: list[np.ndarray]

    @property
    def n(self) -> int:
        return len(self.darkness)


def slice_count(size0: int, max_texture: int = MAX_EDGE) -> int:
    """How many slices a pack of ``size0`` px gets (a texture edge of at most
    ``max_texture``, never more than :data:`MAX_EDGE`)."""
    edge = min(int(max_texture), MAX_EDGE)
    return max(MIN_SLICES, min(SLICES, edge // max(int(size0), 1)))


def tone_slices(tmap: ThresholdMap, darkest: float, n: int, ramp: float) -> ToneSlices:
    """Threshold every level of ``tmap`` at ``n`` darknesses up to ``darkest``.

    Parameters
    ----------
    tmap : tamgen.threshold.ThresholdMap
        Not modified.
    darkest : float
        The darkest tone's measured darkness (the last slice).
    n : int
        Slices.
    ramp : float
        The soft ramp's width the shader uses (``u_tam_ramp``).
    """
    from tamgen.threshold import render_level

    darkness = np.linspace(float(darkest) / n, float(darkest), n)
    levels = []
    for thresholds, ink in zip(tmap.levels, tmap.ink, strict=True):
        rows = [np.round(255.0 * (1.0 - render_level(thresholds, ink, float(d), ramp)))
                .astype(np.uint8)[::-1] for d in darkness]
        levels.append(np.ascontiguousarray(np.concatenate(rows, axis=0)))
    return ToneSlices(darkness=darkness, levels=levels)


def upload_slices(ctx: moderngl.Context, slices: ToneSlices) -> moderngl.Texture:
    """The slices as one R8 texture whose mip chain is the pack's levels (REPEAT across,
    clamped along the stack)."""
    import moderngl

    size0 = int(slices.levels[0].shape[1])
    tex = ctx.texture((size0, slices.n * size0), 1, data=slices.levels[0].tobytes())
    tex.build_mipmaps(base=0, max_level=len(slices.levels) - 1)  # allocate the chain
    for m, level in enumerate(slices.levels):
        tex.write(level.tobytes(), level=m)
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x, tex.repeat_y = True, False
    return tex


class SliceTexture:
    """Tone slices on the GPU, with what the shader needs to read them.

    Parameters
    ----------
    ctx : moderngl.Context
    slices : ToneSlices
    """

    def __init__(self, ctx: moderngl.Context, slices: ToneSlices) -> None:
        self.texture = upload_slices(ctx, slices)
        self.n = slices.n
        self.darkest = float(slices.darkness[-1])

    def use(self, programs, unit: int) -> None:
        """Bind the texture to ``unit`` and set the uniforms of ``programs``."""
        self.texture.use(location=unit)
        for name, value in (("u_tone_slices", unit), ("u_slices", float(self.n)),
                            ("u_slice_darkness", self.darkest)):
            if name in programs:
                programs[name].value = value

    @property
    def anisotropy(self) -> float:
        return float(self.texture.anisotropy)

    @anisotropy.setter
    def anisotropy(self, value: float) -> None:
        self.texture.anisotropy = float(value)

    def release(self) -> None:
        self.texture.release()


__all__ = ["MAX_EDGE", "SLICES", "SliceTexture", "ToneSlices", "slice_count", "tone_slices",
           "upload_slices"]
