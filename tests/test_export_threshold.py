"""``--format threshold`` and the tone map every exported snippet carries, rendered through EGL."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import tamgen
from tamgen.bundled import resolve_pack
from tamgen.export import export_pack, read_manifest, read_threshold, read_threshold_dds
from tamgen.threshold import cached_threshold, render_level

QUAD = np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4")


@pytest.fixture(scope="module")
def ink_pack():
    return tamgen.load_pack(resolve_pack("ink"))


@pytest.fixture(scope="module")
def export(ink_pack, tmp_path_factory):
    return export_pack(ink_pack, tmp_path_factory.mktemp("e") / "thr", "threshold")


def test_layers_round_trip_in_png_and_dds(export, ink_pack):
    manifest = read_manifest(export)
    derived = cached_threshold(ink_pack)
    layers = read_threshold(export)
    assert [f["bits"] for f in manifest["files"]] == [16] * ink_pack.n_levels
    assert manifest["slices"]["columns"] == ink_pack.n_tones
    for m, got in enumerate(layers):
        assert got.dtype == np.uint16
        assert np.array_equal(got, derived.layers(m)), m
        # R and G are the pack's own tones, widened exactly; layer 0 starts from paper.
        for k in range(ink_pack.n_tones):
            lighter = ink_pack.images[k - 1][m] if k else np.full_like(ink_pack.images[0][m], 255)
            assert np.array_equal(got[k, ..., 0], lighter.astype(np.uint16) * 257)
            assert np.array_equal(got[k, ..., 1], ink_pack.images[k][m].astype(np.uint16) * 257)
    # The DDS carries the same array, plus every layer's padding down to 1 px.
    for a, b in zip(layers, read_threshold_dds(export), strict=True):
        assert np.array_equal(a, b)
    assert manifest["dds"]["mip_levels_in_file"] == 9  # 256 .. 1 px
    assert manifest["dds"]["array_size"] == ink_pack.n_tones
    assert manifest["threshold"]["strokes_from"] == "strokes"
    assert manifest["tone_map"]["u_tam_tones"][-1] == pytest.approx(
        float(ink_pack.darkness(5, 0).mean()), abs=1e-6)


def test_a_pack_that_does_not_nest_is_refused_and_nothing_is_written(ink_pack, tmp_path, capsys):
    from tamgen.cli import main

    images = [list(levels) for levels in ink_pack.images]
    images[4][0] = images[3][0].copy()
    images[4][0][:8] = 255  # tone 4 lighter than tone 3 at level 0
    bad = tamgen.write_pack(tamgen.Pack(images=images), tmp_path / "bad")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["export", str(bad), "--format", "threshold", "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 1
    assert len(err) == 1 and "tones 3 and 4 do not nest" in err[0], err
    assert not out.exists()


def _program(ctx, snippet: str, fragment_body: str):
    vs = "#version 330 core\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n"
    fs = "#version 330 core\n" + snippet + fragment_body
    return ctx.program(vertex_shader=vs, fragment_shader=fs)


def _draw(ctx, prog, size):
    quad = ctx.buffer(QUAD.tobytes())
    vao = ctx.vertex_array(prog, [(quad, "2f", "p")])
    fbo = ctx.simple_framebuffer((size, size), components=4, dtype="f4")
    fbo.use()
    fbo.clear()
    # The shared context keeps whatever state the last Scene left (depth test on).
    ctx.enable_only(0)  # moderngl.NOTHING
    vao.render(mode=5)  # TRIANGLE_STRIP
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(size, size, 4)[..., 0]
    for obj in (vao, quad, fbo):
        obj.release()
    return out


def _upload_layers(ctx, layers: np.ndarray):
    """One level of the exported array as an RGBA16 texture array (NEAREST: one texel a pixel)."""
    import moderngl

    n, size = layers.shape[0], layers.shape[1]
    tex = ctx.texture_array((size, size, n), 4, np.ascontiguousarray(layers).tobytes(),
                            dtype="nu2")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    return tex


@pytest.mark.parametrize("tone", [-1.0, -0.5, 0.0, 1.0, 2.5, 3.0, 3.25, 4.8, 5.0])
def test_threshold_snippet_draws_the_packs_tones_and_whole_strokes_between(export, ink_pack,
                                                                           tone):
    from tamgen.render.gl.context import offscreen_context

    ctx = offscreen_context()
    manifest = read_manifest(export)
    snippet = (export / manifest["glsl"]).read_text()
    # The exported files themselves, as an engine would load them.
    layers = read_threshold(export)[0]
    size = layers.shape[1]
    tex = _upload_layers(ctx, layers)
    tex.use(0)
    prog = _program(ctx, snippet, f"""
uniform sampler2DArray layers;
uniform float tone;
out vec4 color;
void main() {{
    vec2 uv = gl_FragCoord.xy / {float(size)};
    color = vec4(tamSampleTone(layers, tone, uv));
}}
""")
    prog["layers"].value = 0
    prog["tone"].value = tone
    # Texture row i was uploaded from array row i and is drawn at framebuffer row i.
    paper = _draw(ctx, prog, size)
    if tone == round(tone) and tone >= 0:
        # A tone of the pack: its own image, texel for texel.
        assert np.abs(paper - ink_pack.images[int(tone)][0] / 255.0).max() < 1e-3
    # Pixel for pixel what the CPU reference computes from the exported layers.
    assert np.abs(paper - render_level(layers, tone)).max() < 2e-3
    # The mean darkness the tone map asks for at this tone index.
    tones = [0.0, *manifest["tone_map"]["u_tam_tones"]]
    lo = int(np.floor(tone)) + 1
    want = tones[lo] + (tone + 1 - lo) * (tones[min(lo + 1, len(tones) - 1)] - tones[lo])
    assert 1.0 - paper.mean() == pytest.approx(want, abs=0.003)
    tex.release()
    prog.release()


@pytest.mark.parametrize("fmt", ["packed-rgb", "array", "dds", "threshold"])
def test_every_snippet_maps_light_through_the_measured_tones(tmp_path, fmt):
    from tamgen.render.gl.context import offscreen_context

    from tamgen.tone_map import ToneMap

    # Uneven measured tones: an index mapping would put the tones in the wrong place.
    greys = [235, 215, 120, 60]
    pack = tamgen.Pack(images=[[np.full((s, s), g, np.uint8) for s in (4, 2, 1)] for g in greys])
    out = export_pack(pack, tmp_path / fmt, fmt)
    manifest = read_manifest(out)
    tones = manifest["tone_map"]["u_tam_tones"]
    assert tones == pytest.approx([1 - g / 255 for g in greys], abs=1e-6)
    ctx = offscreen_context()
    intensities = np.linspace(0.0, 1.0, 16)
    prog = _program(ctx, (out / manifest["glsl"]).read_text(), f"""
uniform float intensities[16];
out vec4 color;
void main() {{
    int i = int(gl_FragCoord.x) + 4 * int(gl_FragCoord.y);
    color = vec4({'tamDarkness' if fmt == 'threshold' else 'tamTone'}(intensities[i]));
}}
""")
    prog["intensities"].value = tuple(float(v) for v in intensities)
    prog["u_tam_tones"].value = tones
    prog["u_tam_contrast"].value = 1.0
    got = _draw(ctx, prog, 4).ravel()
    tone_map = ToneMap(tuple(tones))
    darkness = tone_map.darkness(intensities)
    want = darkness if fmt == "threshold" else tone_map.tone_index(darkness)
    assert got == pytest.approx(want, abs=1e-4)
    if fmt != "threshold":
        assert got[-1] == pytest.approx(-1.0)  # full light: blank paper, below the lightest tone
    prog.release()


def test_blend_snippets_give_paper_its_share_below_the_lightest_tone(tmp_path):
    from tamgen.render.gl.context import offscreen_context

    from tamgen.export.glsl import PACKED_RGB_NAME

    greys = [200, 150, 100, 50]
    pack = tamgen.Pack(images=[[np.full((s, s), g, np.uint8) for s in (4, 2, 1)] for g in greys])
    out = export_pack(pack, tmp_path / "rgb", "packed-rgb")
    ctx = offscreen_context()
    textures = []
    for k in range(2):
        with Image.open(out / f"tam_rgb{k}_mip0.png") as im:
            textures.append(ctx.texture(im.size, 3, im.tobytes()))
            textures[-1].use(k)
    prog = _program(ctx, (out / PACKED_RGB_NAME).read_text(), """
uniform sampler2D tam[TAM_IMAGES];
uniform float tone;
out vec4 color;
void main() {
    vec3 w[TAM_IMAGES];
    for (int k = 0; k < TAM_IMAGES; ++k) { w[k] = tamWeightsRGB(tone, k); }
    color = vec4(tamSampleRGB(tam, w, vec2(0.5)));
}
""")
    prog["tam"].value = [0, 1]
    for tone, want in ((-1.0, 1.0), (-0.5, 0.5 + 0.5 * 200 / 255), (0.0, 200 / 255),
                       (2.5, 75 / 255)):
        prog["tone"].value = tone
        assert _draw(ctx, prog, 1)[0, 0] == pytest.approx(want, abs=2e-3), tone
    for tex in textures:
        tex.release()
    prog.release()
