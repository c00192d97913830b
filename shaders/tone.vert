#version 330
// The sketch shader's lighting, written out as the continuous tone per pixel
// (0 = lightest column of the pack ... TAM_TONES-1 = darkest) instead of the
// blended texture: the SVG writer clips the pack's strokes against it.
// Interpolating the tone gives the same mean column as the sketch shader's
// interpolated floor/ceiling weights (sum of w_t * t is linear in the weights).
// Defines: TAM_TONES, PER_PIXEL (0 or 1).
#include "lighting.glsl"
#include "tam_sampling.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;

in vec3 in_position;
in vec3 in_normal;
#if PER_PIXEL
out vec3 v_normal;
#else
out float v_tone;
#endif

void main() {
    gl_Position = u_proj * (u_mv * vec4(in_position, 1.0));
    vec3 normal_eye = u_normal_matrix * in_normal;
#if PER_PIXEL
    v_normal = normal_eye;
#else
    v_tone = tamTone(diffuseIntensity(normal_eye));
#endif
}
