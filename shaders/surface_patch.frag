#version 330
// R = face index + 1 (0 = background), G = the layer the sketch shader shows: the
// one with the least (frayed) distance beyond the nearest patch (surface_sampling.glsl).
flat in float v_face;
in vec3 v_distance;
out vec4 f_face;

void main() {
    float layer = 0.0;
    float best = v_distance.x;
    if (v_distance.y < best) { layer = 1.0; best = v_distance.y; }
    if (v_distance.z < best) { layer = 2.0; }
    f_face = vec4(v_face + 1.0, layer, 0.0, 1.0);
}
