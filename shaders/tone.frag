#version 330
// Defines: see tone.vert. R = tone index (-1 = paper .. TAM_TONES-1), G = 1 on the mesh.
#include "lighting.glsl"
#include "tam_sampling.glsl"
#include "surface_lightness.glsl"

#if PER_PIXEL
in vec3 v_normal;
#elif MODULATE
in float v_intensity;
#elif TONE_THRESHOLD
in float v_darkness;
#else
in float v_tone;
#endif
out vec4 f_tone;

void main() {
#if PER_PIXEL || MODULATE
#if PER_PIXEL
    float intensity = diffuseIntensity(v_normal);
#else
    float intensity = v_intensity;
#endif
    float tone = tamTone(intensity * surfaceLightness());
#elif TONE_THRESHOLD
    float tone = tamToneIndex(v_darkness);
#else
    float tone = v_tone;
#endif
    f_tone = vec4(clamp(tone, -1.0, float(TAM_TONES - 1)), 1.0, 0.0, 1.0);
}
