#version 330
// Hidden-line test against the mesh's depth, made on the edge's centre line
// rather than per fragment: the quad's own fragments would otherwise sink
// into the surface beside a silhouette, where depth changes steeply.
// The line is kept where it is no farther than the farthest surface at its
// centre pixel and one pixel to either side across the line: an edge on the
// outline always has background or the far side of the fold beside it.
// Looking only across (not along) the line keeps a line that runs behind an
// occluder from showing a pixel past the occluder's outline.
// render/lines/chains.py has already cut the lines to their visible runs with this
// same test on the CPU; repeating it here costs little and keeps every
// fragment honest against the multisampled depth.
// Defines: MSAA (0 or 1).
#if MSAA
uniform sampler2DMS u_depth;
#else
uniform sampler2D u_depth;
#endif
uniform vec3 u_line_color;

noperspective in vec2 v_centre_px;
flat in vec2 v_normal_px;
out vec4 f_color;

void main() {
    ivec2 size = textureSize(u_depth
#if !MSAA
        , 0
#endif
    );
    float farthest = 0.0;
    for (int k = -1; k <= 1; ++k) {
        ivec2 q = clamp(ivec2(floor(v_centre_px + float(k) * v_normal_px)), ivec2(0), size - 1);
        farthest = max(farthest, texelFetch(u_depth, q, 0).r);
    }
    if (gl_FragCoord.z > farthest) {
        discard;
    }
    f_color = vec4(u_line_color, 1.0);
}
