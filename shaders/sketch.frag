#version 330
// Defines: see sketch.vert.
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
// A value of the face's front side, or of its back side when that is what shows.
#if TWO_SIDED
#define VIEWER_SIDE(front, back) (gl_FrontFacing ? (front) : (back))
#else
#define VIEWER_SIDE(front, back) (front)
#endif
#include "lighting.glsl"
// Included here, outside the #if: #include expands every file once, textually.
#include "tone_map.glsl"
#include "tam_levels.glsl"
#if TONE_THRESHOLD
#include "tam_threshold.glsl"
#else
#include "tam_sampling.glsl"
#endif

#if TONE_THRESHOLD
uniform sampler2DArray u_thresholds;  // tamgen.threshold.tone_layers, see tam_threshold.glsl
#else
uniform sampler2D u_tam[TAM_TEXTURES];
#endif
uniform vec3 u_paper;
uniform vec3 u_ink;

#if SURFACE_UV
#include "surface_sampling.glsl"
// One layer's TAM value at its coordinates and the derivatives surfaceGradients() gives.
#if TONE_THRESHOLD
// The threshold construction itself (tam_threshold.glsl), one filtered fetch.
#define SURFACE_TONE_ARG float tone
#define SURFACE_SAMPLE_AT(uv, dx, dy, bias) surfaceToneAt(u_thresholds, tone, uv, dx, dy, bias)
#else
#define SURFACE_TONE_ARG vec3 w[TAM_TEXTURES]
#define SURFACE_SAMPLE_AT(uv, dx, dy, bias) surfaceTamSampleAt(u_tam, w, uv, dx, dy, bias)
#endif
#define SURFACE_SAMPLE(uv, dx, dy) SURFACE_SAMPLE_AT(uv, dx, dy, 0.0)
#if SURFACE_BIASED
in float v_lod_bias;  // log2 of surfaceGradients()'s scale, from the vertex stage
#endif
// The TAM value of a pixel from its face's patch layers.
float surfaceSample(SURFACE_TONE_ARG) {
#if SURFACE_BIASED
    return SURFACE_SAMPLE_AT(v_uv0, vec2(0.0), vec2(0.0), v_lod_bias);
#else
    vec2 dx0, dy0;
    surfaceGradients(dFdx(v_uv0), dFdy(v_uv0), dx0, dy0);
#if SURFACE_LAYERS == 1
    return SURFACE_SAMPLE(v_uv0, dx0, dy0);
#else
    vec2 dx1, dy1;
    surfaceGradients(dFdx(v_uv1), dFdy(v_uv1), dx1, dy1);
#if SURFACE_LAYERS > 2
    vec2 dx2, dy2;
    surfaceGradients(dFdx(v_uv2), dFdy(v_uv2), dx2, dy2);
#endif
#if SURFACE_QUALITY
    // Every layer, blended across the narrow handover.
#if SURFACE_LAYERS > 2
    return dot(surfaceLayerWeights(v_lead), vec3(SURFACE_SAMPLE(v_uv0, dx0, dy0),
                                                 SURFACE_SAMPLE(v_uv1, dx1, dy1),
                                                 SURFACE_SAMPLE(v_uv2, dx2, dy2)));
#else
    return mix(SURFACE_SAMPLE(v_uv0, dx0, dy0), SURFACE_SAMPLE(v_uv1, dx1, dy1),
               surfaceLayerWeight1(v_lead));
#endif
#else
    // The nearest layer alone: one fetch per pixel (a software rasteriser would
    // pay every layer's fetch on the whole face a border crosses).
    vec2 uv = v_uv0;
    vec2 dx = dx0;
    vec2 dy = dy0;
#if SURFACE_LAYERS > 2
    float best = max(0.0, max(v_lead.x, v_lead.y));
    bool one = v_lead.x >= best;
    bool two = !one && v_lead.y >= best && v_lead.y > 0.0;
    one = one && v_lead.x > 0.0;
    uv = one ? v_uv1 : (two ? v_uv2 : uv);
    dx = one ? dx1 : (two ? dx2 : dx);
    dy = one ? dy1 : (two ? dy2 : dy);
#else
    bool one = v_lead > 0.0;
    uv = one ? v_uv1 : uv;
    dx = one ? dx1 : dx;
    dy = one ? dy1 : dy;
#endif
    return SURFACE_SAMPLE(uv, dx, dy);
#endif
#endif
#endif
}
#if TONE_THRESHOLD
#define TAM_SAMPLE_THRESHOLD(c) surfaceSample(c)
#else
#define TAM_SAMPLE(w) surfaceSample(w)
#endif
#else
#define TAM_SAMPLE(w) tamSample(u_tam, w, v_uv)
#ifndef THRESHOLD_EXACT
#define THRESHOLD_EXACT 0
#endif
#if THRESHOLD_EXACT
// One texel per pixel at its centre: one unfiltered fetch is exact (see
// Scene.tam_mag_filter).
#define TAM_SAMPLE_THRESHOLD(tone) tamSampleToneTexel(u_thresholds, tone, v_uv)
#else
uniform float u_tam_max_level;  // the pack's coarsest level
#define TAM_SAMPLE_THRESHOLD(tone) tamSampleToneFiltered(u_thresholds, tone, v_uv, dFdx(v_uv), dFdy(v_uv), u_tam_max_level)
#endif
#endif
#if MESH_UV
in vec2 v_uv;
#elif !SURFACE_UV
// Planar projection in screen space (the window position), scaled with the
// model's depth: u_tile_px shrinks as the model recedes, so the coordinates
// get denser and GL's trilinear filter moves to the pack's coarser levels,
// which hold fewer strokes of the same pixel width.  Strokes keep their size
// and spacing on screen however near or far the model is (the seed scaled its
// planar coordinates by distance from the image plane to the same end).
uniform float u_tile_px;    // on-screen pixels per repeat of the TAM tile
uniform vec2 u_uv_origin;   // window position the scaling is centred on
#endif
#include "surface_lightness.glsl"
#if PER_PIXEL
in vec3 v_normal;
#elif MODULATE
in float v_intensity;
#if TWO_SIDED
in float v_intensity_back;
#endif
#elif TONE_THRESHOLD
in float v_tone;
#if TWO_SIDED
in float v_tone_back;
#endif
#else
in vec3 v_w[TAM_TEXTURES];
#if TWO_SIDED
in vec3 v_w_back[TAM_TEXTURES];
#endif
#endif

out vec4 f_color;

void main() {
#if !MESH_UV && !SURFACE_UV
    vec2 v_uv = (gl_FragCoord.xy - u_uv_origin) / u_tile_px;
#endif
#if PER_PIXEL || MODULATE
#if PER_PIXEL
    float intensity = diffuseIntensity(viewerSideNormal(v_normal, gl_FrontFacing));
#else
    float intensity = VIEWER_SIDE(v_intensity, v_intensity_back);
#endif
    intensity *= surfaceLightness();
#if TONE_THRESHOLD
    float paper = TAM_SAMPLE_THRESHOLD(tamToneIndex(tamDarkness(intensity)));
#else
    vec3 w[TAM_TEXTURES];
    float tone = tamTone(intensity);
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        w[k] = tamWeights(tone, k);
    }
    float paper = TAM_SAMPLE(w);
#endif
#elif TONE_THRESHOLD
    float paper = TAM_SAMPLE_THRESHOLD(VIEWER_SIDE(v_tone, v_tone_back));
#elif TWO_SIDED
    vec3 w[TAM_TEXTURES];
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        w[k] = gl_FrontFacing ? v_w[k] : v_w_back[k];
    }
    float paper = TAM_SAMPLE(w);
#else
    float paper = TAM_SAMPLE(v_w);
#endif
    f_color = vec4(mix(u_ink, u_paper, clamp(paper, 0.0, 1.0)), 1.0);
}
