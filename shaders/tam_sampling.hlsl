// HLSL (Shader Model 5; Unity, Unreal, Direct3D) versions of tamgen's sampling
// functions: the same arithmetic as the GLSL the previewer compiles
// (tone_map.glsl, tam_sampling.glsl, tam_threshold.glsl, surface_uv.glsl,
// surface_sampling.glsl), so an engine draws what `tamgen render` draws.
// No entry point: include it, or paste it into a custom node.
//
// Conventions (Direct3D's): texture coordinate v runs down the image, as
// glTF's, Unity's imported meshes' and the images' own rows do; texel 1 =
// paper, 0 = full ink, linear data (import without sRGB); every texture's mip
// chain is the pack's own levels, never regenerated; filter trilinear, wrap.
//
//   Tone:    tamTone(intensity) -> index in [-1, N-1] (-1 = paper) through the
//            measured tones (set tam_tones[] to the manifest's tone_map.u_tam_tones).
//   Blend:   Praun's layout (tone t in channel t % 3 of image t / 3, the packed-rgb
//            export and a glTF asset's images): tamWeightsRGB per vertex, then
//            tamSampleRGB per pixel.
//   Threshold (Webb et al. 2002): tamTone(I) per vertex (interpolated), then
//            tamSampleTone (one fetch; exact at one texel per pixel) or
//            tamSampleToneFiltered per pixel, on the threshold export's
//            Texture2DArray (slice per tone interval: lighter tone, darker tone,
//            stroke span).
//   UVs:     tamScreenUV (screen-space hatching, SV_Position), tamMeshUV (the mesh's
//            own UVs), and lapped surface coordinates: a glTF asset's TEXCOORD layers
//            (in tiles already) or model units through tamSurfaceTileUV, blended per
//            pixel by tamSurfaceLayerWeights* from the layers' interpolated distances.
//
// Define TAM_TONES (the pack's tone count) before including this file.

#ifndef TAM_TONES
#define TAM_TONES 6
#endif
#define TAM_TEXTURES ((TAM_TONES + 2) / 3)

// ------------------------------------------------------------------ tone map

float tam_tones[TAM_TONES];   // measured mean darkness of each tone, lightest first
float tam_contrast;           // 1 = linear; above 1 darker shadows

// The darkness to draw at light intensity I (0 = unlit, 1 = fully lit).
float tamDarkness(float intensity) {
    float lit = pow(saturate(intensity), tam_contrast);
    return (1.0 - lit) * tam_tones[TAM_TONES - 1];
}

// Darkness to a tone index in [-1, TAM_TONES-1]: -1 = paper, t = tone t.
float tamToneIndex(float darkness) {
    float index = -1.0;
    float below = 0.0;
    [unroll] for (int t = 0; t < TAM_TONES; ++t) {
        float above = tam_tones[t];
        index += saturate((darkness - below) / max(above - below, 1e-6));
        below = above;
    }
    return index;
}

float tamTone(float intensity) {
    return tamToneIndex(tamDarkness(intensity));
}

// Diffuse lighting as the previewer's: light in view space, ambient floor.
float tamDiffuse(float3 normalView, float3 lightView, float ambient) {
    float lambert = max(dot(normalize(normalView), lightView), 0.0);
    return saturate(ambient + (1.0 - ambient) * lambert);
}

// ------------------------------------------------------------------ blend of tones

// Vertex stage: the weights of image k's three tones (floor 1 - frac, ceiling
// frac, 0 elsewhere and for the unused channels past the last tone).
float3 tamWeightsRGB(float tone, int k) {
    tone = clamp(tone, -1.0, float(TAM_TONES - 1));
    float3 index = float3(0.0, 1.0, 2.0) + 3.0 * float(k);
    float3 w = max(1.0 - abs(tone - index), 0.0);
    return w * float3(index < float(TAM_TONES));
}

// Fragment stage: one fetch per image, blended; paper gets what the tones leave.
float tamSampleRGB(Texture2D tam[TAM_TEXTURES], SamplerState s, float3 w[TAM_TEXTURES],
                   float2 uv) {
    float v = 1.0;
    [unroll] for (int k = 0; k < TAM_TEXTURES; ++k) {
        v += dot(tam[k].Sample(s, uv).rgb - 1.0, w[k]);
    }
    return v;
}

// The same with explicit derivatives (a surface layer's own, in a branch).
float tamSampleRGBGrad(Texture2D tam[TAM_TEXTURES], SamplerState s, float3 w[TAM_TEXTURES],
                       float2 uv, float2 dx, float2 dy) {
    float v = 1.0;
    [unroll] for (int k = 0; k < TAM_TEXTURES; ++k) {
        v += dot(tam[k].SampleGrad(s, uv, dx, dy).rgb - 1.0, w[k]);
    }
    return v;
}

// ------------------------------------------------------------------ threshold map
// The pack's own images with its strokes turning on one by one between tones
// (tam_threshold.glsl).  The threshold export's Texture2DArray (threshold.dds,
// R16G16B16A16_UNORM, the pack's levels as its mips): slice k is the interval
// from tone k-1 (paper for k = 0) to tone k; R = the lighter tone's image, G =
// the darker tone's, B and A = start and end of the span of the interval in
// which the texel's stroke turns on.

// (slice, fraction): the interval a tone index in [-1, TAM_TONES-1] falls in and
// how far into it; a tone of the pack is the end of its own interval.
float2 tamToneLayer(float tone) {
    float t = clamp(tone, -1.0, float(TAM_TONES - 1));
    float layer = clamp(ceil(t), 0.0, float(TAM_TONES - 1));
    return float2(layer, saturate(t - layer + 1.0));
}

// How far a texel's stroke is on at `fraction` of its interval, over its own
// span widened to `soft` (the tone's change across about a pixel).
float tamStrokeOn(float2 span, float fraction, float soft) {
    float width = clamp(max(span.y - span.x, soft), 1e-6, 1.0);
    float lo = clamp(0.5 * (span.x + span.y) - 0.5 * width, 0.0, 1.0 - width);
    return saturate((fraction - lo) / width);
}

// The TAM value (1 = paper) of one texel of a slice.
float tamToneTexel(float4 texel, float fraction, float soft) {
    return lerp(texel.r, texel.g, tamStrokeOn(texel.ba, fraction, soft));
}

// One filtered fetch (tone: tamTone(intensity), interpolated from the vertices).
// Exact at one texel per pixel and at every tone of the pack.
float tamSampleTone(Texture2DArray layers, SamplerState s, float tone, float2 uv) {
    float2 lf = tamToneLayer(tone);
    return tamToneTexel(layers.Sample(s, float3(uv, lf.x)), lf.y, fwidth(tone));
}

float tamSampleToneGrad(Texture2DArray layers, SamplerState s, float tone, float2 uv,
                        float2 dx, float2 dy) {
    float2 lf = tamToneLayer(tone);
    return tamToneTexel(layers.SampleGrad(s, float3(uv, lf.x), dx, dy), lf.y, fwidth(tone));
}

// The level of detail a fetch takes for the filter's `lod` (>= 0): two of the pack's
// levels blend over the middle half of each octave only, one is read elsewhere
// (as shaders/tam_levels.glsl: blended over the whole octave, the strokes the
// coarser level lacks fade through grey and read as ghosted strokes).
#ifndef TAM_LEVEL_BLEND
#define TAM_LEVEL_BLEND 0.25
#endif
float tamLevelBlend(float lod) {
    float base = floor(lod);
    return base + smoothstep(0.5 - TAM_LEVEL_BLEND, 0.5 + TAM_LEVEL_BLEND, lod - base);
}

// The switch evaluated per level, the two levels then blended (where strokes are
// drawn smaller than the pack's finest level): the level of detail from dx, dy as
// the filter picks it, over the pack's levels 0..maxLevel, blended by tamLevelBlend.
float tamSampleToneFiltered(Texture2DArray layers, SamplerState s, float tone, float2 uv,
                            float2 dx, float2 dy, float maxLevel) {
    uint w, h, n, levels;
    layers.GetDimensions(0, w, h, n, levels);
    float2 size = float2(w, h);
    float rho = max(length(dx * size), length(dy * size));
    float lod = tamLevelBlend(clamp(log2(max(rho, 1e-8)), 0.0, maxLevel));
    float lo = floor(lod);
    float2 lf = tamToneLayer(tone);
    float soft = fwidth(tone);
    float paper = tamToneTexel(layers.SampleLevel(s, float3(uv, lf.x), lo), lf.y, soft);
    if (lod > lo) {
        float next = tamToneTexel(layers.SampleLevel(s, float3(uv, lf.x), lo + 1.0), lf.y, soft);
        paper = lerp(paper, next, lod - lo);
    }
    return paper;
}

// ------------------------------------------------------------------ texture coordinates

// Screen space (the previewer's default): window position scaled by the
// on-screen pixels per tile, centred on the model's screen position.  With
// SV_Position (y down) and v down the image this is the previewer's picture.
float2 tamScreenUV(float2 svPosition, float2 origin, float tilePx) {
    return (svPosition - origin) / tilePx;
}

// The mesh's own UVs, repeated.
float2 tamMeshUV(float2 uv, float repeats) {
    return uv * repeats;
}

// Lapped surface coordinates in model units (u along the field) to TAM tiles:
// the field runs along the pack's first hatch angle, hatchAxis = (cos, sin).
// A glTF asset's layers are in tiles already (and v down): use them as they are.
float2 tamSurfaceTileUV(float2 uvModel, float tilesPerUnit, float2 hatchAxis) {
    return tilesPerUnit * float2(hatchAxis.x * uvModel.x + hatchAxis.y * uvModel.y,
                                 -hatchAxis.y * uvModel.x + hatchAxis.x * uvModel.y);
}

// A face shows, per pixel, the patch layer nearest it (the least interpolated
// distance beyond the nearest patch: the asset's _TAMGEN_DISTANCE), handing
// over to the next across a ramp about 1.5 px wide and at most borderSoft
// (the asset's border_soft) in distance.  lead = distance0 - distance1 (and
// distance0 - distance2), taken per vertex.
float tamSurfaceRamp(float margin, float borderSoft) {
    return saturate(0.5 + margin / clamp(1.5 * fwidth(margin), 1e-7, borderSoft));
}

// Two layers: the weight of layer 1 (layer 0 gets 1 minus it).
float tamSurfaceLayerWeight1(float lead, float borderSoft) {
    return tamSurfaceRamp(lead, borderSoft);
}

// Three layers: the weights of layers 0, 1, 2, summing to 1.
float3 tamSurfaceLayerWeights(float2 lead, float borderSoft) {
    float3 score = float3(0.0, lead);
    float3 margin = score - max(score.yzx, score.zxy);
    float3 w = float3(tamSurfaceRamp(margin.x, borderSoft), tamSurfaceRamp(margin.y, borderSoft),
                      tamSurfaceRamp(margin.z, borderSoft));
    return w / (w.x + w.y + w.z);
}

// The soft alternative for an engine that cross-fades: the asset's
// _TAMGEN_WEIGHTS, interpolated, normalised (the previewer keeps borders hard).
float3 tamSurfaceSoftWeights(float3 weights) {
    return weights / max(weights.x + weights.y + weights.z, 1e-6);
}

// The surface blend of both tone modes over three layers (fewer: pass 0 leads
// that lose, or call the single-layer sampler).  Each layer samples with its
// own derivatives, taken outside any branch.
float tamSampleSurfaceRGB(Texture2D tam[TAM_TEXTURES], SamplerState s, float3 w[TAM_TEXTURES],
                          float2 uv0, float2 uv1, float2 uv2, float2 lead, float borderSoft) {
    float3 lw = tamSurfaceLayerWeights(lead, borderSoft);
    return lw.x * tamSampleRGBGrad(tam, s, w, uv0, ddx(uv0), ddy(uv0))
         + lw.y * tamSampleRGBGrad(tam, s, w, uv1, ddx(uv1), ddy(uv1))
         + lw.z * tamSampleRGBGrad(tam, s, w, uv2, ddx(uv2), ddy(uv2));
}

float tamSampleSurfaceThreshold(Texture2DArray layers, SamplerState s, float tone,
                                float2 uv0, float2 uv1, float2 uv2, float2 lead,
                                float borderSoft) {
    float3 lw = tamSurfaceLayerWeights(lead, borderSoft);
    return lw.x * tamSampleToneGrad(layers, s, tone, uv0, ddx(uv0), ddy(uv0))
         + lw.y * tamSampleToneGrad(layers, s, tone, uv1, ddx(uv1), ddy(uv1))
         + lw.z * tamSampleToneGrad(layers, s, tone, uv2, ddx(uv2), ddy(uv2));
}

// Derivatives for SampleGrad on surface coordinates that make the sampler read two
// of the pack's levels blended over the middle half of each octave only
// (tamLevelBlend), as the previewer's quality setting does on a GPU
// (shaders/surface_sampling.glsl surfaceSharpTaps): trilinear filtering over the
// whole octave ghosts the strokes a coarser level lacks wherever a surface is seen
// at a slant.  dx, dy: the coordinates' ddx, ddy; size: level 0's texels;
// anisotropy: the sampler's MaxAnisotropy (1 for a trilinear sampler).  The outputs
// are the footprint's axes, the shorter one set to the longer over the whole
// number of samples N the sampler takes along it, so that its level is
// log2(longer / N) on any implementation, both scaled to the blended level.
void tamSurfaceGrad(float2 dx, float2 dy, float2 size, float maxLevel, float anisotropy,
                    out float2 gx, out float2 gy) {
    float2 ta = dx * size;
    float2 tb = dy * size;
    float gxx = ta.x * ta.x + tb.x * tb.x;
    float gyy = ta.y * ta.y + tb.y * tb.y;
    float gxy = ta.x * ta.y + tb.x * tb.y;
    float mid = 0.5 * (gxx + gyy);
    float gap = sqrt(max(0.25 * (gxx - gyy) * (gxx - gyy) + gxy * gxy, 0.0));
    float major = sqrt(max(mid + gap, 1e-16));
    float minor = sqrt(max(mid - gap, 0.0));
    float2 axis = abs(gxy) > 1e-12 * (gxx + gyy) ? normalize(float2(gxy, mid + gap - gxx))
                : (gxx >= gyy ? float2(1.0, 0.0) : float2(0.0, 1.0));
    float n = clamp(ceil(major / max(minor, 1e-6 * major) - 1e-3), 1.0, max(anisotropy, 1.0));
    float lod = clamp(log2(major / n), 0.0, maxLevel);
    float scale = exp2(tamLevelBlend(lod) - lod);
    gx = axis * (major * scale) / size;
    gy = float2(-axis.y, axis.x) * (major / n * scale) / size;
}

// The three layers' derivatives by tamSurfaceGrad, taken outside any branch.
struct TamSurfaceGrads { float2 x0, y0, x1, y1, x2, y2; };

TamSurfaceGrads tamSurfaceGrads(float2 uv0, float2 uv1, float2 uv2, float2 size,
                                float maxLevel, float anisotropy) {
    TamSurfaceGrads g;
    tamSurfaceGrad(ddx(uv0), ddy(uv0), size, maxLevel, anisotropy, g.x0, g.y0);
    tamSurfaceGrad(ddx(uv1), ddy(uv1), size, maxLevel, anisotropy, g.x1, g.y1);
    tamSurfaceGrad(ddx(uv2), ddy(uv2), size, maxLevel, anisotropy, g.x2, g.y2);
    return g;
}

// The two surface samplers at the blended level (tamSurfaceGrad): maxLevel, the
// pack's coarsest level; anisotropy, the sampler's MaxAnisotropy.
float tamSampleSurfaceThreshold(Texture2DArray layers, SamplerState s, float tone,
                                float2 uv0, float2 uv1, float2 uv2, float2 lead,
                                float borderSoft, float maxLevel, float anisotropy) {
    uint w, h, n, levels;
    layers.GetDimensions(0, w, h, n, levels);
    TamSurfaceGrads g = tamSurfaceGrads(uv0, uv1, uv2, float2(w, h), maxLevel, anisotropy);
    float3 lw = tamSurfaceLayerWeights(lead, borderSoft);
    return lw.x * tamSampleToneGrad(layers, s, tone, uv0, g.x0, g.y0)
         + lw.y * tamSampleToneGrad(layers, s, tone, uv1, g.x1, g.y1)
         + lw.z * tamSampleToneGrad(layers, s, tone, uv2, g.x2, g.y2);
}

float tamSampleSurfaceRGB(Texture2D tam[TAM_TEXTURES], SamplerState s, float3 w[TAM_TEXTURES],
                          float2 uv0, float2 uv1, float2 uv2, float2 lead, float borderSoft,
                          float maxLevel, float anisotropy) {
    uint tw, th, levels;
    tam[0].GetDimensions(0, tw, th, levels);
    TamSurfaceGrads g = tamSurfaceGrads(uv0, uv1, uv2, float2(tw, th), maxLevel, anisotropy);
    float3 lw = tamSurfaceLayerWeights(lead, borderSoft);
    return lw.x * tamSampleRGBGrad(tam, s, w, uv0, g.x0, g.y0)
         + lw.y * tamSampleRGBGrad(tam, s, w, uv1, g.x1, g.y1)
         + lw.z * tamSampleRGBGrad(tam, s, w, uv2, g.x2, g.y2);
}
