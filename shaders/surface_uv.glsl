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

