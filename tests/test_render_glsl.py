"""The reference snippet shaders/tam_sampling.glsl: self-contained, and the one we use."""

from __future__ import annotations

import numpy as np
import pytest

VERTEX = """#version 330
in vec2 in_pos;
void main() { gl_Position = vec4(in_pos, 0.0, 1.0); }
"""


@pytest.mark.parametrize("n_tones", [2, 3, 5, 6, 9, 24])
def test_snippet_compiles_alone_and_blends_floor_and_ceiling(n_tones):
    from tamgen.render.gl.context import offscreen_context
    from tamgen.shaders import preprocess, shader_source

    ctx = offscreen_context()
    k = (n_tones + 2) // 3
    frag = "\n".join([
        "#version 330",
        f"#define TAM_TONES {n_tones}",
        preprocess(shader_source("tam_sampling.glsl")),
        "uniform float u_tone;",
        "out vec4 f;",
        "void main() {",
        f"    float s = 0.0; vec3 w[{k}];",
        f"    for (int i = 0; i < {k}; ++i) {{ w[i] = tamWeights(u_tone, i); }}",
        "    // Each weight on its own pixel column: column c = tone c's weight.",
        "    int c = int(gl_FragCoord.x);",
        "    f = vec4(w[c / 3][c % 3], 0.0, 0.0, 1.0);",
        "}",
    ])
    prog = ctx.program(vertex_shader=VERTEX, fragment_shader=frag)
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
    vao = ctx.vertex_array(prog, [(quad, "2f", "in_pos")])
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((3 * k, 1), 4, dtype="f4")])
    fbo.use()
    for tone, expect in ((0.0, {0: 1.0}), (n_tones - 1.0, {n_tones - 1: 1.0}),
                         (min(1.25, n_tones - 1.0), None), (n_tones + 3.0, {n_tones - 1: 1.0}),
                         (-0.25, {0: 0.75}), (-1.0, {}), (-4.0, {})):  # below 0: paper's share
        prog["u_tone"].value = tone
        vao.render(mode=5)  # TRIANGLE_STRIP
        w = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(-1, 4)[:, 0]
        if expect is None:  # between tones 1 and 2: 0.75 and 0.25
            expect = {1: 0.75, 2: 0.25} if n_tones > 2 else {1: 1.0}
        want = np.zeros(3 * k)
        for t, v in expect.items():
            want[t] = v
        assert np.allclose(w, want, atol=1e-6), (tone, w)
    for obj in (vao, quad, fbo, prog):
        obj.release()


def test_the_sketch_shader_uses_the_snippet_verbatim():
    from tamgen.shaders import preprocess, shader_source

    snippet = preprocess(shader_source("tam_sampling.glsl"))
    for stage in ("sketch.vert", "sketch.frag"):
        source = preprocess(shader_source(stage), {"TAM_TONES": 6, "TONE_THRESHOLD": 0})
        assert shader_source("tone_map.glsl") in source
        for part in snippet.split(shader_source("tone_map.glsl")):
            assert part in source
