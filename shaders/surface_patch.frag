#version 330
// R = face index + 1 (0 = background), G = the interpolated distance
// difference: layer 0 outweighs layer 1 where it is negative (the sketch
// shader's smoothstep crosses one half at zero).
flat in float v_face;
in float v_delta;
out vec4 f_face;

void main() {
    f_face = vec4(v_face + 1.0, v_delta, 0.0, 1.0);
}
