// How two of a pack's levels blend: the previewer's filtered threshold fetch
// (tam_threshold.glsl tamSampleToneFiltered: strokes drawn smaller than the pack,
// a mesh's own UVs) and the quality setting's surface fetches without anisotropic
// filtering (surface_sampling.glsl surfaceSharpTaps).
//
// The levels hold the same tone, the finer with more strokes at the one width.
// Blended linearly over the whole octave (GL's trilinear filter), the strokes the
// coarser level lacks fade through every shade of grey, and wherever the pack is
// drawn between two levels (a surface seen at a slant, hatching drawn smaller than
// the pack) it is covered with grey, beaded ghost strokes that break into specks:
// a face-on ink quad at 1.74 pixels a texel had 36 % of its pixels faint, against
// 21 % at one level.  Blended over the middle half of each octave only, a pixel
// reads one level elsewhere (18 % faint there), at the same tone, and the handover
// stays gradual enough not to add to the strokes' swimming in motion
// (benchmarks/bench_surface.py).

#ifndef TAM_LEVEL_BLEND
#define TAM_LEVEL_BLEND 0.25  // half the share of an octave over which two levels blend
#endif

// The level of detail a fetch takes for GL's `lod` (>= 0): the finer level of its
// octave, plus the share of the coarser one.
float tamLevelBlend(float lod) {
    float base = floor(lod);
    return base + smoothstep(0.5 - TAM_LEVEL_BLEND, 0.5 + TAM_LEVEL_BLEND, lod - base);
}
