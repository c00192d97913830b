#version 330
// Cartoon shading (Lake, Marshall, Harris, Blackstein, NPAR 2000): the
// per-vertex light intensity is the coordinate into a tiny ramp texture.
// Defines: PER_PIXEL (0 or 1: light per pixel, so the shadow boundary follows
// a smooth curve instead of the triangles); BASE_TEXTURE (0 or 1: the mesh's
// base-colour texture tints the bands).
#ifndef PER_PIXEL
#define PER_PIXEL 0
#endif
#ifndef BASE_TEXTURE
#define BASE_TEXTURE 0
#endif
#include "lighting.glsl"
#include "toon_ramp.glsl"

uniform mat4 u_mv;
uniform mat4 u_proj;
uniform mat3 u_normal_matrix;
uniform float u_use_vertex_color; // 1: tint the ramp by the mesh's colours

in vec3 in_position;
in vec3 in_normal;
in vec3 in_color;
#if BASE_TEXTURE
in vec2 in_uv;
out vec2 v_base_uv;
#endif

#if PER_PIXEL
out vec3 v_normal;
#else
out vec2 v_u;  // ramp coordinate of the front side, of the back side
#endif
out vec3 v_color;

void main() {
    vec4 eye = u_mv * vec4(in_position, 1.0);
    gl_Position = u_proj * eye;
    vec3 normal_eye = u_normal_matrix * in_normal;
#if PER_PIXEL
    v_normal = normal_eye;
#else
    v_u.x = toonCoordinate(diffuseIntensity(normal_eye));
    v_u.y = toonCoordinate(diffuseIntensity(-normal_eye));
#endif
    v_color = mix(vec3(1.0), in_color, u_use_vertex_color);
#if BASE_TEXTURE
    v_base_uv = in_uv;
#endif
}
