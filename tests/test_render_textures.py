"""The pack on the GPU: its own mip chain, nothing generated, trilinear and wrapping."""

from __future__ import annotations

import numpy as np
import pytest
from test_render_helpers import constant_pack, luminance, sphere, synthetic_pack


@pytest.fixture(scope="module")
def ctx():
    from tamgen.render.gl.context import offscreen_context

    return offscreen_context()


@pytest.mark.parametrize("n_tones", [3, 6, 7])
def test_every_level_on_the_gpu_is_the_packs_own(ctx, n_tones):
    from tamgen.render.materials.textures import read_level, upload_pack

    pack = synthetic_pack(n_tones=n_tones, size=64, n_levels=4, seed=n_tones)
    gpu = upload_pack(ctx, pack)
    assert len(gpu.textures) == (n_tones + 2) // 3  # Praun: three tones per RGB texture
    for t in range(n_tones):
        for m in range(pack.n_levels):
            level = read_level(gpu.textures[t // 3], m)
            assert level.shape == (64 >> m, 64 >> m, 3)
            assert np.array_equal(level[..., t % 3], pack.images[t][m]), (t, m)
    # A generated (box-filtered) level would differ from the pack's coarser drawing.
    box = pack.images[1][0].reshape(32, 2, 32, 2).mean(axis=(1, 3)).round()
    assert not np.array_equal(read_level(gpu.textures[0], 1)[..., 1], box)
    gpu.release()


def test_texture_state_is_trilinear_and_repeating(ctx):
    import moderngl
    from tamgen.render.materials.textures import upload_pack

    gpu = upload_pack(ctx, synthetic_pack(size=32, n_levels=3))
    for tex in gpu.textures:
        assert tex.filter == (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        assert tex.repeat_x and tex.repeat_y
    gpu.release()


def unlit(sc):
    """Blend mode with no light: every pixel is the darkest tone, a pure texture read-out."""
    sc.tone, sc.light, sc.ambient = "blend", (180.0, 0.0), 0.0


def test_sampling_never_goes_below_the_coarsest_pack_level():
    from tamgen.render import Scene

    # Every level a different flat grey; the coarsest pack level is 8 px, far
    # from a full chain's 1 px. Tiny strokes (very high minification) must read
    # the coarsest pack level: had GL no MAX_LEVEL, the texture would be
    # incomplete (black) or a generated level would show.
    greys = [60, 120, 180, 240]
    sc = Scene(width=96, height=96, samples=0)
    sc.set_mesh(sphere(2))
    sc.set_pack(constant_pack([greys, greys], size=64))
    sc.silhouettes, sc.rotation = False, (0, 0)
    unlit(sc)
    for scale, expect in ((1.0, 60), (0.5, 120), (0.25, 180), (1.0 / 64, 240)):
        sc.stroke_scale = scale
        centre = luminance(sc.render())[40:56, 40:56]
        assert centre.mean() == pytest.approx(expect, abs=3), scale
    sc.release()


def test_a_pack_tile_wraps_seamlessly_across_the_screen():
    from tamgen.render import Scene

    # A tile that is white except for its first column: with REPEAT it shows as
    # evenly spaced lines one tile apart, never a clamped smear.
    size = 16
    img = np.full((size, size), 255, np.uint8)
    img[:, 0] = 0
    import tamgen

    pack = tamgen.Pack(images=[[img, np.full((8, 8), 255, np.uint8)]] * 2)
    sc = Scene(width=128, height=128, samples=0)
    sc.set_mesh(sphere(2))
    sc.set_pack(pack)
    sc.silhouettes, sc.rotation = False, (0, 0)
    unlit(sc)
    sc.ink = "black"
    row = luminance(sc.render())[64, 20:108]
    dark = np.flatnonzero(row < 128)
    assert len(dark) >= 4
    assert set(np.diff(dark)) == {size}
    sc.release()


def test_packs_with_too_many_tones_are_refused(ctx):
    from tamgen.render.errors import RenderError
    from tamgen.render.materials.textures import upload_pack

    with pytest.raises(RenderError, match="at most 24"):
        upload_pack(ctx, constant_pack([[128, 128]] * 25))


@pytest.mark.parametrize("tone", ["blend", "threshold"])
@pytest.mark.parametrize("scale", [1.0, 1.7, 3.0])
def test_level0_shortcut_gives_the_same_pixels_as_trilinear(scale, tone):
    import moderngl
    from tamgen.render import Scene

    sc = Scene(width=128, height=96)
    sc.set_mesh("goblet")
    sc.set_pack(synthetic_pack(size=64, n_levels=4))
    sc.tone = tone
    sc.stroke_scale = scale
    fast = sc.render()

    def texture():
        return (sc.pack_textures().textures[0] if tone == "blend"
                else sc.sketch._threshold_texture(sc.ctx))

    # At exactly one texel per pixel every pixel reads a texel centre: NEAREST.
    mag = moderngl.NEAREST if scale == 1.0 else moderngl.LINEAR
    assert texture().filter == (moderngl.LINEAR, mag)
    # Force trilinear (and LINEAR magnification) for this frame by bypassing the shortcut.
    sc.sketch.tam_filter = lambda s, w, h: (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    assert np.array_equal(sc.render(), fast)
    del sc.sketch.tam_filter
    sc.stroke_scale = 0.5  # minification: the pack's levels are needed, trilinear
    sc.render()
    assert texture().filter == (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    sc.release()


def test_zooming_out_hands_over_to_the_packs_coarser_levels():
    from tamgen.render import Scene

    # Screen-space coordinates scale with the model's distance: twice as far,
    # twice as dense, one level coarser.  Each level is a different flat grey.
    greys = [60, 120, 180, 240]
    sc = Scene(width=128, height=128, samples=0)
    sc.set_mesh(sphere(2))
    sc.set_pack(constant_pack([greys, greys], size=64))
    sc.silhouettes, sc.rotation = False, (0, 0)
    unlit(sc)
    for zoom, expect in ((2.0, 60), (1.0, 60), (0.5, 120), (0.25, 180)):
        sc.zoom = zoom
        centre = luminance(sc.render())[60:68, 60:68]
        assert centre.mean() == pytest.approx(expect, abs=4), zoom
    sc.release()
