#version 330
// Pen-and-ink / pencil sketch shading with a tonal art map.
// Defines: TAM_TONES, PER_PIXEL (0 or 1), MESH_UV (0 or 1), SURFACE_UV (0 or 1),
// TONE_THRESHOLD (0 = Praun's blend of tones, 1 = the threshold map: the pack's own
// images, its strokes turning on one by one between tones),
// MODULATE (0; 1 = the mesh's colours darken the tone; 2 = its base-colour texture does),
// TWO_SIDED (0 or 1: per-vertex tone of the back side too, for meshes whose back faces can
// show; see lighting.glsl).
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#include "lighting.glsl"
// The tone map, and the blend's weights; the threshold map is sampled in the
// fragment stage alone (tam_threshold.glsl), which only needs the tone index.
#include "tam_sampling.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;
uniform float u_uv_repeat;  // repeats of the tile per unit of mesh UV

in vec3 in_position;
in vec3 in_normal;
#if MESH_UV || MODULATE == 2
in vec2 in_uv;
#endif
#if MESH_UV
out vec2 v_uv;
#endif
#if SURFACE_UV
#include "surface_uv.glsl"
#ifndef SURFACE_LAYERS
#define SURFACE_LAYERS 3  // patch layers the faces of this draw blend (see surface_sampling.glsl)
#endif
#if SURFACE_LAYERS > 2
#define SURFACE_LEAD vec2
#else
#define SURFACE_LEAD float
#endif
in vec2 in_uv0;
out vec2 v_uv0;
#if SURFACE_VERTEX_LOD && SURFACE_LAYERS == 1
in vec3 in_du0;          // the chart's tangent along u at the vertex (render/surface/draw.py)
out float v_lod_bias;
#endif
#if SURFACE_LAYERS > 1
in vec2 in_uv1;
in vec3 in_distance;
out vec2 v_uv1;
// How much nearer layers 1 and 2 are than layer 0 (surface_sampling.glsl).
out SURFACE_LEAD v_lead;
#endif
#if SURFACE_LAYERS > 2
in vec2 in_uv2;
out vec2 v_uv2;
#endif
#endif
#if MODULATE == 1
in vec3 in_color;
out vec3 v_color;
#endif
#if MODULATE == 2
out vec2 v_base_uv;
#endif
// The tone is found per fragment when the light is (PER_PIXEL) or when the
// surface colour varies per fragment (MODULATE); else per vertex.
#if PER_PIXEL
out vec3 v_normal;
#elif MODULATE
out float v_intensity;
#if TWO_SIDED
out float v_intensity_back;
#endif
#elif TONE_THRESHOLD
out float v_tone;  // tone index, interpolated like the blend weights
#if TWO_SIDED
out float v_tone_back;
#endif
#else
out vec3 v_w[TAM_TEXTURES];
#if TWO_SIDED
out vec3 v_w_back[TAM_TEXTURES];
#endif
#endif

void main() {
    vec4 eye = u_mv * vec4(in_position, 1.0);
    gl_Position = u_proj * eye;
    vec3 normal_eye = u_normal_matrix * in_normal;
#if MESH_UV
    v_uv = in_uv * u_uv_repeat;
#endif
#if SURFACE_UV
    v_uv0 = surfaceTileUV(in_uv0);
#if SURFACE_VERTEX_LOD && SURFACE_LAYERS == 1
    v_lod_bias = surfaceVertexLodBias(in_position, in_normal, in_du0);
#endif
#if SURFACE_LAYERS > 1
    v_uv1 = surfaceTileUV(in_uv1);
    v_lead = SURFACE_LEAD(in_distance.x) - SURFACE_LEAD(in_distance.yz);
#endif
#if SURFACE_LAYERS > 2
    v_uv2 = surfaceTileUV(in_uv2);
#endif
#endif
#if MODULATE == 1
    v_color = in_color;
#endif
#if MODULATE == 2
    v_base_uv = in_uv;
#endif
#if PER_PIXEL
    v_normal = normal_eye;
#elif MODULATE
    v_intensity = diffuseIntensity(normal_eye);
#if TWO_SIDED
    v_intensity_back = diffuseIntensity(-normal_eye);
#endif
#elif TONE_THRESHOLD
    v_tone = tamToneIndex(tamDarkness(diffuseIntensity(normal_eye)));
#if TWO_SIDED
    v_tone_back = tamToneIndex(tamDarkness(diffuseIntensity(-normal_eye)));
#endif
#else
    float tone = tamTone(diffuseIntensity(normal_eye));
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        v_w[k] = tamWeights(tone, k);
    }
#if TWO_SIDED
    float tone_back = tamTone(diffuseIntensity(-normal_eye));
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        v_w_back[k] = tamWeights(tone_back, k);
    }
#endif
#endif
}
