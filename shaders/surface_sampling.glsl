// Fragment stage of lapped-texture surface coordinates (see surface_uv.glsl).
// A face carries up to three patch layers; the scene draws it once per layer
// it needs (render/surface.py: the first pass replaces, the others add with
// the depth test on equal), and each pass fetches the TAM once, at the
// layer's own coordinates (trilinear over the pack's own mip chain,
// anisotropic where enabled), and writes its colour times the layer's weight.
// Most faces lie inside one patch and are drawn once: a fragment costs one
// fetch, as with screen-space hatching, wherever no border runs.
//
// Include after tam_sampling.glsl (needs TAM_TEXTURES) or tam_threshold.glsl.

uniform float u_blend;      // half-width of the soft patch border, model units
uniform int u_layer;        // the layer this pass draws (0, 1 or 2)

// Layer weights from the distances beyond the nearest patch: 1 for the nearest,
// falling smoothly to 0 at 2 * u_blend further, normalised to sum to 1.
vec3 surfaceLayerWeights(vec3 distance) {
    float nearest = min(distance.x, min(distance.y, distance.z));
    vec3 w = smoothstep(vec3(0.0), vec3(1.0),
                        1.0 - (distance - vec3(nearest)) / (2.0 * u_blend));
    return w / (w.x + w.y + w.z);
}

// This pass's layer: its coordinates and its weight.
vec2 surfaceLayerUV(vec2 uv0, vec2 uv1, vec2 uv2) {
    return u_layer == 0 ? uv0 : (u_layer == 1 ? uv1 : uv2);
}

float surfaceLayerWeight(vec3 distance) {
    return surfaceLayerWeights(distance)[u_layer];
}
