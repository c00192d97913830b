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
#if TONE_THRESHOLD
#include "tam_threshold.glsl"
#else
#include "tam_sampling.glsl"
#endif

#if TONE_THRESHOLD
uniform sampler2D u_thresholds;
#else
uniform sampler2D u_tam[TAM_TEXTURES];
#endif
uniform vec3 u_paper;
uniform vec3 u_ink;

#if SURFACE_UV
#include "surface_sampling.glsl"
in vec2 v_uv0;
#if SURFACE_LAYERS > 1
in vec2 v_uv1;
in SURFACE_LEAD v_lead;
#endif
#if SURFACE_LAYERS > 2
in vec2 v_uv2;
#define SURFACE_BLEND(fetch) dot(surfaceLayerWeights(v_lead), \
                                 vec3(fetch(v_uv0), fetch(v_uv1), fetch(v_uv2)))
#elif SURFACE_LAYERS > 1
#define SURFACE_BLEND(fetch) mix(fetch(v_uv0), fetch(v_uv1), surfaceLayerWeight1(v_lead))
#else
#define SURFACE_BLEND(fetch) fetch(v_uv0)
#endif
// One layer's TAM value at its coordinates, at the level surfaceGradients() chooses.
#if TONE_THRESHOLD
#if SURFACE_SLICES
float surfaceFetch(float centre, vec2 uv) {
    vec2 dx, dy;
    surfaceGradients(dFdx(uv), dFdy(uv), dx, dy);
    return surfaceThresholdTone(surfaceDarkness(centre), uv, dx, dy);
}
#else
float surfaceFetch(float centre, vec2 uv) {
    vec2 dx, dy;
    surfaceGradients(dFdx(uv), dFdy(uv), dx, dy);
    return tamThresholdPaper(textureGrad(u_thresholds, uv, dx, dy).rg, centre);
}
#endif
float surfaceThreshold(float centre) {
#define SURFACE_FETCH(uv) surfaceFetch(centre, uv)
    return SURFACE_BLEND(SURFACE_FETCH);
#undef SURFACE_FETCH
}
#define TAM_SAMPLE_THRESHOLD(c) surfaceThreshold(c)
#else
float surfaceFetch(vec3 w[TAM_TEXTURES], vec2 uv) {
    vec2 dx, dy;
    surfaceGradients(dFdx(uv), dFdy(uv), dx, dy);
    return surfaceTamSampleGrad(u_tam, w, uv, dx, dy);
}
float surfaceTam(vec3 w[TAM_TEXTURES]) {
#define SURFACE_FETCH(uv) surfaceFetch(w, uv)
    return SURFACE_BLEND(SURFACE_FETCH);
#undef SURFACE_FETCH
}
#define TAM_SAMPLE(w) surfaceTam(w)
#endif
#else
#define TAM_SAMPLE(w) tamSample(u_tam, w, v_uv)
#ifndef THRESHOLD_EXACT
#define THRESHOLD_EXACT 0
#endif
#if THRESHOLD_EXACT
// One texel per pixel at its centre: one fetch is exact (see Scene.tam_mag_filter).
#define TAM_SAMPLE_THRESHOLD(c) tamSampleThreshold(u_thresholds, c, v_uv)
#else
uniform float u_tam_max_level;  // the pack's coarsest level
#define TAM_SAMPLE_THRESHOLD(c) tamSampleThresholdFiltered(u_thresholds, c, v_uv, dFdx(v_uv), dFdy(v_uv), u_tam_max_level)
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
in float v_ramp_centre;
#if TWO_SIDED
in float v_ramp_centre_back;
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
    float paper = TAM_SAMPLE_THRESHOLD(tamRampCentre(tamDarkness(intensity)));
#else
    vec3 w[TAM_TEXTURES];
    float tone = tamTone(intensity);
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        w[k] = tamWeights(tone, k);
    }
    float paper = TAM_SAMPLE(w);
#endif
#elif TONE_THRESHOLD
    float paper = TAM_SAMPLE_THRESHOLD(VIEWER_SIDE(v_ramp_centre, v_ramp_centre_back));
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
