// Sampling an N-tone tonal art map (Praun, Hoppe, Webb, Finkelstein:
// "Real-Time Hatching", SIGGRAPH 2001) with per-vertex tone weights.
//
// Texture layout: Praun's, as tamgen's previewer uploads a pack and as
// `tamgen export --format packed-rgb` writes it:
//   * tone t (0 = lightest, N-1 = darkest) lives in channel t % 3 (R, G, B)
//     of RGB texture t / 3, so 6 tones take two RGB textures and two weight
//     vectors; channels past the last tone are paper white and get weight 0;
//   * each texture's mip chain is the pack's own levels, tone{t}_mip{m}.png
//     uploaded as level m (never regenerated: the generator made each coarser
//     level with fewer, not blurrier, strokes), GL_TEXTURE_MAX_LEVEL = levels - 1,
//     trilinear filtering (LINEAR_MIPMAP_LINEAR), GL_REPEAT wrap;
//   * texel value 1.0 = paper, 0.0 = full ink (linear coverage, not sRGB).
//
// Vertex stage: light the vertex, turn its intensity into a tone index in
// [-1, N-1] through the pack's measured tones (tamTone, see tone_map.glsl:
// -1 is blank paper) and write tamWeights(tone, k) for k = 0 .. TAM_TEXTURES-1
// into varyings.  Only the floor and ceiling tone get weight (1 - frac and
// frac); between paper and the lightest tone the rest of the weight is paper's.
// Weights interpolate linearly across the face, and so does the mean darkness.
// Fragment stage: tamSample() does one fetch per texture and blends.
//
// Define TAM_TONES before including this file (GLSL 3.30, core profile) and set
// the uniforms of tone_map.glsl (u_tam_tones: the measured tones).

#ifndef TAM_TONES
#define TAM_TONES 6
#endif
#define TAM_TEXTURES ((TAM_TONES + 2) / 3)
#include "tone_map.glsl"

// Diffuse intensity (0 = unlit, 1 = fully lit) to a tone index in [-1, N-1].
float tamTone(float intensity) {
    return tamToneIndex(tamDarkness(intensity));
}

// Weights of the three tones held by texture k: a hat function around the tone,
// which gives the floor tone 1 - frac(tone), the ceiling tone frac(tone), and 0
// to every other tone (and to unused channels past the last tone).  Tone -1 is
// paper, which needs no texture: tamSample() gives it what the weights leave.
vec3 tamWeights(float tone, int k) {
    tone = clamp(tone, -1.0, float(TAM_TONES - 1));  // out-of-range tones keep their ink
    vec3 index = vec3(0.0, 1.0, 2.0) + 3.0 * float(k);
    vec3 w = max(vec3(1.0) - abs(vec3(tone) - index), vec3(0.0));
    return w * vec3(lessThan(index, vec3(float(TAM_TONES))));
}

// The blended TAM value (1 = paper) at uv for interpolated weights w; the weight
// the tones leave (between paper and the lightest tone) is paper's.
// Sampler arrays may only be indexed by constants in GLSL 3.30, hence the unrolling.
float tamSample(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv) {
    float paper = 1.0;
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        paper -= w[k].x + w[k].y + w[k].z;
    }
    float v = paper + dot(texture(tam[0], uv).rgb, w[0]);
#if TAM_TEXTURES > 1
    v += dot(texture(tam[1], uv).rgb, w[1]);
#endif
#if TAM_TEXTURES > 2
    v += dot(texture(tam[2], uv).rgb, w[2]);
#endif
#if TAM_TEXTURES > 3
    v += dot(texture(tam[3], uv).rgb, w[3]);
#endif
#if TAM_TEXTURES > 4
    v += dot(texture(tam[4], uv).rgb, w[4]);
#endif
#if TAM_TEXTURES > 5
    v += dot(texture(tam[5], uv).rgb, w[5]);
#endif
#if TAM_TEXTURES > 6
    v += dot(texture(tam[6], uv).rgb, w[6]);
#endif
#if TAM_TEXTURES > 7
    v += dot(texture(tam[7], uv).rgb, w[7]);
#endif
    return v;
}
