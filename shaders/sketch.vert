#version 330
// Pen-and-ink / pencil sketch shading with a tonal art map.
// Defines: TAM_TONES, PER_PIXEL (0 or 1), MESH_UV (0 or 1), SURFACE_UV (0 or 1).
#include "lighting.glsl"
#include "tam_sampling.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;
uniform float u_uv_repeat;  // repeats of the tile per unit of mesh UV

in vec3 in_position;
in vec3 in_normal;
#if MESH_UV
in vec2 in_uv;
out vec2 v_uv;
#endif
#if SURFACE_UV
#include "surface_uv.glsl"
in vec2 in_uv0;
in vec2 in_uv1;
in float in_delta;
out vec2 v_uv0;
out vec2 v_uv1;
out float v_delta;
#endif
#if PER_PIXEL
out vec3 v_normal;
#else
out vec3 v_w[TAM_TEXTURES];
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
    v_uv1 = surfaceTileUV(in_uv1);
    v_delta = in_delta;
#endif
#if PER_PIXEL
    v_normal = normal_eye;
#else
    float tone = tamTone(diffuseIntensity(normal_eye));
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        v_w[k] = tamWeights(tone, k);
    }
#endif
}
