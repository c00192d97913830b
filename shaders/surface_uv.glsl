// Lapped-texture surface coordinates (render/surface/lapped.py): every face carries
// three patch layers, each with its own texture coordinates (model units, u
// along the hatching direction field), and per corner each layer's distance
// beyond the corner's nearest patch.  The blend weights are taken per pixel
// from those interpolated distances, so patch borders are soft but narrow.  Each layer samples the TAM with its own derivatives
// (trilinear over the pack's own mip chain, anisotropic where enabled); a
// layer or a texture with no weight is skipped, so away from borders a pixel
// costs no more than screen-space hatching.
//
// This file: the vertex stage's coordinates; surface_sampling.glsl: the
// fragment stage's blend.

uniform float u_uv_scale;   // TAM tiles per model unit
uniform vec2 u_hatch_axis;  // (cos, sin) of the pack's first hatch angle

// Model-unit (field, perpendicular) coordinates to TAM tiles: the field runs
// along the pack's first hatch angle (y down in the tile image, t up in GL).
vec2 surfaceTileUV(vec2 uv) {
    return u_uv_scale * (mat2(u_hatch_axis.x, -u_hatch_axis.y,
                              u_hatch_axis.y, u_hatch_axis.x) * uv);
}

#ifndef SURFACE_VERTEX_LOD
#define SURFACE_VERTEX_LOD 0  // 1: faces of one layer take the level's scale from the vertex stage
#endif
#if SURFACE_VERTEX_LOD && SURFACE_LAYERS == 1
uniform vec2 u_viewport;          // framebuffer size in pixels
uniform float u_max_anisotropy;   // as surface_sampling.glsl's

// log2 of the factor surfaceGradients() (surface_sampling.glsl) scales a pixel's
// derivatives by, found at a vertex from the chart's tangent along its u (``du``:
// model units per unit of u; v runs along normal x du at the same rate): the
// footprint across the strokes, or along them over u_max_anisotropy, against GL's
// longer derivative.  Interpolated, it is the bias of one implicit-derivative
// fetch, which on llvmpipe costs what a plain texture() does; the same arithmetic
// per pixel, and the fetch at explicit derivatives, cost a 100k-face frame 3 ms more
// (benchmarks/bench_render.py).
float surfaceVertexLodBias(vec3 position, vec3 normal, vec3 du) {
    vec4 clip = u_proj * (u_mv * vec4(position, 1.0));
    vec4 a = u_proj * (u_mv * vec4(du, 0.0));
    vec4 b = u_proj * (u_mv * vec4(cross(normalize(normal), du), 0.0));
    // Window pixels per unit of u and of v (the perspective divide's derivative).
    vec2 half_viewport = 0.5 * u_viewport;
    vec2 qa = half_viewport * (a.xy * clip.w - clip.xy * a.w) / (clip.w * clip.w);
    vec2 qb = half_viewport * (b.xy * clip.w - clip.xy * b.w) / (clip.w * clip.w);
    float det = qa.x * qb.y - qa.y * qb.x;
    if (!(abs(det) > 1e-12)) {
        return 0.0;  // edge-on, or no chart: GL's own level
    }
    // The inverse's rows: how u and v change per pixel along x and y.
    vec2 grad_u = vec2(qb.y, -qb.x) / det;
    vec2 grad_v = vec2(-qa.y, qa.x) / det;
    float along2 = dot(grad_u, grad_u) / (u_max_anisotropy * u_max_anisotropy);
    float across2 = dot(grad_v, grad_v);
    vec2 dx = vec2(grad_u.x, grad_v.x);
    vec2 dy = vec2(grad_u.y, grad_v.y);
    float longer2 = max(max(dot(dx, dx), dot(dy, dy)), 1e-30);
    return 0.5 * log2(max(max(across2, along2) / longer2, 1e-30));
}
#endif
