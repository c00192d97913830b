// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl).
// A face carries up to three patch layers, and each pixel shows the patch
// nearest it (the least distance beyond the nearest patch; the distances
// carry lapped.py's splotch noise and render/surface/layers.py's finer
// fraying, so borders wander like the edges of splotches), handing over to
// the next one across a ramp about 1.5 px wide.  The scene draws each face
// once, in a draw call that groups the faces on which the same number of
// layers can show (render/surface/mapping.py, render/surface/layers.py), with this
// file compiled for that many (SURFACE_LAYERS: a software rasteriser runs
// both sides of every branch, even on a uniform).  So a pixel inside one
// patch costs one TAM fetch, as screen-space hatching does, a pixel on a face
// a border crosses one per layer, and no pixel is drawn twice.
//
// Why a hard border: cross-fading two hatchings at different phases over a
// band reads as grey mush and ghosted strokes; a hard border keeps every
// stroke crisp, and the tone exact (each pixel shows one layer, whose mean
// tone is right).  Strokes of one patch end where the next patch's begin, as
// a hatcher's overlapping passes do.  The narrow ramp keeps those ends from
// stepping pixel by pixel when the model turns.
//
// Include in the fragment stage of a program compiled with SURFACE_UV.

#ifndef SURFACE_LAYERS
#define SURFACE_LAYERS 3  // layers the faces of this draw need (1, 2 or 3)
#endif

#if SURFACE_LAYERS > 2
#define SURFACE_LEAD vec2
#else
#define SURFACE_LEAD float
#endif

#if SURFACE_LAYERS > 1
uniform float u_border_soft;  // widest handover between two layers, in distance (model units)

// The layers' weights (summing to 1) from ``lead``: how much nearer layers 1
// (and 2) are than layer 0, interpolated (the vertex stage takes the
// differences, so two layers need one varying, not three).  The nearest
// layer wins; the handover is a ramp about 1.5 px wide.
float surfaceRamp(float margin) {
    return clamp(0.5 + margin / clamp(1.5 * fwidth(margin), 1e-7, u_border_soft), 0.0, 1.0);
}

#if SURFACE_LAYERS > 2
vec3 surfaceLayerWeights(vec2 lead) {
    vec3 score = vec3(0.0, lead);
    vec3 margin = score - max(score.yzx, score.zxy);
    vec3 w = vec3(surfaceRamp(margin.x), surfaceRamp(margin.y), surfaceRamp(margin.z));
    return w / (w.x + w.y + w.z);
}
#else
float surfaceLayerWeight1(float lead) {
    return surfaceRamp(lead);
}
#endif
#endif
