#version 330
// The sketch shader's tone, written out per pixel instead of the hatching: the
// SVG writer clips the pack's strokes against it (render/svg/frame_buffers.py).
// The lighting, tone map and modulation are sketch.vert's, and so is where the
// tone is found: per vertex and interpolated as the sketch shader interpolates
// it in both tone modes (its blend weights, whose mean tone index is the
// interpolated index, or its threshold tone index), per fragment with PER_PIXEL
// or MODULATE.
// Defines: TAM_TONES, PER_PIXEL, MODULATE (as sketch.vert).  Two-sided
// like the sketch shader: the back side's value too, picked per fragment.
#include "lighting.glsl"
#include "tam_sampling.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;

in vec3 in_position;
in vec3 in_normal;
#if MODULATE == 1
in vec3 in_color;
out vec3 v_color;
#endif
#if MODULATE == 2
in vec2 in_uv;
out vec2 v_base_uv;
#endif
#if PER_PIXEL
out vec3 v_normal;
#elif MODULATE
out float v_intensity;
out float v_intensity_back;
#else
out float v_tone;
out float v_tone_back;
#endif

void main() {
    gl_Position = u_proj * (u_mv * vec4(in_position, 1.0));
    vec3 normal_eye = u_normal_matrix * in_normal;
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
    v_intensity_back = diffuseIntensity(-normal_eye);
#else
    v_tone = tamTone(diffuseIntensity(normal_eye));
    v_tone_back = tamTone(diffuseIntensity(-normal_eye));
#endif
}
