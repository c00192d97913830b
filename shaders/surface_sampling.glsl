// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl).
// A face carries up to three patch layers, and each pixel shows one of them:
// the patch nearest it (the least distance beyond the nearest patch; the
// distances carry lapped.py's splotch noise and render/surface_layers.py's
// finer fraying, so borders wander like the edges of splotches).  The scene
// draws each face once, in a draw call that groups the faces on which the
// same number of layers can show (render/surface.py, render/surface_layers.py),
// with this file compiled for that many (SURFACE_LAYERS: a software
// rasteriser runs both sides of every branch, even on a uniform).  So every
// pixel costs one TAM fetch, as screen-space hatching does, and no pixel is
// drawn twice.
//
// Why a hard border: cross-fading two hatchings at different phases over a
// band reads as grey mush and ghosted strokes; a hard border keeps every
// stroke crisp, and the tone exact (each pixel shows one layer, whose mean
// tone is right).  Strokes of one patch end where the next patch's begin, as
// a hatcher's overlapping passes do.
//
// The choice is made once per 2x2 pixel quad (the scores extrapolated to the
// quad's first pixel), so the four pixels sample the same layer and GL's
// level of detail, taken from the quad's differences of the coordinates,
// stays that layer's own: a quad straddling a border would otherwise see the
// jump between two patches' coordinates and sample the coarsest level.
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
// The coordinates of the layer this pixel's quad shows.  ``lead``: how much
// nearer layers 1 (and 2) are than layer 0, interpolated (the vertex stage
// takes the differences, so two layers need one varying, not three).
float surfaceQuadValue(float v, vec2 in_quad) {
    return v - dFdx(v) * in_quad.x - dFdy(v) * in_quad.y;
}

#if SURFACE_LAYERS > 2
vec2 surfaceLayerUV(vec2 lead, vec2 uv0, vec2 uv1, vec2 uv2) {
    vec2 in_quad = mod(floor(gl_FragCoord.xy), 2.0);
    vec2 l = vec2(surfaceQuadValue(lead.x, in_quad), surfaceQuadValue(lead.y, in_quad));
    return l.y > max(l.x, 0.0) ? uv2 : (l.x > 0.0 ? uv1 : uv0);
}
#else
vec2 surfaceLayerUV(float lead, vec2 uv0, vec2 uv1) {
    vec2 in_quad = mod(floor(gl_FragCoord.xy), 2.0);
    return surfaceQuadValue(lead, in_quad) > 0.0 ? uv1 : uv0;
}
#endif
#endif
