#version 330
// Which lapped patch is drawn at each pixel (render/svg/patch_buffers.py): the
// mesh drawn one vertex per face corner, as the sketch shader's SURFACE_UV path
// draws it, carrying the corner's face index and its distances beyond the
// nearest patch, per layer.  (The face comes in as an attribute, not
// gl_PrimitiveID, so the shader also compiles as GLSL ES for the web export.)
uniform mat4 u_mv;
uniform mat4 u_proj;

in vec3 in_position;
in float in_face;
in vec3 in_distance;
flat out float v_face;
out vec3 v_distance;

void main() {
    gl_Position = u_proj * (u_mv * vec4(in_position, 1.0));
    v_face = in_face;
    v_distance = in_distance;
}
