// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl):
// blend the two patch layers per pixel.  Each layer samples the TAM with its
// own derivatives (trilinear over the pack's own mip chain, anisotropic where
// enabled); a layer or a texture with no weight is skipped, so away from
// patch borders a pixel costs no more than screen-space hatching.
//
// Include after tam_sampling.glsl (needs TAM_TEXTURES) or tam_threshold.glsl.

uniform float u_blend;      // half-width of the soft patch border, model units

// Weight of layer 0 from the distance difference (negative = layer 0 nearer).
float surfaceLayerWeight(float delta) {
    return smoothstep(u_blend, -u_blend, delta);
}

#if TONE_THRESHOLD
// The threshold map's value (1 = paper) of the two layers; centre is
// tamRampCentre(darkness), the map holds (threshold, ink value) in R and G.
float surfaceSampleThreshold(sampler2D thresholds, float centre, vec2 uv0, vec2 uv1,
                             float delta) {
    vec2 dx0 = dFdx(uv0);
    vec2 dy0 = dFdy(uv0);
    vec2 dx1 = dFdx(uv1);
    vec2 dy1 = dFdy(uv1);
    float w0 = surfaceLayerWeight(delta);
    float ink = 0.0;
    if (w0 > 0.0) {
        ink += w0 * (1.0 - tamThresholdPaper(textureGrad(thresholds, uv0, dx0, dy0).rg, centre));
    }
    if (w0 < 1.0) {
        ink += (1.0 - w0)
             * (1.0 - tamThresholdPaper(textureGrad(thresholds, uv1, dx1, dy1).rg, centre));
    }
    return 1.0 - ink;
}
#else
// tamSample() with explicit derivatives, skipping textures with no weight
// (allowed in non-uniform control flow, unlike implicit derivatives).
float tamSampleGrad(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv,
                    vec2 dx, vec2 dy) {
    float v = 1.0;  // paper gets what the tones leave (tone index below 0)
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        v -= w[k].x + w[k].y + w[k].z;
    }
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

// The blended TAM value (1 = paper) of the two layers.
float surfaceSample(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv0, vec2 uv1,
                    float delta) {
    vec2 dx0 = dFdx(uv0);
    vec2 dy0 = dFdy(uv0);
    vec2 dx1 = dFdx(uv1);
    vec2 dy1 = dFdy(uv1);
    float w0 = surfaceLayerWeight(delta);
    float v = 0.0;
    if (w0 > 0.0) v += w0 * tamSampleGrad(tam, w, uv0, dx0, dy0);
    if (w0 < 1.0) v += (1.0 - w0) * tamSampleGrad(tam, w, uv1, dx1, dy1);
    return v;
}
#endif
