#version 330
// Defines: TAM_TONES, PER_PIXEL (0 or 1). R = tone, G = 1 where the mesh is.
#include "lighting.glsl"
#include "tam_sampling.glsl"

#if PER_PIXEL
in vec3 v_normal;
#else
in float v_tone;
#endif
out vec4 f_tone;

void main() {
#if PER_PIXEL
    float tone = tamTone(diffuseIntensity(v_normal));
#else
    float tone = v_tone;
#endif
    f_tone = vec4(clamp(tone, 0.0, float(TAM_TONES - 1)), 1.0, 0.0, 1.0);
}
