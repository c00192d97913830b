#version 330
// The hidden-line test of lines.frag (and render/lines/chains.py's CPU twin) at the
// sample points along a frame's line chains, run as a transform-feedback pass:
// the previewer then needs no resolve and read-back of the whole depth buffer
// each frame, which cost more than the rest of the line pass together.
// Samples come in image coordinates (x right, y down, pixels) with their
// window depth; out_visible is 1 where the sample passes the test.
// Defines: MSAA (0 or 1).
#if MSAA
uniform sampler2DMS u_depth;
#else
uniform sampler2D u_depth;
#endif
uniform ivec2 u_size;

in vec3 in_sample;
in vec2 in_normal;
out float out_visible;

void main() {
    float farthest = 0.0;
    for (int k = -1; k <= 1; ++k) {
        ivec2 q = clamp(ivec2(floor(in_sample.xy + float(k) * in_normal)), ivec2(0), u_size - 1);
        q.y = u_size.y - 1 - q.y;  // image rows run down, GL's up
        farthest = max(farthest, texelFetch(u_depth, q, 0).r);
    }
    bool on_screen = all(greaterThanEqual(in_sample.xy, vec2(0.0)))
        && all(lessThan(in_sample.xy, vec2(u_size)));
    out_visible = (on_screen && in_sample.z <= farthest) ? 1.0 : 0.0;
}
