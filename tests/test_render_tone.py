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


@pytest.mark.parametrize("tone", ["blend", "threshold"])
def test_surface_uvs_follow_the_measured_tones(tone):
    """Surface UVs on a face-on plane: the tone map's darkness, as with screen UVs.  The old
    threshold map, fetched filtered on surfaces, blended thresholds before its ramp:
    0.126 where 0.234 was asked, 0.700 where 0.595 was (issue 18)."""
    from surface_meshes import plane
    from tamgen.render.mesh.meshes import prepare

    pack = load_bundled("pencil")
    scene = quad_scene(pack, tone, prepare(plane(), name="plane"))
    scene.uv, scene.zoom = "surface", 1.0
    darkest = darkest_tone(pack)
    for intensity in (0.87, 0.64, 0.34, 0.17):
        grey = lit(scene, intensity).astype(np.float64).mean(axis=2) / 255.0
        middle = grey[FRAME // 2 - 80:FRAME // 2 + 80, FRAME // 2 - 80:FRAME // 2 + 80]
        want = (1.0 - intensity) * darkest
        assert abs((1.0 - middle.mean()) - want) <= 0.03, (intensity, 1.0 - middle.mean(), want)
    scene.release()


def tile_crop(image, tile):
    """Darkness of the tile-sized crop in the middle of the frame."""
    lo = (FRAME - tile) // 2
    return 1.0 - image[lo:lo + tile, lo:lo + tile].astype(np.float64).mean(axis=2) / 255.0


def aligned(crop, darkness):
    """``crop`` shifted onto ``darkness`` (screen UVs: the frame is a shift of the tile)."""
    xc = np.fft.irfft2(np.fft.rfft2(crop - crop.mean()) *
                       np.conj(np.fft.rfft2(darkness - darkness.mean())), s=crop.shape)
    dy, dx = np.unravel_index(int(np.argmax(xc)), xc.shape)
    return np.roll(crop, (-dy, -dx), axis=(0, 1))


def lit_at(scene, pack, darkness):
    return lit(scene, 1.0 - darkness / darkest_tone(pack))


def lens_stroke_pack():
    """A pack from a user's tapered, lens-shaped brush (faint tails at both ends)."""
    import tempfile

    from PIL import Image

    w, h = 300, 24
    x = (np.arange(w) + 0.5) / w
    half = 0.5 * (h - 4) * np.sin(np.pi * x) ** 0.8
    y = np.abs(np.arange(h)[:, None] + 0.5 - h / 2)
    cover = np.clip(half[None, :] - y + 0.5, 0.0, 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        path = f"{tmp}/lens.png"
        Image.fromarray(np.rint(255 * (1.0 - 0.9 * cover)).astype(np.uint8)).save(path)
        return tamgen.generate("pencil", seed=2, overrides={
            "style": "image", "stroke_image": path, "size": 128, "min_size": 8,
            "candidates": 16})


@pytest.fixture(scope="module")
def lens_pack():
    return lens_stroke_pack()


@pytest.mark.parametrize("tone", ["threshold", "blend"])
@pytest.mark.parametrize("which", ["pencil", "ink", "uneven", "lens"])
def test_at_every_tone_of_the_pack_the_frame_is_that_tones_image(tone, which, uneven_pack,
                                                                 lens_pack):
    pack = {"uneven": uneven_pack, "lens": lens_pack}.get(which) or load_bundled(which)
    from tamgen.tone_map import measured_tones

    scene = quad_scene(pack, tone)
    for t, darkness in enumerate(measured_tones(pack)):
        image = 1.0 - pack.images[t][0] / 255.0
        crop = aligned(tile_crop(lit_at(scene, pack, darkness), pack.sizes[0]), image)
        assert np.abs(crop - image).mean() <= 0.002, (t, np.abs(crop - image).mean())
        assert np.corrcoef(crop.ravel(), image.ravel())[0, 1] >= 0.999, t
    scene.release()


@pytest.mark.parametrize("tone", ["threshold", "blend"])
def test_strokes_at_half_size_draw_the_packs_own_next_level(tone):
    # At stroke scale 0.5 every pixel reads one texel of level 1 at its centre: the
    # frame is level 1's image at each tone, and between tones its strokes switch
    # (the coarse levels of the array texture are the pack's own).
    from tamgen.tone_map import measured_tones

    pack = load_bundled("pencil")
    scene = quad_scene(pack, tone)
    scene.stroke_scale = 0.5
    for t, darkness in enumerate(measured_tones(pack)):
        image = 1.0 - pack.images[t][1] / 255.0
        crop = aligned(tile_crop(lit_at(scene, pack, darkness), pack.sizes[1]), image)
        assert np.abs(crop - image).mean() <= 0.002, (t, np.abs(crop - image).mean())
    scene.release()


def test_tapered_tails_keep_their_own_grey(lens_pack):
    # The brush's faint tails and soft edges: at each tone drawn at the tone's own
    # darkness, not switched off, nor inked at the darkest tone's.
    from tamgen.tone_map import measured_tones

    scene = quad_scene(lens_pack, "threshold")
    for t in (1, 3, 5):
        image = 1.0 - lens_pack.images[t][0] / 255.0
        crop = aligned(tile_crop(lit_at(scene, lens_pack, measured_tones(lens_pack)[t]),
                                 lens_pack.sizes[0]), image)
        faint = (image > 0.04) & (image < 0.3)
        assert faint.mean() > 0.01, t  # the pack has such texels
        assert np.abs(crop[faint] - image[faint]).max() <= 2.5 / 255, t
    scene.release()


def test_between_two_tones_only_whole_strokes_of_the_darker_tone_change():
    from tamgen.threshold import cached_threshold
    from tamgen.tone_map import measured_tones

    pack = load_bundled("ink")
    tones = measured_tones(pack)
    spans = cached_threshold(pack).spans[0][3]  # interval from tone 2 to tone 3
    lighter, darker = (1.0 - pack.images[t][0] / 255.0 for t in (2, 3))
    own_grey = 0.5 * sum(float(((d > 0.25) & (d < 0.75)).mean()) for d in (lighter, darker))
    grey = {}
    for mode in ("threshold", "blend"):
        scene = quad_scene(pack, mode)
        for f in (0.25, 0.5, 0.75):
            want = tones[2] + f * (tones[3] - tones[2])
            crop = aligned(tile_crop(lit_at(scene, pack, want), pack.sizes[0]), darker)
            assert abs(crop.mean() - want) <= 0.003, (mode, f)
            if mode == "threshold":
                # Each pixel is the lighter or the darker tone's: strokes switch whole,
                # one of them part way (the one whose span holds f).
                either = np.minimum(np.abs(crop - lighter), np.abs(crop - darker)) <= 1.5 / 255
                partly = {tuple(v) for v in spans[~either]}
                assert len(partly) <= 1 and either.mean() >= 0.98, (f, partly, either.mean())
                changed = np.abs(crop - lighter) > 1.5 / 255
                assert 0.9 * f < (crop - lighter)[changed].sum() / (darker - lighter).sum() \
                    < 1.1 * f
            if f == 0.5:
                grey[mode] = float(((crop > 0.25) & (crop < 0.75)).mean()) / own_grey
        scene.release()
    # The bar, and the blend's half-grey ghosts.
    assert grey["threshold"] <= 1.25 and grey["blend"] > grey["threshold"], grey


def test_a_1024_px_pack_switches_one_stroke_at_a_time():
    # The old threshold map's fixed 0.03 ramp spanned dozens of a 1024 px tile's
    # strokes at once: grey strokes between tones.  Each stroke now ramps over its
    # own span, which the interval's strokes tile.
    from tamgen.threshold import cached_threshold, stroke_on

    size = 1024
    pack = tamgen.generate("ink", seed=4, overrides={"size": size, "min_size": 256,
                                                      "candidates": 4})
    tmap = cached_threshold(pack)
    assert sum(tmap.strokes[0]) > 1000
    for k in range(pack.n_tones):
        spans = tmap.spans[0][k].reshape(-1, 2).astype(np.float64) / 65535
        table = np.unique(spans, axis=0)
        table = table[table[:, 1] > table[:, 0]]
        for f in np.linspace(0.03, 0.97, 17):
            partly = stroke_on(table[:, 0], table[:, 1], f)
            assert np.count_nonzero((partly > 0) & (partly < 1)) <= 1, (k, f)
    # And drawn: at the midpoint of two tones, no more grey than the tones' own.
    from tamgen.render import Scene

    from tamgen.tone_map import measured_tones

    frame = size + 64
    scene = Scene(frame, frame)
    scene.set_mesh(face_on_quad())
    scene.set_pack(pack)
    scene.rotation, scene.zoom, scene.ambient, scene.silhouettes = (0.0, 0.0), 2.4, 0.0, False
    tones = measured_tones(pack)
    want = 0.5 * (tones[3] + tones[4])
    scene.light = (0.0, math.degrees(math.acos(1.0 - want / tones[-1])))
    lo = (frame - size) // 2
    lighter, darker = (1.0 - pack.images[t][0] / 255.0 for t in (3, 4))
    crop = aligned(1.0 - scene.render()[lo:lo + size, lo:lo + size].astype(np.float64).mean(
        axis=2) / 255, darker)
    # Every pixel the lighter or the darker tone's but those of one stroke, part way on.
    either = np.minimum(np.abs(crop - lighter), np.abs(crop - darker)) <= 1.5 / 255
    assert len({tuple(v) for v in tmap.spans[0][4][~either]}) <= 1
    assert either.mean() >= 0.995

    def grey_share(d):
        return float(((d > 0.25) & (d < 0.75)).mean())

    assert grey_share(crop) <= 1.25 * 0.5 * (grey_share(lighter) + grey_share(darker))
    assert abs(crop.mean() - want) <= 0.003
    scene.release()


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
        spans = first.spans[m]
        assert spans.dtype == np.uint16 and spans.shape == (pack.n_tones, size, size, 2)
        assert np.array_equal(spans, second.spans[m])
        layers = first.layers(m)
        tones = [0.0] + [float(pack.darkness(t, m).mean()) for t in range(pack.n_tones)]
        for tone in (-0.7, -0.2, 0.0, 0.4, 1.5, 2.0, 3.3, 4.9, 5.0):
            lo = int(np.floor(tone)) + 1
            want = tones[lo] + (tone + 1 - lo) * (tones[min(lo + 1, pack.n_tones)] - tones[lo])
            drawn = 1.0 - render_level(layers, tone)
            # Whole strokes switch: within a stroke's ink of linear (coarse levels hold few).
            assert abs(float(drawn.mean()) - want) <= (2e-3 if size >= 64 else 0.02), (m, tone)
            if tone == round(tone) and tone >= 0:
                assert np.abs(drawn - pack.darkness(int(tone), m)).max() < 1e-6


def test_the_threshold_map_is_cached_by_content_and_recomputed_when_corrupt():
    from tamgen import cache
    from tamgen.threshold import cached_threshold, derive_threshold

    pack = load_bundled("pencil")
    fresh = derive_threshold(pack)
    before = {p.name for p in cache.entries() if p.name.startswith("threshold-")}
    first = cached_threshold(pack)
    entries = [p for p in cache.entries()
               if p.name.startswith("threshold-") and p.name not in before]
    assert len(entries) <= 1  # one new entry (none when an earlier test cached it)
    again = cached_threshold(pack)
    assert first.source == again.source == "strokes" and first.strokes == fresh.strokes
    for a, b, c in zip(fresh.spans, first.spans, again.spans):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    for entry in [p for p in cache.entries() if p.name.startswith("threshold-")]:
        entry.write_bytes(b"not an npz")  # corrupt: recomputed, never trusted
    assert np.array_equal(cached_threshold(pack).spans[0], fresh.spans[0])
    # Another pack (one image changed) gets its own entry.
    images = [list(lv) for lv in pack.images]
    images[5][0] = np.minimum(images[5][0], 100).astype(np.uint8)
    other = cached_threshold(tamgen.Pack(images=images))
    assert not np.array_equal(other.spans[0], fresh.spans[0])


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


def test_hatching_drawn_smaller_than_the_pack_shows_strokes_not_their_ghosts():
    """Screen UVs at 0.575 pixels a texel (level of detail 0.8) read the ink pack's
    levels 0 and 1 in a filtered threshold fetch, blended over the whole octave: the
    strokes level 1 lacks stood as faint grey ghosts between its strokes (38 % of the
    pixels faint, darkness 0.08 to 0.45, against 13 % with level 1 at 0.5 pixels a
    texel).  Blending over the middle half of each octave only shows level 1 there
    (23 %: its texels magnified 1.15 times by the bilinear fetch), at the same tone
    (shaders/tam_levels.glsl)."""
    from tamgen.tone_map import measured_tones

    pack = load_bundled("ink")
    scene = quad_scene(pack, "threshold")
    wanted = float(measured_tones(pack)[1])
    intensity = 1.0 - wanted / darkest_tone(pack)
    faint = {}
    for scale in (0.5, 0.575):
        scene.sketch.stroke_scale = scale
        dark = 1.0 - lit(scene, intensity).astype(np.float64).mean(axis=2) / 255.0
        middle = dark[FRAME // 2 - 100:FRAME // 2 + 100, FRAME // 2 - 100:FRAME // 2 + 100]
        assert abs(middle.mean() - wanted) < 0.03, (scale, middle.mean(), wanted)
        faint[scale] = float(((middle > 0.08) & (middle < 0.45)).mean())
    scene.release()
    # Midway between the two fetches (23 % and 38 % against 13 %).
    assert faint[0.575] < 2.3 * faint[0.5], faint
