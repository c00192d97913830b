// Sampling a threshold TAM (after Webb, Praun, Finkelstein, Hoppe: "Fine Tone
// Control in Hardware Hatching", NPAR 2002): the pack's own images, its strokes
// turning on one by one between tones, one texture fetch per pixel.
//
// Texture layout (tamgen.threshold.tone_layers; the previewer's upload, the web
// viewer's, and `tamgen export --format threshold`): a 2D array texture of
// TAM_TONES layers whose mip levels are the pack's levels, RGBA 16-bit UNORM,
// linear data (no sRGB decode), wrap REPEAT, filter LINEAR_MIPMAP_LINEAR.
// Layer k is the interval from tone k - 1 (blank paper for k = 0) to tone k:
//   R = the lighter tone's image (1 = paper, 0 = full ink),
//   G = the darker tone's image,
//   B, A = start and end of the span of that interval in which the stroke the
//          texel belongs to turns on (fractions of the interval; the strokes'
//          spans tile 0..1 in an order spread evenly over the tile).
// At a pack tone every texel shows that tone's image; between two tones a texel
// shows the lighter image until its stroke turns on, then the darker one, so the
// darker tone's strokes appear whole, one after another, and the mean darkness
// follows the tone map linearly.
//
// Vertex stage: tone = tamToneIndex(tamDarkness(intensity)) (tone_map.glsl), to a
// varying.  Fragment stage: tamSampleTone(layers, tone, uv), one fetch; or
// tamSampleToneFiltered where strokes are drawn smaller than the pack's finest
// level (it filters the result level by level); tamSampleToneTexel where every
// pixel reads one texel at its centre.  Define TAM_TONES first.

#ifndef TAM_TONES
#define TAM_TONES 6
#endif
#include "tone_map.glsl"
#include "tam_levels.glsl"

// (layer, fraction): the interval a tone index in [-1, TAM_TONES-1] falls in and
// how far into it; a tone of the pack is the end of its own interval.
vec2 tamToneLayer(float tone) {
    float t = clamp(tone, -1.0, float(TAM_TONES - 1));
    float layer = clamp(ceil(t), 0.0, float(TAM_TONES - 1));
    return vec2(layer, clamp(t - layer + 1.0, 0.0, 1.0));
}

// How far a texel's stroke is on at `fraction` of its interval: it ramps on over
// its own span (on a flat face at most one stroke is half on), widened to
// `soft` -- the tone's change across about a pixel -- where the tone varies
// over the surface, so the edge of the lit region is anti-aliased.  Exactly
// off at the interval's start, on at its end.
float tamStrokeOn(vec2 span, float fraction, float soft) {
    float width = clamp(max(span.y - span.x, soft), 1e-6, 1.0);
    float lo = clamp(0.5 * (span.x + span.y) - 0.5 * width, 0.0, 1.0 - width);
    return clamp((fraction - lo) / width, 0.0, 1.0);
}

// The TAM value (1 = paper) of one texel of a layer.
float tamToneTexel(vec4 texel, float fraction, float soft) {
    return mix(texel.r, texel.g, tamStrokeOn(texel.ba, fraction, soft));
}

// One filtered fetch.  Exact where every pixel reads one texel (one texel per
// pixel, at its centre) and at every tone of the pack; elsewhere the filter
// blends the spans of neighbouring texels and levels before the switch (the
// tones themselves stay exact).
float tamSampleTone(sampler2DArray layers, float tone, vec2 uv) {
    vec2 lf = tamToneLayer(tone);
    return tamToneTexel(texture(layers, vec3(uv, lf.x)), lf.y, fwidth(tone));
}

// Where every pixel reads one texel of level 0 at its centre (the previewer's
// screen-space coordinates at stroke scale 1, THRESHOLD_EXACT): that texel,
// fetched without filtering -- what the filter would return there, for less work.
float tamSampleToneTexel(sampler2DArray layers, float tone, vec2 uv) {
    vec2 lf = tamToneLayer(tone);
    vec2 size = vec2(textureSize(layers, 0).xy);
    ivec2 texel = ivec2(mod(floor(uv * size), size));
    return tamToneTexel(texelFetch(layers, ivec3(texel, int(lf.x)), 0), lf.y, fwidth(tone));
}

// The switch evaluated per level, the two levels then blended: the level of
// detail from the derivatives of uv (pass dFdx(uv), dFdy(uv)), as GL's filter
// picks it, over the pack's levels 0..maxLevel, the two levels blended over the
// middle of each octave only (tam_levels.glsl).
float tamSampleToneFiltered(sampler2DArray layers, float tone, vec2 uv,
                            vec2 duvdx, vec2 duvdy, float maxLevel) {
    vec2 size = vec2(textureSize(layers, 0).xy);
    float rho = max(length(duvdx * size), length(duvdy * size));
    float lod = tamLevelBlend(clamp(log2(max(rho, 1e-8)), 0.0, maxLevel));
    float lo = floor(lod);
    vec2 lf = tamToneLayer(tone);
    float soft = fwidth(tone);
    float paper = tamToneTexel(textureLod(layers, vec3(uv, lf.x), lo), lf.y, soft);
    if (lod > lo) {
        float next = tamToneTexel(textureLod(layers, vec3(uv, lf.x), lo + 1.0), lf.y, soft);
        paper = mix(paper, next, lod - lo);
    }
    return paper;
}
