#version 330
// Silhouette, boundary and crease chains as screen-space quads: core profile
// OpenGL has no wide lines. One instance per segment of a chain (see
// render/chains.py), four corners per instance. Where two segments of a chain
// meet, both quads end on the mitre line of the joint, so the joint is closed
// and nothing overlaps; the ends of a chain are butt ends exactly at the end
// vertex, so a line never pokes past a junction.
uniform mat4 u_mv;
uniform mat4 u_proj;
uniform vec2 u_viewport;     // framebuffer size in pixels
uniform float u_half_width;  // half the line width in pixels
uniform float u_pull;        // model units the edge moves towards the eye before the depth test
uniform float u_ref_depth;   // eye distance where a depth-scaled line has its nominal width
uniform float u_depth_scale; // 1: width falls off with depth (Lake et al.), 0: uniform

in vec2 in_corner;  // x: 0 = first end, 1 = second end; y: -1 / +1 = side
in vec3 in_prev;    // the vertex before in_p0 on the chain (== in_p0 at a chain's start)
in vec3 in_p0;
in vec3 in_p1;
in vec3 in_next;    // the vertex after in_p1 (== in_p1 at a chain's end)

noperspective out vec2 v_centre_px;
flat out vec2 v_normal_px;

const float MITRE_LIMIT = 2.0;  // longest mitre, in half widths; sharper joints are clamped

vec4 project(vec3 p) {
    vec4 eye = u_mv * vec4(p, 1.0);
    eye.xyz -= normalize(eye.xyz) * u_pull;  // along the view ray: same pixel, nearer
    return u_proj * eye;
}

vec2 screen(vec4 c) {
    return (c.xy / c.w * 0.5 + 0.5) * u_viewport;
}

// Offset of a corner at a joint: along the mitre of the two segment directions
// when the chain goes on, along the segment's own normal at a chain end.
vec2 joint_offset(vec2 n, vec2 d, vec2 other, bool has_other, float side, float hw) {
    if (has_other) {
        float len = length(other);
        if (len > 1e-6) {
            vec2 t = normalize(d + other / len);
            if (dot(t, t) > 1e-12) {
                vec2 m = vec2(-t.y, t.x);
                float c = max(dot(m, n), 1.0 / MITRE_LIMIT);
                return m * side * hw / c;
            }
        }
    }
    return n * side * hw;
}

void main() {
    vec4 c0 = project(in_p0);
    vec4 c1 = project(in_p1);
    v_centre_px = vec2(0.0);
    v_normal_px = vec2(0.0);
    if (min(c0.w, c1.w) <= 1e-4) {
        // An end behind the eye (zoomed into the model): no sensible screen
        // quad exists, so drop the edge outside the clip volume.
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec2 s0 = screen(c0);
    vec2 s1 = screen(c1);
    vec2 d = s1 - s0;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x);
    bool first = in_corner.x < 0.5;
    vec4 c = first ? c0 : c1;
    float hw = u_half_width;
    if (u_depth_scale > 0.5) {
        hw *= clamp(u_ref_depth / c.w, 0.25, 4.0);
    }
    vec2 offset_px;
    if (first) {
        bool has_prev = any(notEqual(in_prev, in_p0));
        vec4 cp = project(in_prev);
        vec2 dp = cp.w > 1e-4 ? s0 - screen(cp) : vec2(0.0);
        offset_px = joint_offset(n, d, dp, has_prev, in_corner.y, hw);
    } else {
        bool has_next = any(notEqual(in_next, in_p1));
        vec4 cn = project(in_next);
        vec2 dn = cn.w > 1e-4 ? screen(cn) - s1 : vec2(0.0);
        offset_px = joint_offset(n, d, dn, has_next, in_corner.y, hw);
    }
    v_centre_px = first ? s0 : s1;
    v_normal_px = n;
    gl_Position = vec4(c.xy + offset_px / u_viewport * 2.0 * c.w, c.zw);
}
