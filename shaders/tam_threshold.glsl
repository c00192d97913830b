// Sampling a threshold TAM (Webb, Praun, Finkelstein, Hoppe: "Fine Tone Control
// in Hardware Hatching", NPAR 2002): one texture fetch per pixel.
//
// Texture layout: one single-channel texture whose mip levels are the pack's
// levels (`tamgen export --format threshold`, or the previewer's upload); the
// texel value is the darkness (0..1) at which the texel turns to ink.  The
// thresholds of a level are spread evenly over 0..1, so inking every texel
// below D gives mean darkness D at every level; filter LINEAR_MIPMAP_LINEAR,
// wrap REPEAT, linear data (no sRGB decode).
//
// A narrow linear ramp of width u_tam_ramp around the threshold keeps stroke
// edges soft; tamThresholdInk() centres it so the mean ink stays exactly D.
// Define TAM_TONES before including this file.

#ifndef TAM_TONES
#define TAM_TONES 6
#endif
#include "tone_map.glsl"

uniform float u_tam_ramp;  // width of the soft ramp, in darkness (e.g. 0.03)

// Ink coverage (0 = paper, 1 = ink) of a texel with this threshold at darkness D.
float tamThresholdInk(float threshold, float darkness) {
    float w = u_tam_ramp;
    // Inverse of the mean ink of an even spread of thresholds under the ramp.
    float s = darkness < 0.5 * w ? sqrt(2.0 * w * max(darkness, 0.0)) : darkness + 0.5 * w;
    return clamp((s - threshold) / w, 0.0, 1.0);
}

// The TAM value (1 = paper, 0 = ink) at uv for darkness D (from tamDarkness).
float tamSampleThreshold(sampler2D thresholds, float darkness, vec2 uv) {
    return 1.0 - tamThresholdInk(texture(thresholds, uv).r, darkness);
}
