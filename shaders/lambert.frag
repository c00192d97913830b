#version 330
uniform vec3 u_paper;
uniform vec3 u_ink;

in vec2 v_i;
out vec4 f_color;

void main() {
    f_color = vec4(mix(u_ink, u_paper, gl_FrontFacing ? v_i.x : v_i.y), 1.0);
}
