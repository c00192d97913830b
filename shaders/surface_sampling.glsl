// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl):
// blend the three patch layers per pixel.  Each layer samples the TAM with its
// own derivatives (trilinear over the pack's own mip chain, anisotropic where
// enabled); a layer or a texture with no weight is skipped, so away from
// patch borders a pixel costs no more than screen-space hatching.
//
// Include after tam_sampling.glsl (needs TAM_TEXTURES) or tam_threshold.glsl.

uniform float u_blend;      // half-width of the soft patch border, model units

// Layer weights from the distances beyond the nearest patch: 1 for the nearest,
// falling smoothly to 0 at 2 * u_blend further, normalised to sum to 1.
vec3 surfaceLayerWeights(vec3 distance) {
    float nearest = min(distance.x, min(distance.y, distance.z));
    vec3 w = smoothstep(vec3(0.0), vec3(1.0),
                        1.0 - (distance - vec3(nearest)) / (2.0 * u_blend));
    return w / (w.x + w.y + w.z);
}

#if TONE_THRESHOLD
// The threshold map's value (1 = paper) of the three layers.
float surfaceSampleThreshold(sampler2D thresholds, float darkness, vec2 uv0, vec2 uv1,
                             vec2 uv2, vec3 distance) {
    vec3 w = surfaceLayerWeights(distance);
    vec2 dx0 = dFdx(uv0);
    vec2 dy0 = dFdy(uv0);
    vec2 dx1 = dFdx(uv1);
    vec2 dy1 = dFdy(uv1);
    vec2 dx2 = dFdx(uv2);
    vec2 dy2 = dFdy(uv2);
    float ink = 0.0;
    if (w.x > 0.0) ink += w.x * tamThresholdInk(textureGrad(thresholds, uv0, dx0, dy0).r,
                                                darkness);
    if (w.y > 0.0) ink += w.y * tamThresholdInk(textureGrad(thresholds, uv1, dx1, dy1).r,
                                                darkness);
    if (w.z > 0.0) ink += w.z * tamThresholdInk(textureGrad(thresholds, uv2, dx2, dy2).r,
                                                darkness);
    return 1.0 - ink;
}
#else
// tamSample() with explicit derivatives, skipping textures with no weight
// (allowed in non-uniform control flow, unlike implicit derivatives).
float tamSampleGrad(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv,
                    vec2 dx, vec2 dy) {
    float v = 0.0;
    if (any(greaterThan(w[0], vec3(0.0)))) v += dot(textureGrad(tam[0], uv, dx, dy).rgb, w[0]);
#if TAM_TEXTURES > 1
    if (any(greaterThan(w[1], vec3(0.0)))) v += dot(textureGrad(tam[1], uv, dx, dy).rgb, w[1]);
#endif
#if TAM_TEXTURES > 2
    if (any(greaterThan(w[2], vec3(0.0)))) v += dot(textureGrad(tam[2], uv, dx, dy).rgb, w[2]);
#endif
#if TAM_TEXTURES > 3
    if (any(greaterThan(w[3], vec3(0.0)))) v += dot(textureGrad(tam[3], uv, dx, dy).rgb, w[3]);
#endif
#if TAM_TEXTURES > 4
    if (any(greaterThan(w[4], vec3(0.0)))) v += dot(textureGrad(tam[4], uv, dx, dy).rgb, w[4]);
#endif
#if TAM_TEXTURES > 5
    if (any(greaterThan(w[5], vec3(0.0)))) v += dot(textureGrad(tam[5], uv, dx, dy).rgb, w[5]);
#endif
#if TAM_TEXTURES > 6
    if (any(greaterThan(w[6], vec3(0.0)))) v += dot(textureGrad(tam[6], uv, dx, dy).rgb, w[6]);
#endif
#if TAM_TEXTURES > 7
    if (any(greaterThan(w[7], vec3(0.0)))) v += dot(textureGrad(tam[7], uv, dx, dy).rgb, w[7]);
#endif
    return v;
}

// The blended TAM value (1 = paper) of the three layers.
float surfaceSample(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv0, vec2 uv1,
                    vec2 uv2, vec3 distance) {
    vec3 lw = surfaceLayerWeights(distance);
    vec2 dx0 = dFdx(uv0);
    vec2 dy0 = dFdy(uv0);
    vec2 dx1 = dFdx(uv1);
    vec2 dy1 = dFdy(uv1);
    vec2 dx2 = dFdx(uv2);
    vec2 dy2 = dFdy(uv2);
    float v = 0.0;
    if (lw.x > 0.0) v += lw.x * tamSampleGrad(tam, w, uv0, dx0, dy0);
    if (lw.y > 0.0) v += lw.y * tamSampleGrad(tam, w, uv1, dx1, dy1);
    if (lw.z > 0.0) v += lw.z * tamSampleGrad(tam, w, uv2, dx2, dy2);
    return v;
}
#endif
