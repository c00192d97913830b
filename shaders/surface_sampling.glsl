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
// texels, which on llvmpipe is most of a surface frame's cost.  With
// SURFACE_VERTEX_LOD (the speed setting's programs), faces of one layer take
// the level's scale from the vertex stage (surface_uv.glsl) and fetch at
// implicit derivatives with that bias.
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
// the tone sampling (tam_threshold.glsl or tam_sampling.glsl) and tam_levels.glsl,
// both included outside any #if (an include expands once, where it first stands).

#ifndef SURFACE_QUALITY
#define SURFACE_QUALITY 1  // 1: layers blended across a narrow handover; 0: the nearest layer
#endif
#ifndef SURFACE_LAYERS
#define SURFACE_LAYERS 3  // layers the faces of this draw need (1, 2 or 3)
#endif
#ifndef SURFACE_VERTEX_LOD
#define SURFACE_VERTEX_LOD 0  // 1: faces of one layer take the level's scale from the vertex stage
#endif
// This program's fetches are at implicit derivatives, the level moved by a bias
// from the vertex stage (surface_uv.glsl), instead of at explicit derivatives.
#if SURFACE_VERTEX_LOD && SURFACE_LAYERS == 1
#define SURFACE_BIASED 1
#else
#define SURFACE_BIASED 0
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

#ifndef SURFACE_SHARP
#define SURFACE_SHARP SURFACE_QUALITY  // 1: each fetch reconstructs the pack's texels with a cubic
#endif

#if SURFACE_SHARP
// Sharp reconstruction (the quality setting).  A chart maps the pack at about one
// texel per pixel, turned and shifted by fractions of a texel; a bilinear fetch
// there averages two texels a side wherever a pixel falls between them, so a
// 2 px stroke becomes a 3 px grey band and a pencil stroke's grain goes to mush
// (the contrast of the pencil pack's lightest tone, the std of its darkness,
// falls by an eighth, its pixels darker than 50 % by a third).  Keys' cubic
// interpolates the texels instead of averaging them: it keeps the grain and the
// stroke's width and, its weights summing to one, the tone.  a = -3/4 (OpenCV's
// and Photoshop's bicubic) rather than Catmull-Rom's -1/2: measured on the
// face-on quad (benchmarks/bench_surface_quality.py), the pencil pack's darkness
// then has the std and the share above 50 % of the pack's own images at every
// tone (Catmull-Rom: 4 % and 8 % short at the lightest).  Its 4x4 texels fold into 3x3
// bilinear fetches (the middle two texels of each row and column read by one
// fetch between them); the four corner fetches, whose weights are at most 0.012,
// are dropped and the rest renormalised: five fetches.  Each fetch is the
// hardware's own (with anisotropic filtering, textureGrad at the layer's
// derivatives; else at the level surfaceSharpTaps picks), placed on the texel
// grid of the level the filter reads (the finer of two where it blends levels).
uniform float u_tam_max_level;  // the pack's coarsest level
#if SURFACE_ANISOTROPIC
uniform float u_anisotropy;     // the textures' anisotropic filtering (GL_TEXTURE_MAX_ANISOTROPY)
#endif

struct SurfaceTaps {
    vec2 p0;  // fetch positions (tiles) per axis: the texel before,
    vec2 p1;  // between the middle two,
    vec2 p2;  // and after
    vec2 w0;  // their weights per axis
    vec2 w1;
    vec2 w2;
    float lod;  // the level of detail the fetches take (SURFACE_ANISOTROPIC 0)
#if SURFACE_ANISOTROPIC
    vec2 dx;    // the derivatives the fetches take (tiles per pixel, SURFACE_ANISOTROPIC)
    vec2 dy;
#endif
};

// The taps for uv on a level `size` texels wide.
SurfaceTaps surfaceTaps(vec2 uv, vec2 size) {
    vec2 p = uv * size;
    vec2 t1 = floor(p - 0.5) + 0.5;  // centre of the texel before p (in x and in y)
    vec2 f = p - t1;
    const float a = -0.75;
    vec2 g = 1.0 - f;
    vec2 w2 = 1.0 + g * g * ((a + 2.0) * g - (a + 3.0));
    SurfaceTaps t;
    t.w0 = a * f * g * g;
    t.w1 = 1.0 + f * f * ((a + 2.0) * f - (a + 3.0)) + w2;
    t.w2 = a * g * f * f;
    t.p0 = (t1 - 1.0) / size;
    t.p1 = (t1 + w2 / t.w1) / size;
    t.p2 = (t1 + 2.0) / size;
    t.lod = 0.0;
    return t;
}

// The taps for uv at the derivatives, on the texel grid of the level the fetches
// read: the finer of the two they blend.
//
// SURFACE_ANISOTROPIC: the fetches are textureGrad's, at derivatives made so that
// GL's anisotropic level (about the footprint's shorter axis, at most 16x as
// draw.py surface_anisotropy asks) is the blended one below.
//
// Otherwise the fetches take an explicit level that blends two levels over the
// middle half of each octave only (tam_levels.glsl) and reads one level elsewhere:
// trilinear filtering covered every surface seen at a slant with ghosted strokes
// (the goblet's foot and lower bowl; in the window below the bowl's middle the mean
// stroke piece was 0.45 of screen hatching's, 0.58 so).  With the nearest-mipmap
// filter (SURFACE_QUALITY 0) that level rounds as GL's own would.
SurfaceTaps surfaceSharpTaps(vec2 uv, vec2 size0, vec2 dx, vec2 dy) {
#if SURFACE_ANISOTROPIC
    // The footprint's axes in texels (the singular values and vectors of the 2x2
    // matrix (dx dy), from the eigen-decomposition of its Gram matrix): ``major``
    // along ``axis``, ``minor`` across it.
    vec2 ta = dx * size0;
    vec2 tb = dy * size0;
    float gxx = dot(vec2(ta.x, tb.x), vec2(ta.x, tb.x));
    float gyy = dot(vec2(ta.y, tb.y), vec2(ta.y, tb.y));
    float gxy = dot(vec2(ta.x, tb.x), vec2(ta.y, tb.y));
    float mid = 0.5 * (gxx + gyy);
    float gap = sqrt(max(0.25 * (gxx - gyy) * (gxx - gyy) + gxy * gxy, 0.0));
    float major = sqrt(max(mid + gap, 1e-16));
    float minor = sqrt(max(mid - gap, 0.0));
    vec2 axis = abs(gxy) > 1e-12 * (gxx + gyy) ? normalize(vec2(gxy, mid + gap - gxx))
              : (gxx >= gyy ? vec2(1.0, 0.0) : vec2(0.0, 1.0));
    // GL's anisotropic level is log2(major / N), N = min(ceil(major / minor), the
    // texture's anisotropy) samples along the major axis (EXT_texture_filter_anisotropic;
    // implementations may take N unrounded, so the level's fraction would be theirs).
    // The fetches are given the axes themselves, the minor one set to major / N for
    // that N, whole: every implementation then reads the level log2(major / N), and
    // both axes, scaled together, move it to the level blended over the middle half
    // of each octave only (tam_levels.glsl), N unchanged.  GL's own trilinear blend
    // over the whole octave covered every surface at a slant with ghosted strokes.
    float n = clamp(ceil(major / max(minor, 1e-6 * major) - 1e-3), 1.0, max(u_anisotropy, 1.0));
    float footprint_lod = clamp(log2(major / n), 0.0, u_tam_max_level);
    float lod = tamLevelBlend(footprint_lod);
    float scale = exp2(lod - footprint_lod);
#if SURFACE_QUALITY
    float level = floor(lod);
#else
    float level = floor(lod + 0.5);
#endif
    SurfaceTaps t = surfaceTaps(uv, max(floor(size0 / exp2(level)), vec2(1.0)));
    t.dx = axis * (major * scale) / size0;
    t.dy = vec2(-axis.y, axis.x) * (major / n * scale) / size0;
    return t;
#else
    float a = length(dx * size0);
    float b = length(dy * size0);
    float lod = tamLevelBlend(clamp(log2(max(max(a, b), 1e-8)), 0.0, u_tam_max_level));
#if SURFACE_QUALITY
    float level = floor(lod);
#else
    float level = floor(lod + 0.5);
#endif
    SurfaceTaps t = surfaceTaps(uv, max(floor(size0 / exp2(level)), vec2(1.0)));
    t.lod = lod;
    return t;
#endif
}

#if SURFACE_ANISOTROPIC
#define SURFACE_SHARP_FETCH(tex, p, t, dx, dy) textureGrad(tex, p, t.dx, t.dy)
#else
#define SURFACE_SHARP_FETCH(tex, p, t, dx, dy) textureLod(tex, p, t.lod)
#endif

// The five weights' sum (the dropped corners' weight renormalised away).
float surfaceTapsTotal(SurfaceTaps t) {
    return t.w1.x * (t.w0.y + t.w1.y + t.w2.y) + t.w1.y * (t.w0.x + t.w2.x);
}

// The reconstruction of a layer of the threshold map.  Its tone images (R, G)
// clamped to 0..1: the cubic's overshoot beside a stroke is paper or ink.  Its
// stroke spans (B, A) are labels, not an image: a cubic's overshoot would invent a
// span that starts earlier or ends later than any stroke's there (a stroke turning
// on at the faintest tone), so they stay within the span the taps read.
vec4 surfaceSharpLayer(sampler2DArray tex, float layer, vec2 uv, vec2 dx, vec2 dy) {
    SurfaceTaps t = surfaceSharpTaps(uv, vec2(textureSize(tex, 0).xy), dx, dy);
    vec4 a = SURFACE_SHARP_FETCH(tex, vec3(t.p1.x, t.p0.y, layer), t, dx, dy);
    vec4 b = SURFACE_SHARP_FETCH(tex, vec3(t.p0.x, t.p1.y, layer), t, dx, dy);
    vec4 c = SURFACE_SHARP_FETCH(tex, vec3(t.p1, layer), t, dx, dy);
    vec4 d = SURFACE_SHARP_FETCH(tex, vec3(t.p2.x, t.p1.y, layer), t, dx, dy);
    vec4 e = SURFACE_SHARP_FETCH(tex, vec3(t.p1.x, t.p2.y, layer), t, dx, dy);
    vec4 sum = (a * (t.w1.x * t.w0.y) + b * (t.w0.x * t.w1.y) + c * (t.w1.x * t.w1.y)
                + d * (t.w2.x * t.w1.y) + e * (t.w1.x * t.w2.y)) / surfaceTapsTotal(t);
    vec4 lo = vec4(0.0, 0.0, min(min(min(a.ba, b.ba), min(c.ba, d.ba)), e.ba));
    vec4 hi = vec4(1.0, 1.0, max(max(max(a.ba, b.ba), max(c.ba, d.ba)), e.ba));
    return clamp(sum, lo, hi);
}

// The same for a 2D texture (a blend tone texture: three tones, RGB), unclamped:
// its tones are summed first (surfaceTamSampleAt).
vec3 surfaceSharp2D(sampler2D tex, SurfaceTaps t, vec2 dx, vec2 dy) {
    vec4 sum = SURFACE_SHARP_FETCH(tex, vec2(t.p1.x, t.p0.y), t, dx, dy) * (t.w1.x * t.w0.y)
             + SURFACE_SHARP_FETCH(tex, vec2(t.p0.x, t.p1.y), t, dx, dy) * (t.w0.x * t.w1.y)
             + SURFACE_SHARP_FETCH(tex, t.p1, t, dx, dy) * (t.w1.x * t.w1.y)
             + SURFACE_SHARP_FETCH(tex, vec2(t.p2.x, t.p1.y), t, dx, dy) * (t.w2.x * t.w1.y)
             + SURFACE_SHARP_FETCH(tex, vec2(t.p1.x, t.p2.y), t, dx, dy) * (t.w1.x * t.w2.y);
    return sum.rgb / surfaceTapsTotal(t);
}
#endif

#if TONE_THRESHOLD
// tamSampleTone() (tam_threshold.glsl) at explicit derivatives ``dx``, ``dy``, or
// (SURFACE_BIASED) at implicit ones with the level moved by ``bias``.
float surfaceToneAt(sampler2DArray layers, float tone, vec2 uv, vec2 dx, vec2 dy,
                    float bias) {
    vec2 lf = tamToneLayer(tone);
#if SURFACE_BIASED
    vec4 texel = texture(layers, vec3(uv, lf.x), bias);
#elif SURFACE_SHARP
    vec4 texel = surfaceSharpLayer(layers, lf.x, uv, dx, dy);
#else
    vec4 texel = textureGrad(layers, vec3(uv, lf.x), dx, dy);
#endif
    return tamToneTexel(texel, lf.y, fwidth(tone));
}
#endif

#if !TONE_THRESHOLD
// tamSample() at explicit derivatives ``dx``, ``dy``, or (SURFACE_BIASED) at implicit
// ones with the level moved by ``bias``.
float surfaceTamSampleAt(sampler2D tam[TAM_TEXTURES], vec3 w[TAM_TEXTURES], vec2 uv,
                         vec2 dx, vec2 dy, float bias) {
    float paper = 1.0;
    for (int k = 0; k < TAM_TEXTURES; ++k) {
        paper -= w[k].x + w[k].y + w[k].z;
    }
#if SURFACE_BIASED
#define SURFACE_TAM(k) texture(tam[k], uv, bias).rgb
#elif SURFACE_SHARP
    // Every tone texture has the pack's tile size.
    SurfaceTaps t = surfaceSharpTaps(uv, vec2(textureSize(tam[0], 0)), dx, dy);
#define SURFACE_TAM(k) surfaceSharp2D(tam[k], t, dx, dy)
#else
#define SURFACE_TAM(k) textureGrad(tam[k], uv, dx, dy).rgb
#endif
    float v = paper + dot(SURFACE_TAM(0), w[0]);
#if TAM_TEXTURES > 1
    v += dot(SURFACE_TAM(1), w[1]);
#endif
#if TAM_TEXTURES > 2
    v += dot(SURFACE_TAM(2), w[2]);
#endif
#if TAM_TEXTURES > 3
    v += dot(SURFACE_TAM(3), w[3]);
#endif
#if TAM_TEXTURES > 4
    v += dot(SURFACE_TAM(4), w[4]);
#endif
#if TAM_TEXTURES > 5
    v += dot(SURFACE_TAM(5), w[5]);
#endif
#if TAM_TEXTURES > 6
    v += dot(SURFACE_TAM(6), w[6]);
#endif
#if TAM_TEXTURES > 7
    v += dot(SURFACE_TAM(7), w[7]);
#endif
#undef SURFACE_TAM
#if SURFACE_SHARP
    // The cubic's overshoot beside a stroke is paper, not whiter than paper.
    return clamp(v, 0.0, 1.0);
#else
    return v;
#endif
}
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
