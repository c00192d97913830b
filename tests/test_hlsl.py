"""The HLSL sampling functions (shaders/tam_sampling.hlsl), compiled by a real HLSL compiler.

glslang's HLSL front end (Debian's ``glslang-tools``: ``glslangValidator -D``)
compiles a pixel and a vertex shader that call every function (screen, mesh
and surface coordinates, blend and threshold tone) to SPIR-V, for several
tone counts; every export ships the file beside its GLSL.  Skipped, with the
reason, where glslang is not installed (``.ci/run`` installs it).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

import tamgen
from tamgen.bundled import bundled_pack_path
from tamgen.export import export_pack
from tamgen.export.manifest import HLSL_NAME, hlsl_snippet

GLSLANG = shutil.which("glslangValidator")
needs_glslang = pytest.mark.skipif(GLSLANG is None, reason="no glslangValidator "
                                   "(apt-get install glslang-tools)")

PIXEL = """
Texture2D tam[TAM_TEXTURES];
Texture2DArray thresholdLayers;
SamplerState trilinear;
float2 origin; float tilePx; float borderSoft; float maxLevel;
struct PSIn {
    float4 pos : SV_Position; float tone : TONE; float centre : CENTRE; float2 uv : TEXCOORD0;
    float2 uv0 : TEXCOORD1; float2 uv1 : TEXCOORD2; float2 uv2 : TEXCOORD3; float2 lead : LEAD;
    float3 soft : WEIGHTS;
};
float4 main(PSIn i) : SV_Target {
    float3 w[TAM_TEXTURES];
    [unroll] for (int k = 0; k < TAM_TEXTURES; ++k) w[k] = tamWeightsRGB(i.tone, k);
    float2 screen = tamScreenUV(i.pos.xy, origin, tilePx);
    float2 mesh = tamMeshUV(i.uv, 4.0);
    float v = tamSampleRGB(tam, trilinear, w, screen) + tamSampleRGB(tam, trilinear, w, mesh)
        + tamSampleTone(thresholdLayers, trilinear, i.tone, mesh)
        + tamSampleToneFiltered(thresholdLayers, trilinear, i.tone, screen, ddx(screen),
                                ddy(screen), maxLevel)
        + tamSampleSurfaceRGB(tam, trilinear, w, i.uv0, i.uv1, i.uv2, i.lead, borderSoft)
        + tamSampleSurfaceThreshold(thresholdLayers, trilinear, i.tone, i.uv0, i.uv1, i.uv2,
                                    i.lead, borderSoft)
        + tamSampleSurfaceRGB(tam, trilinear, w, i.uv0, i.uv1, i.uv2, i.lead, borderSoft,
                              maxLevel, 16.0)
        + tamSampleSurfaceThreshold(thresholdLayers, trilinear, i.tone, i.uv0, i.uv1, i.uv2,
                                    i.lead, borderSoft, maxLevel, 16.0)
        + lerp(tamSampleTone(thresholdLayers, trilinear, i.tone, i.uv0),
               tamSampleTone(thresholdLayers, trilinear, i.tone, i.uv1),
               tamSurfaceLayerWeight1(i.lead.x, borderSoft))
        + tamSurfaceSoftWeights(i.soft).y
        + tamSurfaceTileUV(i.uv0, 1.3, float2(0.8, 0.6)).x;
    return float4(v, 0.0, 0.0, 1.0);
}
"""

VERTEX = """
float4x4 mvp; float3 light;
struct VSOut { float4 pos : SV_Position; float3 w0 : W0; float centre : CENTRE; };
VSOut main(float3 p : POSITION, float3 n : NORMAL) {
    VSOut o;
    o.pos = mul(mvp, float4(p, 1.0));
    float intensity = tamDiffuse(n, light, 0.1);
    o.w0 = tamWeightsRGB(tamTone(intensity), 0);
    o.centre = tamTone(intensity);
    return o;
}
"""


def compile_hlsl(tmp_path: Path, source: str, stage: str) -> subprocess.CompletedProcess:
    src = tmp_path / f"shader-{stage}.hlsl"
    src.write_text(source)
    return subprocess.run([GLSLANG, "-D", "-S", stage, "-e", "main", "-V",
                           "-o", str(tmp_path / f"{stage}.spv"), str(src)],
                          capture_output=True, text=True, timeout=120)


@needs_glslang
@pytest.mark.parametrize("n_tones", [1, 2, 6, 9])
def test_hlsl_compiles_in_both_stages(tmp_path, n_tones):
    snippet = hlsl_snippet(n_tones).decode()
    assert f"#define TAM_TONES {n_tones}" in snippet
    for stage, body in (("frag", PIXEL), ("vert", VERTEX)):
        done = compile_hlsl(tmp_path, snippet + body, stage)
        assert done.returncode == 0, done.stdout + done.stderr
        assert (tmp_path / f"{stage}.spv").stat().st_size > 1000


@needs_glslang
def test_the_compiler_rejects_a_broken_shader(tmp_path):
    broken = hlsl_snippet(6).decode().replace("saturate(ambient", "saturate(ambiant", 1)
    done = compile_hlsl(tmp_path, broken + PIXEL, "frag")
    assert done.returncode != 0 and "ambiant" in done.stdout + done.stderr


def test_every_export_ships_the_hlsl(tmp_path):
    pencil = tamgen.load_pack(bundled_pack_path("pencil"))
    from tamgen.render.web import export_web

    for fmt in ("packed-rgb", "array", "dds", "threshold", "web"):
        out = export_web(pencil, tmp_path / fmt) if fmt == "web" else \
            export_pack(pencil, tmp_path / fmt, fmt)
        text = (out / HLSL_NAME).read_text()
        assert "float tamSampleSurfaceThreshold(" in text and "#define TAM_TONES 6" in text
        import json

        assert json.loads((out / "manifest.json").read_text())["hlsl"] == HLSL_NAME
