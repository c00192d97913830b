// Sampling a threshold TAM (Webb, Praun, Finkelstein, Hoppe: "Fine Tone Control
// in Hardware Hatching", NPAR 2002): one texture fetch per pixel.
//
// Texture layout: one two-channel texture whose mip levels are the pack's
// levels (the previewer's upload; `tamgen export --format threshold` writes
// the two channels as threshold_mip{m}.png and ink_mip{m}.png):
//   R = threshold: the darkness (0..1) at which the texel turns to ink;
//   G = ink value: the darkness the texel shows once on (its darkness in the
//       pack's darkest tone: the strokes keep their grain and soft edges).
// Thresholds spread the ink evenly, so turning on every texel below darkness D
// gives mean darkness D at every level.  Filter LINEAR_MIPMAP_LINEAR, wrap
// REPEAT, linear data (no sRGB decode).
//
// A narrow linear ramp of width u_tam_ramp around the threshold keeps the
// switch soft; tamRampCentre() places it so the mean stays exactly D.
// Vertex stage: centre = tamRampCentre(tamDarkness(intensity)), to a varying.
// Fragment stage: tamSampleThreshold(map, centre, uv), one fetch.
// Define TAM_TONES before including this file.

#ifndef TAM_TONES
#define TAM_TONES 6
#endif
#include "tone_map.glsl"

uniform float u_tam_ramp;  // width of the soft ramp, in darkness (e.g. 0.03)

// Where to centre the ramp so that the mean ink over an even spread of
// thresholds is exactly the darkness D (no ink at all at D = 0).  Computed
// per vertex; it is linear in D except below D = ramp / 2.
float tamRampCentre(float darkness) {
    float w = u_tam_ramp;
    return darkness < 0.5 * w ? sqrt(2.0 * w * max(darkness, 0.0)) : darkness + 0.5 * w;
}

// How far the texel is on (0 = paper, 1 = its full ink value).
float tamThresholdOn(float threshold, float centre) {
    return clamp((centre - threshold) / u_tam_ramp, 0.0, 1.0);
}

// The TAM value (1 = paper, 0 = full ink) of a texel (threshold, ink value).
float tamThresholdPaper(vec2 thresholdInk, float centre) {
    return 1.0 - tamThresholdOn(thresholdInk.x, centre) * thresholdInk.y;
}

// The TAM value at uv, for centre = tamRampCentre(darkness), one filtered fetch.
// Exact where every pixel reads one texel (one texel per pixel, at its centre);
// elsewhere the filter blends thresholds before the ramp, which shifts the tone
// (by up to 0.1 between levels): use tamSampleThresholdFiltered there.
float tamSampleThreshold(sampler2D thresholdInk, float centre, vec2 uv) {
    return tamThresholdPaper(texture(thresholdInk, uv).rg, centre);
}

// One level, bilinear over the four texels' results (REPEAT wrap): filtering
// the result, not the threshold, keeps the mean tone exact at any scale.
float tamThresholdLevel(sampler2D thresholdInk, float centre, vec2 uv, int level) {
    ivec2 size = textureSize(thresholdInk, level);
    vec2 st = uv * vec2(size) - 0.5;
    vec2 cell = floor(st);
    vec2 f = st - cell;
    ivec2 i0 = ivec2(mod(cell, vec2(size)));
    ivec2 i1 = ivec2(mod(cell + 1.0, vec2(size)));
    float p00 = tamThresholdPaper(texelFetch(thresholdInk, i0, level).rg, centre);
    float p10 = tamThresholdPaper(texelFetch(thresholdInk, ivec2(i1.x, i0.y), level).rg, centre);
    float p01 = tamThresholdPaper(texelFetch(thresholdInk, ivec2(i0.x, i1.y), level).rg, centre);
    float p11 = tamThresholdPaper(texelFetch(thresholdInk, i1, level).rg, centre);
    return mix(mix(p00, p10, f.x), mix(p01, p11, f.x), f.y);
}

// Trilinear filtering of the result over the pack's levels 0..maxLevel.  GL's
// level of detail from the derivatives of uv (pass dFdx(uv), dFdy(uv) from the
// fragment stage).
float tamSampleThresholdFiltered(sampler2D thresholdInk, float centre, vec2 uv,
                                 vec2 duvdx, vec2 duvdy, float maxLevel) {
    vec2 size = vec2(textureSize(thresholdInk, 0));
    float rho = max(length(duvdx * size), length(duvdy * size));
    float lod = clamp(log2(max(rho, 1e-8)), 0.0, maxLevel);
    float lo = floor(lod);
    float paper = tamThresholdLevel(thresholdInk, centre, uv, int(lo));
    if (lod > lo) {
        paper = mix(paper, tamThresholdLevel(thresholdInk, centre, uv, int(lo) + 1), lod - lo);
    }
    return paper;
}
