// Diffuse lighting shared by every shading mode. The light is a direction in
// eye space (it stays put while the model turns); intensity 0 = unlit, 1 = lit.
uniform vec3 u_light;     // unit vector towards the light, eye space
uniform float u_ambient;  // intensity of a face turned away from the light

float diffuseIntensity(vec3 normal_eye) {
    float lambert = max(dot(normalize(normal_eye), u_light), 0.0);
    return clamp(u_ambient + (1.0 - u_ambient) * lambert, 0.0, 1.0);
}

// Two-sided lighting: a face seen from behind (an open scan, a single-sided
// sheet) is lit with the normal that faces the viewer.  Per-vertex stages
// light both sides, diffuseIntensity(n) and diffuseIntensity(-n), and the
// fragment stage keeps one by gl_FrontFacing; per-pixel stages flip the
// interpolated normal.  Deciding per fragment, not by the view vector at each
// vertex, keeps closed meshes exactly as before: near a silhouette a visible
// face's vertex normals may point away from the eye, but the face is front.
vec3 viewerSideNormal(vec3 normal_eye, bool front_facing) {
    return front_facing ? normal_eye : -normal_eye;
}
