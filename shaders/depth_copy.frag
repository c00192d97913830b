#version 330
// The frame's depth as a colour, texel for texel: WebGL2 cannot read a depth
// buffer back, and the web page's line pass needs it on the CPU to cut the
// lines to their visible runs as render/lines/chains.py does for the previewer
// (which reads its depth directly).
uniform sampler2D u_depth;

out vec4 f_color;

void main() {
    f_color = vec4(texelFetch(u_depth, ivec2(gl_FragCoord.xy), 0).r, 0.0, 0.0, 1.0);
}
