"""Tone reproduction, threshold TAMs and texture modulation, checked on rendered pixels."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tamgen
from tamgen.bundled import resolve_pack
from tamgen.errors import PackError

INTENSITIES = (1.0, 0.87, 0.64, 0.5, 0.34, 0.17)
FRAME = 320


def load_bundled(name):
    return tamgen.load_pack(resolve_pack(name))


def face_on_quad(colors=None, texture=None):
    """A square facing the camera, filling the frame at zoom 2.4."""
    import trimesh

    verts = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    faces = [[0, 1, 2], [0, 2, 3]]
    if texture is not None:
        from PIL import Image
        from trimesh.visual import TextureVisuals
        from trimesh.visual.material import SimpleMaterial

        uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float64)
        visual = TextureVisuals(uv=uv, material=SimpleMaterial(image=Image.fromarray(texture)))
        return trimesh.Trimesh(vertices=verts, faces=faces, visual=visual, process=False)
    return trimesh.Trimesh(vertices=verts, faces=faces, vertex_colors=colors, process=False)


def quad_scene(pack, tone, mesh=None):
    from tamgen.render import Scene

    scene = Scene(FRAME, FRAME)
    scene.set_mesh(face_on_quad() if mesh is None else mesh)
    scene.set_pack(pack)
    scene.rotation, scene.zoom, scene.ambient = (0.0, 0.0), 2.4, 0.0
    scene.silhouettes = False
    scene.tone = tone
    return scene


def lit(scene, intensity):
    """Light the face-on quad at ``intensity`` (a light from the viewer, raised)."""
    scene.light = (0.0, math.degrees(math.acos(intensity)))
    return scene.render()


def window(image, tile):
    """Luminance (0..1) of a whole number of tiles in the middle of the frame."""
    n = (FRAME - 32) // tile * tile
    lo = (FRAME - n) // 2
    return image[lo:lo + n, lo:lo + n].astype(np.float64).mean(axis=2) / 255.0


def darkest_tone(pack):
    from tamgen.tone_map import measured_tones

    return float(measured_tones(pack)[-1])


@pytest.fixture(scope="module")
def uneven_pack():
    # Uneven targets: a tone index mapping would render the wrong darkness.
    return tamgen.generate("ink", seed=5, overrides={"size": 64, "min_size": 8, "candidates": 32,
                                                     "targets": [0.05, 0.12, 0.45, 0.7]})


@pytest.mark.parametrize("tone", ["blend", "threshold"])
@pytest.mark.parametrize("which", ["pencil", "ink", "uneven"])
def test_mean_darkness_follows_the_measured_tones(tone, which, uneven_pack):
    pack = uneven_pack if which == "uneven" else load_bundled(which)
    scene = quad_scene(pack, tone)
    darkest = darkest_tone(pack)
    for intensity in INTENSITIES:
        lum = window(lit(scene, intensity), pack.sizes[0])
        want = (1.0 - intensity) * darkest
        assert abs((1.0 - lum.mean()) - want) <= 0.03, (intensity, 1.0 - lum.mean(), want)
    # Fully lit is blank paper: highlights reach white.
    assert window(lit(scene, 1.0), pack.sizes[0]).min() == 1.0
    scene.release()


def test_threshold_strokes_are_crisp_where_blend_ghosts():
    from tamgen.tone_map import measured_tones

    pack = load_bundled("ink")
    tones = measured_tones(pack)
    # Halfway between tones 2 and 3: blend shows tone 3's strokes as grey ghosts.
    intensity = 1.0 - 0.5 * (tones[2] + tones[3]) / tones[-1]
    grey, dark = {}, {}
    for tone in ("blend", "threshold"):
        scene = quad_scene(pack, tone)
        lum = window(lit(scene, intensity), pack.sizes[0])
        grey[tone] = float(((lum > 0.25) & (lum < 0.75)).mean())
        dark[tone] = 1.0 - float(lum.mean())
        scene.release()
    assert abs(dark["threshold"] - dark["blend"]) <= 0.03, dark
    assert grey["threshold"] <= 0.5 * grey["blend"], grey


def test_contrast_darkens_mid_tones_and_keeps_highlights_white():
    pack = load_bundled("ink")
    scene = quad_scene(pack, "threshold")
    scene.contrast = 2.0
    lum = window(lit(scene, 0.5), pack.sizes[0])
    want = (1.0 - 0.5 ** 2.0) * darkest_tone(pack)
    assert abs((1.0 - lum.mean()) - want) <= 0.03
    assert window(lit(scene, 1.0), pack.sizes[0]).min() == 1.0
    scene.release()


@pytest.mark.parametrize("tone", ["blend", "threshold"])
def test_vertex_colours_darken_the_tone_unless_turned_off(tone):
    pack = load_bundled("ink")
    white = quad_scene(pack, tone)
    grey = quad_scene(pack, tone, face_on_quad(colors=np.full((4, 4), [128, 128, 128, 255])))
    lum_white = window(lit(white, 1.0), pack.sizes[0])
    lum_grey = window(lit(grey, 1.0), pack.sizes[0])
    # Lightness 128/255 under full light: the darkness of intensity 0.5.
    want = (1.0 - 128 / 255) * darkest_tone(pack)
    assert lum_white.mean() == 1.0
    assert abs((1.0 - lum_grey.mean()) - want) <= 0.03
    grey.texture_tone = False
    assert window(lit(grey, 1.0), pack.sizes[0]).mean() == 1.0
    white.release()
    grey.release()


def test_a_base_colour_texture_is_hatched_per_pixel():
    pack = load_bundled("ink")
    texture = np.full((64, 64, 3), 255, dtype=np.uint8)
    texture[:, :32] = 40  # left half dark
    scene = quad_scene(pack, "threshold", face_on_quad(texture=texture))
    assert scene.mesh.base_color is not None
    image = lit(scene, 1.0)
    lum = image.astype(np.float64).mean(axis=2) / 255.0
    left, right = lum[60:260, 60:150], lum[60:260, 170:260]
    assert right.mean() == 1.0  # white texture, full light: paper
    assert 1.0 - left.mean() > 0.5 * darkest_tone(pack)
    scene.release()


def non_nesting_pack():
    pack = load_bundled("ink")
    images = [list(levels) for levels in pack.images]
    images[3][1] = np.full_like(images[3][1], 255)  # tone 3 lighter than tone 2 at level 1
    return tamgen.Pack(images=images, manifest=dict(pack.manifest))


def test_a_pack_that_does_not_nest_is_refused_naming_the_tone_pair():
    from tamgen.threshold import derive_threshold

    with pytest.raises(PackError, match=r"tones 2 and 3 do not nest .*level 1"):
        derive_threshold(non_nesting_pack())


def run(capsys, *args):
    from tamgen.cli import main

    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


def test_render_refuses_a_non_nesting_pack_in_threshold_mode_in_one_line(capsys, tmp_path):
    pack_dir = tamgen.write_pack(non_nesting_pack(), tmp_path / "bad")
    out = tmp_path / "x.png"
    code, _, err = run(capsys, "render", "cross", "--tam", str(pack_dir), "--size", "64x64",
                       "-o", str(out))
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "tones 2 and 3 do not nest" in lines[0], err
    assert not out.exists()
    # Blend mode does not need nesting.
    code, _, err = run(capsys, "render", "cross", "--tam", str(pack_dir), "--size", "64x64",
                       "--tone", "blend", "-o", str(out), "-q")
    assert code == 0, err


def test_threshold_map_reproduces_every_darkness_and_is_deterministic():
    from tamgen.threshold import derive_threshold, render_level

    pack = load_bundled("ink")
    first, second = derive_threshold(pack), derive_threshold(pack)
    for m, size in enumerate(pack.sizes):
        a, ink = first.levels[m], first.ink[m]
        assert a.dtype == np.float32 and a.shape == (size, size)
        assert np.array_equal(a, second.levels[m]) and np.array_equal(ink, second.ink[m])
        darkest = float(pack.darkness(pack.n_tones - 1, m).mean())
        for d in (0.05, 0.1, 0.37, 0.6, darkest - 0.02):
            assert abs(float(render_level(a, ink, d).mean()) - d) <= 2e-3, (m, d)
        # Unlit, it is the darkest tone itself (the ramp's last half-width aside).
        assert abs(float(render_level(a, ink, darkest).mean()) - darkest) <= 0.005
    # At a tone's own darkness, the ink drawn lies on that tone's strokes.
    for t in (1, 3, 5):
        d = float(pack.darkness(t, 0).mean())
        drawn = render_level(first.levels[0], first.ink[0], d)
        on_strokes = drawn[pack.darkness(t, 0) > 0.1].sum() / drawn.sum()
        assert on_strokes > 0.9, (t, on_strokes)


def test_the_threshold_map_is_cached_by_content_and_recomputed_when_corrupt():
    from tamgen import cache
    from tamgen.threshold import VERSION, cached_threshold, derive_threshold

    pack = load_bundled("pencil")
    fresh = derive_threshold(pack)
    first = cached_threshold(pack)
    entries = [p for p in cache.entries() if p.name.startswith(cache.cache_key(
        "threshold", VERSION, {f"t{t}m{m}": img for t, lv in enumerate(pack.images)
                           for m, img in enumerate(lv)}, {}))]
    assert len(entries) == 1
    again = cached_threshold(pack)
    for a, b, c in zip(fresh.levels, first.levels, again.levels):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    entries[0].write_bytes(b"not an npz")  # corrupt: recomputed, never trusted
    assert np.array_equal(cached_threshold(pack).levels[0], fresh.levels[0])
    # Another pack (one image changed) gets its own entry.
    images = [list(lv) for lv in pack.images]
    images[5][0] = np.minimum(images[5][0], 100).astype(np.uint8)
    other = cached_threshold(tamgen.Pack(images=images))
    assert not np.array_equal(other.levels[0], fresh.levels[0])


@pytest.mark.parametrize("stroke_scale", [0.7, 1.5])
def test_threshold_tone_holds_between_levels_and_magnified(stroke_scale):
    # Off one texel per pixel the shader filters the thresholded texels, not the
    # thresholds (which would shift the tone by up to 0.1 between two levels).
    pack = load_bundled("ink")
    scene = quad_scene(pack, "threshold")
    scene.stroke_scale = stroke_scale
    assert not scene.sketch.threshold_reads_one_texel(scene.width, scene.height, scene.zoom)
    darkest = darkest_tone(pack)
    for intensity in (0.87, 0.5, 0.17):
        lum = lit(scene, intensity)[16:-16, 16:-16].astype(np.float64).mean(axis=2) / 255.0
        assert abs((1.0 - lum.mean()) - (1.0 - intensity) * darkest) <= 0.03, intensity
    scene.release()
