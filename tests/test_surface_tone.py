"""Surface hatching at the pack's tone (the threshold construction, filtered), the quality
setting, the compact cache."""

from __future__ import annotations

import math

import numpy as np
import pytest

FRAME = (1024, 768)   # the default tiles put one texel on about one pixel here


def _quad():
    import trimesh

    verts = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    return trimesh.Trimesh(vertices=verts, faces=[[0, 1, 2], [0, 2, 3]], process=False)


@pytest.fixture(scope="module")
def quad_scene():
    from tamgen.render import Scene

    s = Scene(*FRAME)
    s.set_mesh(_quad())
    s.rotation, s.zoom, s.ambient = (0.0, 0.0), 1.0, 0.0
    s.silhouettes = False
    s.uv = "surface"
    yield s
    s.release()


def _darkness_at(scene, wanted: float, darkest: float) -> float:
    intensity = 1.0 - wanted / darkest
    scene.light = (0.0, math.degrees(math.acos(intensity)))
    img = scene.render()
    h, w = img.shape[:2]
    crop = img[h // 2 - 200:h // 2 + 200, w // 2 - 200:w // 2 + 200, 0]
    return float(1.0 - crop.mean() / 255.0)


@pytest.mark.parametrize("quality", ["speed", "quality"])
@pytest.mark.parametrize("pack", ["ink", "pencil"])
def test_the_surface_quad_is_drawn_at_every_tone_of_the_pack(quad_scene, pack, quality):
    """A face-on quad with surface coordinates shows each measured tone, and the
    midpoint between two tones, within 0.03.  The previous threshold map filtered
    before thresholding drew it 0.18 dark for a wanted 0.24 (ink, tone 1), and
    0.05 for 0.10; the construction of lighter and darker tone images with
    stroke spans filters exactly at the pack's tones."""
    from tamgen.tone_map import measured_tones

    quad_scene.set_pack(pack)
    quad_scene.tone = "threshold"
    quad_scene.sketch.surface_quality = quality
    tones = [float(t) for t in measured_tones(quad_scene.pack)]
    midpoints = [0.5 * (a + b) for a, b in zip([0.0, *tones[:-1]], tones, strict=True)]
    for wanted in tones + midpoints:
        got = _darkness_at(quad_scene, wanted, tones[-1])
        assert abs(got - wanted) < 0.03, (pack, quality, wanted, got)


def _grain(img) -> tuple[float, float]:
    """(std of darkness, share of pixels darker than 50 %) in the 400 px centre crop."""
    h, w = img.shape[:2]
    dark = 1.0 - img[h // 2 - 200:h // 2 + 200, w // 2 - 200:w // 2 + 200, :3].mean(axis=2) / 255.0
    return float(dark.std()), float((dark > 0.5).mean())


def test_quality_keeps_the_grain_and_width_of_the_packs_strokes(quad_scene):
    """Charts map the pack turned and shifted by fractions of a texel: a bilinear
    fetch averages neighbouring texels there, and the pencil's strokes lose their
    grain and contrast (std of darkness 0.179 against the pack's 0.205 at its
    lightest tone; pixels darker than 50 %: 6.3 % against 9.2 %).  The quality
    setting's cubic keeps them: both within 5 % of the screen-space render, which
    shows the pack's texels as they are."""
    from tamgen.tone_map import measured_tones

    quad_scene.set_pack("pencil")
    quad_scene.tone = "threshold"
    tones = [float(t) for t in measured_tones(quad_scene.pack)]
    for k in (0, 1):
        intensity = 1.0 - tones[k] / tones[-1]
        quad_scene.light = (0.0, math.degrees(math.acos(intensity)))
        figures = {}
        for uv, quality in (("screen", "auto"), ("surface", "speed"), ("surface", "quality")):
            quad_scene.uv, quad_scene.sketch.surface_quality = uv, quality
            figures[uv, quality] = _grain(quad_scene.render())
        quad_scene.uv = "surface"
        (std, dark), (std_speed, dark_speed), (std_quality, dark_quality) = figures.values()
        assert abs(std_quality / std - 1.0) < 0.05, (k, figures)
        assert abs(dark_quality / dark - 1.0) < 0.05, (k, figures)
        # What the speed setting's bilinear fetch loses (so that the test can fail).
        assert std_speed < 0.92 * std and dark_speed < 0.85 * dark, (k, figures)


def _faint_between_levels(scene) -> dict[float, float]:
    """The ink pack at its tone 1 on the face-on quad, at level of detail 1 (zoom 0.5)
    and 0.8 (1.74 pixels a texel): per zoom, the share of the quad's middle pixels
    that are faint (darkness 0.08 to 0.45)."""
    from tamgen.tone_map import measured_tones

    scene.set_pack("ink")
    scene.tone = "threshold"
    scene.sketch.surface_quality = "quality"
    wanted = float(measured_tones(scene.pack)[1])
    darkest = float(measured_tones(scene.pack)[-1])
    scene.light = (0.0, math.degrees(math.acos(1.0 - wanted / darkest)))
    faint = {}
    try:
        for zoom in (0.5, 1.0 / 1.74):
            scene.zoom = zoom
            img = scene.render()
            h, w = img.shape[:2]
            # 200 px inside the quad (343 px wide at zoom 0.5).
            dark = 1.0 - img[h // 2 - 100:h // 2 + 100, w // 2 - 100:w // 2 + 100, 0] / 255.0
            assert abs(dark.mean() - wanted) < 0.03, (zoom, dark.mean(), wanted)
            faint[zoom] = float(((dark > 0.08) & (dark < 0.45)).mean())
    finally:
        scene.zoom = 1.0
    return faint


def test_a_surface_between_two_levels_shows_strokes_not_their_ghosts(quad_scene):
    """Seen at 1.74 pixels a texel (level of detail 0.8), trilinear filtering showed
    the ink pack's level 0 at a fifth of its weight over level 1: the strokes level 1
    lacks stood as grey ghosts over the quad (36 % of its pixels faint, darkness
    0.08 to 0.45, against 21 % at level 0 or 1 alone).  Blending two levels over the
    middle half of each octave only shows level 1 there, at the pack's tone."""
    faint = _faint_between_levels(quad_scene)
    assert faint[1.0 / 1.74] < 1.2 * faint[0.5], faint


def test_the_anisotropic_programs_read_the_blended_level_too(monkeypatch):
    """On a GPU the quality setting filters anisotropically (textureGrad), and GL's
    level was trilinear over the whole octave: ghosted strokes at every slant.  The
    fetches now take the footprint's axes, the minor one set to the major over a
    whole number of samples N, scaled so that GL's level log2(major / N) is the
    blended one.  llvmpipe's anisotropic sampler does not follow textureGrad's
    derivatives, so the programs run here with isotropic textures: at a face-on
    footprint (N = 1) a GPU's filter reads what that reads.  At 1.74 pixels a texel
    the old programs drew 36 % of the quad faint (darkness 0.08 to 0.45), against
    22 % at the pack's level 1 alone."""
    from tamgen.render import Scene
    from tamgen.render.surface import draw

    real = draw.surface_programs
    built = []

    def anisotropic_programs(ctx, defines, **kw):
        built.append(defines)
        return real(ctx, defines, **{**kw, "anisotropic": True})

    monkeypatch.setattr(draw, "surface_programs", anisotropic_programs)
    scene = Scene(*FRAME)
    try:
        scene.set_mesh(_quad())
        scene.rotation, scene.ambient = (0.0, 0.0), 0.0
        scene.silhouettes = False
        scene.uv = "surface"
        faint = _faint_between_levels(scene)
    finally:
        scene.release()
    assert built, "the scene did not build its surface programs through surface_programs"
    assert faint[1.0 / 1.74] < 1.2 * faint[0.5], faint


_FOOTPRINT_PROBE = """
#version 330 core
#define TAM_TONES 6
#define TONE_THRESHOLD 1
#define SURFACE_UV 1
#define SURFACE_QUALITY 1
#define SURFACE_ANISOTROPIC 1
#define SURFACE_LAYERS 1
#include "tone_map.glsl"
#include "tam_levels.glsl"
#include "tam_threshold.glsl"
#include "surface_sampling.glsl"
uniform sampler2D u_footprints;  // per pixel: dx, dy (tiles per pixel)
out vec4 frag;
void main() {
    vec4 d = texelFetch(u_footprints, ivec2(gl_FragCoord.xy), 0);
    SurfaceTaps t = surfaceSharpTaps(vec2(0.3, 0.7), vec2(256.0), d.xy, d.zw);
    frag = vec4(t.dx, t.dy);
}
"""


@pytest.mark.parametrize("anisotropy", [4.0, 16.0])
def test_the_anisotropic_derivatives_put_gl_on_the_blended_level(anisotropy):
    """The footprints of a 64x64 grid of random Jacobians (minification up to 30x,
    anisotropy up to 20x) through surfaceSharpTaps' anisotropic path, read back: GL's
    anisotropic level for the derivatives it hands textureGrad (EXT_texture_filter_
    anisotropic: log2(longer / N), N = min(ceil(longer / shorter), the anisotropy)) is
    the level tamLevelBlend makes of the footprint's own, wherever that lies among the
    pack's levels.  llvmpipe's sampler does not follow these derivatives, so this reads
    the shader's arithmetic, with the extension's formula as the judge."""
    import moderngl
    from tamgen.render.gl.context import offscreen_context
    from tamgen.shaders import preprocess

    rng = np.random.default_rng(5)
    n = 64
    angle = rng.uniform(0.0, np.pi, n * n)
    major = np.exp(rng.uniform(np.log(0.5), np.log(30.0), n * n))
    minor = major / np.exp(rng.uniform(0.0, np.log(20.0), n * n))
    skew = rng.uniform(-1.0, 1.0, n * n)
    # A Jacobian with those singular values: rotate, scale, then shear the screen axes.
    u = np.stack([np.cos(angle), np.sin(angle)], 1)
    v = np.stack([-u[:, 1], u[:, 0]], 1)
    c, s_ = np.cos(skew), np.sin(skew)
    dx = (u * (major * c)[:, None] - v * (minor * s_)[:, None]) / 256.0
    dy = (u * (major * s_)[:, None] + v * (minor * c)[:, None]) / 256.0
    footprints = np.concatenate([dx, dy], 1).astype("f4").reshape(n, n, 4)

    ctx = offscreen_context()
    vs = "#version 330 core\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n"
    prog = ctx.program(vertex_shader=vs, fragment_shader=preprocess(_FOOTPRINT_PROBE))
    prog["u_anisotropy"].value = anisotropy
    prog["u_tam_max_level"].value = 5.0
    prog["u_footprints"].value = 0
    tex = ctx.texture((n, n), 4, footprints.tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.use(0)
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
    vao = ctx.vertex_array(prog, [(quad, "2f", "p")])
    fbo = ctx.simple_framebuffer((n, n), components=4, dtype="f4")
    try:
        fbo.use()
        ctx.enable_only(0)
        vao.render(mode=5)
        out = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(n * n, 4)
    finally:
        for obj in (vao, quad, fbo, tex, prog):
            obj.release()

    jac = np.stack([footprints.reshape(-1, 4)[:, :2], footprints.reshape(-1, 4)[:, 2:]], 2)
    sv = np.linalg.svd(jac.astype(np.float64) * 256.0, compute_uv=False)
    ratio = np.minimum(np.ceil(sv[:, 0] / sv[:, 1] - 1e-3), anisotropy)
    wanted = np.clip(np.log2(sv[:, 0] / ratio), 0.0, 5.0)
    base = np.floor(wanted)
    t = np.clip((wanted - base - 0.25) / 0.5, 0.0, 1.0)
    blended = base + t * t * (3.0 - 2.0 * t)
    px = np.linalg.norm(out[:, :2].astype(np.float64) * 256.0, axis=1)
    py = np.linalg.norm(out[:, 2:].astype(np.float64) * 256.0, axis=1)
    longer, shorter = np.maximum(px, py), np.minimum(px, py)
    samples = np.minimum(np.ceil(longer / shorter - 1e-3), anisotropy)
    gl_level = np.log2(longer / samples)
    inside = (np.log2(sv[:, 0] / ratio) > 0.0) & (np.log2(sv[:, 0] / ratio) < 5.0)
    assert inside.mean() > 0.3
    assert np.array_equal(samples, ratio)                    # the same N samples
    # ... and a whole number of them: an implementation taking N unrounded agrees.
    assert np.allclose(longer / shorter, samples, rtol=1e-3)
    assert np.abs(gl_level - blended)[inside].max() < 1e-3, np.abs(gl_level - blended).max()
    # The longer axis is the footprint's own, scaled with the level.
    assert np.allclose(longer / sv[:, 0], np.exp2(blended - wanted), rtol=1e-3)


def test_the_quality_setting_resolves_by_renderer_and_is_checked():
    from tamgen.render.surface.draw import resolve_quality, software_renderer, surface_anisotropy

    class Ctx:
        def __init__(self, renderer):
            self.info = {"GL_RENDERER": renderer, "GL_MAX_TEXTURE_MAX_ANISOTROPY": 16.0}

    cpu, gpu = Ctx("llvmpipe (LLVM 15.0.6, 256 bits)"), Ctx("NVIDIA GeForce RTX 3060")
    assert software_renderer(cpu) and not software_renderer(gpu)
    # A still image: quality everywhere (a frame's cost is nothing beside the process's).
    assert resolve_quality("auto", cpu) == "quality" and resolve_quality("auto", gpu) == "quality"
    # A window turning the model on a CPU: speed.
    assert resolve_quality("auto", cpu, interactive=True) == "speed"
    assert resolve_quality("auto", gpu, interactive=True) == "quality"
    assert resolve_quality("quality", cpu, interactive=True) == "quality"
    assert resolve_quality("speed", gpu) == "speed"
    # llvmpipe's anisotropic sampler costs minutes per frame: never on a CPU.
    assert surface_anisotropy(cpu, "quality") == 1.0
    assert surface_anisotropy(gpu, "auto") == 16.0 and surface_anisotropy(gpu, "speed") == 1.0
    with pytest.raises(ValueError, match="choose auto, speed, quality"):
        resolve_quality("best", gpu)
    from tamgen.render.materials.sketch import SketchMaterial

    with pytest.raises(ValueError, match="surface_quality"):
        SketchMaterial(surface_quality="best")


def test_cli_surface_quality_option(tmp_path, capsys):
    from tamgen.cli import main

    out = tmp_path / "q.png"
    with pytest.raises(SystemExit) as exit_:
        main(["render", "cc-cube", "--uv", "surface", "--surface-quality", "quality",
              "--size", "256x192", "-q", "-o", str(out)])
    assert exit_.value.code == 0 and out.is_file()
    with pytest.raises(SystemExit) as exit_:
        main(["render", "cc-cube", "--uv", "surface", "--surface-quality", "best",
              "-o", str(tmp_path / "x.png")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "surface-quality" in err[-1] and not (tmp_path / "x.png").exists()


def surface_entries(cache):
    return [p for p in cache.data_entries() if p.name.startswith("surface-")]


def test_a_cache_entry_is_compact_and_gives_back_the_same_map(tmp_path, monkeypatch):
    """An entry holds each patch's values per vertex once: a few tens of bytes per face
    (the corner arrays took about 130), and a hit rebuilds exactly what was drawn.  The
    goblet is drawn with its own faces; the spring's are refined, and the entry keeps
    the refined mesh too."""
    from tamgen.render.surface.mapping import surface_map

    from tamgen import cache

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    goblet = surface_map("goblet")
    assert goblet.mesh.n_faces == 2944
    (entry,) = surface_entries(cache)     # (the bundled model's own entry aside)
    assert entry.stat().st_size / goblet.mesh.n_faces < 45
    first = surface_map("spring")
    entry = max(surface_entries(cache), key=lambda p: p.stat().st_mtime_ns)
    assert entry.stat().st_size / first.mesh.n_faces < 70
    again = surface_map("spring")
    assert again.from_cache
    for a, b in zip(first.drawn_layers(), again.drawn_layers(), strict=True):
        assert a.tobytes() == b.tobytes()
    assert first.uv.tobytes() == again.uv.tobytes()
    assert first.distance.tobytes() == again.distance.tobytes()
    assert first.patch.tobytes() == again.patch.tobytes()
