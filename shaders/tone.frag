#version 330
// Defines: see tone.vert. R = tone index (-1 = paper .. TAM_TONES-1), G = 1 on the mesh.
#include "lighting.glsl"
#include "tam_sampling.glsl"
#include "surface_lightness.glsl"

#if PER_PIXEL
in vec3 v_normal;
#elif MODULATE
in float v_intensity;
in float v_intensity_back;
#else
in float v_tone;
in float v_tone_back;
#endif
out vec4 f_tone;

void main() {
#if PER_PIXEL || MODULATE
#if PER_PIXEL
    float intensity = diffuseIntensity(viewerSideNormal(v_normal, gl_FrontFacing));
#else
    float intensity = gl_FrontFacing ? v_intensity : v_intensity_back;
#endif
    float tone = tamTone(intensity * surfaceLightness());
#else
    float tone = gl_FrontFacing ? v_tone : v_tone_back;
#endif
    f_tone = vec4(clamp(tone, -1.0, float(TAM_TONES - 1)), 1.0, 0.0, 1.0);
}
