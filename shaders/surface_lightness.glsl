// Texture modulation (Webb et al.'s globe): the surface's own lightness (luma of
// its colour, as displayed) scales the light, so the hatching draws the texture.
// Fragment stage; shared by sketch.frag and tone.frag. Define MODULATE first
// (0 = off, 1 = the mesh's colours, 2 = its base-colour texture).
#if MODULATE == 1
in vec3 v_color;
#endif
#if MODULATE == 2
uniform sampler2D u_base_color;
in vec2 v_base_uv;
#endif

float surfaceLightness() {
#if MODULATE == 2
    // The texture alone: OBJ/MTL files pair it with any diffuse colour.
    vec3 albedo = texture(u_base_color, v_base_uv).rgb;
#elif MODULATE
    vec3 albedo = v_color;
#endif
#if MODULATE
    return dot(albedo, vec3(0.2126, 0.7152, 0.0722));
#else
    return 1.0;
#endif
}
