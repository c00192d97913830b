#version 330
// Pen-and-ink / pencil sketch shading with a tonal art map.
// Defines: TAM_TONES, PER_PIXEL (0 or 1), MESH_UV (0 or 1), TWO_SIDED (0 or 1: also
// weights for the back side, for meshes whose back faces can show; lighting.glsl).
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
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
#if PER_PIXEL
out vec3 v_normal;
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
#if PER_PIXEL
    v_normal = normal_eye;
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
