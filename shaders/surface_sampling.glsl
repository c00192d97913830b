// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl).
// A face carries up to three patch layers, and each pixel shows the patch
// nearest it (the least distance beyond the nearest patch; the distances
// carry lapped.py's splotch noise and render/surface/layers.py's finer
// fraying, so borders wander like the edges of splotches), handing over to
// the next one across a ramp about 1.5 px wide.  The scene draws each face
// once, in a draw call that groups the faces on which the same number of
// layers can show (render/surface/draw.py, render/surface/layers.py), with this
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
// Grazing angles: with GL's isotropic level of detail (the longer axis of the
// pixel's footprint), a surface seen at a grazing angle along its strokes
// reads a coarse level whose strokes, magnified across, turn into dark
// dashes.  SURFACE_ANISOTROPIC (GPUs, the quality setting) filters
// anisotropically (16x): the level follows the footprint's shorter axis and
// the filter averages along the longer.  Without it (llvmpipe: its
// anisotropic sampler costs a hundred frames) the level follows the
// footprint *across the strokes* and the footprint along them is
// point-sampled, which a stroke, continuous along its length, survives, up
// to u_max_anisotropy times longer; past that the level follows the longer
// axis (the cross-hatching's strokes, which run across, would break up).
// Strokes thin instead of thickening.
//
// SURFACE_QUALITY 0 (the speed setting, llvmpipe's default) reads each
// pixel's nearest layer alone, one fetch per pixel, and the material samples
// the nearest mip level bilinearly: trilinear filtering reads twice the
// texels, which on llvmpipe is most of a surface frame's cost.
//
// The threshold tone (TONE_THRESHOLD) is the threshold construction itself
// (tam_threshold.glsl: per interval the lighter and darker tone images and
// each texel's stroke span), read with one filtered fetch at the derivatives
// above.  Filtering before the switch is what the construction is made for:
// at every tone of the pack the lighter and darker images filter exactly
// (the frame is that tone's image, filtered), and a texel beside a stroke
// carries that stroke's span, so a stroke's edge switches with its core
// instead of turning on late (the previous threshold map, filtered, drew the
// face-on quad at 0.18 for a wanted 0.24, its strokes broken into speckle).
//
// Include in the fragment stage of a program compiled with SURFACE_UV, after
// the tone sampling (tam_threshold.glsl or tam_sampling.glsl).

#ifndef SURFACE_QUALITY
#define SURFACE_QUALITY 1  // 1: layers blended across a narrow handover; 0: the nearest layer
#endif
#ifndef SURFACE_ANISOTROPIC
#define SURFACE_ANISOTROPIC 0  // 1: the textures are filtered anisotropically
#endif

uniform vec2 u_stroke_across;     // unit vector across the pack's first hatching (tile space)
uniform float u_max_anisotropy;   // footprint along / across the strokes read at one level

// The derivatives (tiles per pixel) a layer's TAM fetch takes for uv's true ones:
// those (SURFACE_ANISOTROPIC: the anisotropic filter reads the footprint along
// the strokes at the level the footprint across them asks for), or scaled to
// the footprint across the strokes.
void surfaceGradients(vec2 dx_true, vec2 dy_true, out vec2 dx, out vec2 dy) {
#if SURFACE_ANISOTROPIC
    dx = dx_true;
    dy = dy_true;
#else
    vec2 a = u_stroke_across;
    vec2 b = vec2(-a.y, a.x);
    float across = length(vec2(dot(dx_true, a), dot(dy_true, a)));
    float along = length(vec2(dot(dx_true, b), dot(dy_true, b)));
    float footprint = max(across, along / u_max_anisotropy);
    // GL's isotropic level is log2 of the longer derivative: scale both so that it
    // is the chosen footprint.
    float s = footprint / max(max(length(dx_true), length(dy_true)), 1e-20);
    dx = dx_true * s;
    dy = dy_true * s;
#endif
}

#if TONE_THRESHOLD
// tamSampleTone() (tam_threshold.glsl) at explicit derivatives.
float surfaceToneGrad(sampler2DArray layers, float tone, vec2 uv, vec2 dx, vec2 dy) {
    vec2 lf = tamToneLayer(tone);
    return tamToneTexel(textureGrad(layers, vec3(uv, lf.x), dx, dy), lf.y, fwidth(tone));
}
#endif

#if !TONE_THRESHOLD
// tamSample() at explicit derivatives.
float surfaceTamSampleGrad(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv,
                           vec2 dx, vec2 dy) {
    float paper = 1.0;
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        paper -= w[k].x + w[k].y + w[k].z;
    }
    float v = paper + dot(textureGrad(tam[0], uv, dx, dy).rgb, w[0]);
#if TAM_TEXTURES > 1
    v += dot(textureGrad(tam[1], uv, dx, dy).rgb, w[1]);
#endif
#if TAM_TEXTURES > 2
    v += dot(textureGrad(tam[2], uv, dx, dy).rgb, w[2]);
#endif
#if TAM_TEXTURES > 3
    v += dot(textureGrad(tam[3], uv, dx, dy).rgb, w[3]);
#endif
#if TAM_TEXTURES > 4
    v += dot(textureGrad(tam[4], uv, dx, dy).rgb, w[4]);
#endif
#if TAM_TEXTURES > 5
    v += dot(textureGrad(tam[5], uv, dx, dy).rgb, w[5]);
#endif
#if TAM_TEXTURES > 6
    v += dot(textureGrad(tam[6], uv, dx, dy).rgb, w[6]);
#endif
#if TAM_TEXTURES > 7
    v += dot(textureGrad(tam[7], uv, dx, dy).rgb, w[7]);
#endif
    return v;
}
#endif

#ifndef SURFACE_LAYERS
#define SURFACE_LAYERS 3  // layers the faces of this draw need (1, 2 or 3)
#endif

#if SURFACE_LAYERS > 2
#define SURFACE_LEAD vec2
#else
#define SURFACE_LEAD float
#endif

in vec2 v_uv0;
#if SURFACE_LAYERS > 1
in vec2 v_uv1;
// How much nearer layers 1 (and 2) are than layer 0, interpolated.
in SURFACE_LEAD v_lead;
#endif
#if SURFACE_LAYERS > 2
in vec2 v_uv2;
#endif

#if SURFACE_LAYERS > 1 && SURFACE_QUALITY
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
