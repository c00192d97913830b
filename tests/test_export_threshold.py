"""``--format threshold`` and the tone map every exported snippet carries, rendered through EGL."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import tamgen
from tamgen.bundled import resolve_pack
from tamgen.export import export_pack, read_manifest, read_threshold, read_threshold_dds
from tamgen.threshold import derive_threshold, render_level

QUAD = np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4")


@pytest.fixture(scope="module")
def ink_pack():
    return tamgen.load_pack(resolve_pack("ink"))


@pytest.fixture(scope="module")
def export(ink_pack, tmp_path_factory):
    return export_pack(ink_pack, tmp_path_factory.mktemp("e") / "thr", "threshold")


def test_levels_round_trip_at_their_bit_depth(export, ink_pack):
    manifest = read_manifest(export)
    derived = derive_threshold(ink_pack)
    thresholds, ink = read_threshold(export)
    assert [f["bits"] for f in manifest["files"]] == [16, 16, 16, 16, 8, 8]
    for m, (entry, got, want) in enumerate(zip(manifest["files"], thresholds, derived.levels)):
        with Image.open(export / entry["file"]) as im:
            assert im.mode == ("L" if entry["bits"] == 8 else "I;16"), entry
        step = 1.0 / ((1 << entry["bits"]) - 1)
        assert got.shape == want.shape
        assert np.abs(got - want).max() <= 0.5 * step + 1e-6
        # The ink map is the darkest tone, as darkness.
        assert np.array_equal(np.round(ink[m] * 255), 255 - ink_pack.images[-1][m].astype(float))
    # The DDS carries the same levels (8-bit ones widened exactly) plus the padding to 1 px.
    for a, b in zip(thresholds, read_threshold_dds(export)):
        assert np.abs(a - b).max() < 1e-9
    assert manifest["dds"]["mip_levels_in_file"] == 9  # 256 .. 1 px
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


@pytest.mark.parametrize("intensity", [1.0, 0.87, 0.5, 0.17])
def test_threshold_snippet_reproduces_the_measured_tone(export, intensity):
    import moderngl
    from tamgen.render.gl.context import offscreen_context

    ctx = offscreen_context()
    manifest = read_manifest(export)
    snippet = (export / manifest["glsl"]).read_text()
    # The exported files themselves, as an engine would load them.
    with Image.open(export / "threshold_mip0.png") as im:
        texels = np.asarray(im, dtype=np.uint16)
    with Image.open(export / "ink_mip0.png") as im:
        ink_texels = np.asarray(im, dtype=np.uint8)
    size = texels.shape[0]
    tex = ctx.texture((size, size), 1, texels.tobytes(), dtype="nu2")
    ink_tex = ctx.texture((size, size), 1, ink_texels.tobytes())
    for unit, t in enumerate((tex, ink_tex)):
        t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        t.use(unit)
    prog = _program(ctx, snippet, f"""
uniform sampler2D thresholds;
uniform sampler2D ink;
uniform float intensity;
out vec4 color;
void main() {{
    vec2 uv = gl_FragCoord.xy / {float(size)};
    float centre = tamRampCentre(tamDarkness(intensity));
    color = vec4(tamSampleThresholdInk(thresholds, ink, centre, uv));
}}
""")
    prog["thresholds"].value = 0
    prog["ink"].value = 1
    prog["intensity"].value = intensity
    prog["u_tam_tones"].value = manifest["tone_map"]["u_tam_tones"]
    prog["u_tam_contrast"].value = manifest["tone_map"]["u_tam_contrast"]
    prog["u_tam_ramp"].value = manifest["threshold"]["u_tam_ramp"]
    # Texture row i was uploaded from array row i and is drawn at framebuffer row i.
    paper = _draw(ctx, prog, size)
    darkest = manifest["tone_map"]["u_tam_tones"][-1]
    want = (1.0 - intensity) * darkest
    assert 1.0 - paper.mean() == pytest.approx(want, abs=0.005)
    # Pixel for pixel what the CPU reference computes from the exported thresholds.
    thresholds, ink = read_threshold(export)
    ref = 1.0 - render_level(thresholds[0], ink[0], want, manifest["threshold"]["u_tam_ramp"])
    assert np.abs(paper - ref).max() < 2e-3
    tex.release()
    ink_tex.release()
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
