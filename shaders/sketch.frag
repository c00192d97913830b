#version 330
// Defines: TAM_TONES, PER_PIXEL (0 or 1), MESH_UV (0 or 1), TWO_SIDED (0 or 1).
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#include "lighting.glsl"
#include "tam_sampling.glsl"

uniform sampler2D u_tam[TAM_TEXTURES];
uniform vec3 u_paper;
uniform vec3 u_ink;

#if MESH_UV
in vec2 v_uv;
#else
// Planar projection in screen space (the window position), scaled with the
// model's depth: u_tile_px shrinks as the model recedes, so the coordinates
// get denser and GL's trilinear filter moves to the pack's coarser levels,
// which hold fewer strokes of the same pixel width.  Strokes keep their size
// and spacing on screen however near or far the model is (the seed scaled its
// planar coordinates by distance from the image plane to the same end).
uniform float u_tile_px;    // on-screen pixels per repeat of the TAM tile
uniform vec2 u_uv_origin;   // window position the scaling is centred on
#endif
#if PER_PIXEL
in vec3 v_normal;
#else
in vec3 v_w[TAM_TEXTURES];
#if TWO_SIDED
in vec3 v_w_back[TAM_TEXTURES];
#endif
#endif

out vec4 f_color;

void main() {
#if !MESH_UV
    vec2 v_uv = (gl_FragCoord.xy - u_uv_origin) / u_tile_px;
#endif
#if PER_PIXEL
    vec3 w[TAM_TEXTURES];
    float tone = tamTone(diffuseIntensity(viewerSideNormal(v_normal, gl_FrontFacing)));
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        w[k] = tamWeights(tone, k);
    }
    float paper = tamSample(u_tam, w, v_uv);
#elif TWO_SIDED
    vec3 w[TAM_TEXTURES];
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        w[k] = gl_FrontFacing ? v_w[k] : v_w_back[k];
    }
    float paper = tamSample(u_tam, w, v_uv);
#else
    float paper = tamSample(u_tam, v_w, v_uv);
#endif
    f_color = vec4(mix(u_ink, u_paper, clamp(paper, 0.0, 1.0)), 1.0);
}
