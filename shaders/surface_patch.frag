#version 330
// R = face index + 1 (0 = background), G = the interpolated distance
// difference: layer 0 outweighs layer 1 where it is negative (the sketch
// shader's smoothstep crosses one half at zero).
in float v_delta;
out vec2 f_face;

void main() {
    f_face = vec2(float(gl_PrimitiveID + 1), v_delta);
}
