#version 330
// NEAREST sampling of the ramp makes the hard light/shadow boundary where the
// interpolated coordinate crosses a texel boundary.
// Defines: PER_PIXEL (0 or 1), BASE_TEXTURE (0 or 1: the base-colour texture tints the bands).
#ifndef PER_PIXEL
#define PER_PIXEL 0
#endif
#ifndef BASE_TEXTURE
#define BASE_TEXTURE 0
#endif
#include "lighting.glsl"
#include "toon_ramp.glsl"

uniform sampler2D u_ramp;  // n x 1, texel 0 = deepest shadow, last = fully lit

#if PER_PIXEL
in vec3 v_normal;
#else
in vec2 v_u;
#endif
in vec3 v_color;
#if BASE_TEXTURE
uniform sampler2D u_base_color;
in vec2 v_base_uv;
#endif

out vec4 f_color;

void main() {
#if PER_PIXEL
    float u = toonCoordinate(diffuseIntensity(viewerSideNormal(v_normal, gl_FrontFacing)));
#else
    float u = gl_FrontFacing ? v_u.x : v_u.y;
#endif
    vec3 surface = v_color;
#if BASE_TEXTURE
    surface *= texture(u_base_color, v_base_uv).rgb;
#endif
    f_color = vec4(texture(u_ramp, vec2(clamp(u, 0.0, 1.0), 0.5)).rgb * surface, 1.0);
}
