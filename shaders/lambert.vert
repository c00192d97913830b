#version 330
// Plain per-vertex Lambert shading: the benchmark baseline.
#include "lighting.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;

in vec3 in_position;
in vec3 in_normal;

out vec2 v_i;  // intensity of the front side, of the back side

void main() {
    gl_Position = u_proj * (u_mv * vec4(in_position, 1.0));
    vec3 n = u_normal_matrix * in_normal;
    v_i.x = diffuseIntensity(n);
    v_i.y = diffuseIntensity(-n);
}
