#version 330
// Silhouette, boundary and crease lines as screen-space quads: core profile
// OpenGL has no wide lines. The lines arrive already chained, cut to their
// visible runs and cleaned of hooks on the CPU (render/lines/chains.py), in window
// coordinates: one instance per segment of a run, four corners per instance.
// Where two segments of a run meet, both quads end on the mitre line of the
// joint, so the joint is closed and nothing overlaps; the ends of a run are
// butt ends exactly at its end point, so a line never pokes past a junction.
uniform vec2 u_viewport;     // framebuffer size in pixels
uniform float u_half_width;  // half the line width in pixels
uniform float u_ref_depth;   // eye distance where a depth-scaled line has its nominal width
uniform float u_depth_scale; // 1: width falls off with depth (Lake et al.), 0: uniform

in vec2 in_corner;  // x: 0 = first end, 1 = second end; y: -1 / +1 = side
// Window x, y (pixels, y up), depth z (0..1) and eye distance w of: the point
// before p0 on the run (== p0 at a run's start), p0, p1, the point after p1
// (== p1 at a run's end).
in vec4 in_prev;
in vec4 in_p0;
in vec4 in_p1;
in vec4 in_next;

noperspective out vec2 v_centre_px;
flat out vec2 v_normal_px;

const float MITRE_LIMIT = 2.0;  // longest mitre, in half widths; sharper joints are clamped

// Offset of a corner at a joint: along the mitre of the two segment directions
// when the run goes on, along the segment's own normal at a run's end.
vec2 joint_offset(vec2 n, vec2 d, vec2 other, float side, float hw) {
    float len = length(other);
    if (len > 1e-6) {
        vec2 t = d + other / len;
        if (dot(t, t) > 1e-6) {
            t = normalize(t);
            vec2 m = vec2(-t.y, t.x);
            float c = max(dot(m, n), 1.0 / MITRE_LIMIT);
            return m * side * hw / c;
        }
    }
    return n * side * hw;
}

void main() {
    vec2 s0 = in_p0.xy;
    vec2 s1 = in_p1.xy;
    vec2 d = s1 - s0;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x);
    bool first = in_corner.x < 0.5;
    vec4 p = first ? in_p0 : in_p1;
    float hw = u_half_width;
    if (u_depth_scale > 0.5) {
        hw *= clamp(u_ref_depth / p.w, 0.25, 4.0);
    }
    vec2 other = first ? s0 - in_prev.xy : in_next.xy - s1;
    vec2 offset_px = joint_offset(n, d, other, in_corner.y, hw);
    v_centre_px = p.xy;
    v_normal_px = n;
    vec2 ndc = (p.xy + offset_px) / u_viewport * 2.0 - 1.0;
    gl_Position = vec4(ndc, p.z * 2.0 - 1.0, 1.0);
}
