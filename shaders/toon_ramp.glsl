// Light intensity to the coordinate into a toon ramp texture (toon.vert per
// vertex, toon.frag per pixel).
uniform float u_threshold;  // intensity where a 2-band ramp switches
uniform int u_bands;        // texels in the ramp

float toonCoordinate(float i) {
    if (u_bands == 2) {
        // Map the threshold to 0.5, the texel boundary of a 2-texel ramp.
        float t = clamp(u_threshold, 1e-3, 1.0 - 1e-3);
        i = i < t ? 0.5 * i / t : 0.5 + 0.5 * (i - t) / (1.0 - t);
    }
    return i;
}
