// Tone reproduction through a pack's measured tones (shared by the blend and
// the threshold sampling, the previewer and the exported snippets).
//
// The light intensity I (0 = unlit, 1 = fully lit) asks for the darkness
//     D(I) = (1 - I^contrast) * darkest measured tone,
// and the tones are indexed by their measured darkness, not by their number:
// tamToneIndex(D) interpolates between the two measured tones that bracket D,
// with blank paper (darkness 0) as tone -1 below the lightest, so a fully lit
// surface reaches paper white and a pack with uneven tones renders the
// darkness asked for.  Define TAM_TONES before including this file.
//
// Uniforms: u_tam_tones[t] = measured mean darkness of tone t (0 = paper,
// 1 = full ink), lightest first, non-decreasing; u_tam_contrast = 1 for the
// plain mapping, above 1 for darker shadows and mid-tones.

uniform float u_tam_tones[TAM_TONES];
uniform float u_tam_contrast;

// The darkness to draw at light intensity I.
float tamDarkness(float intensity) {
    float lit = pow(clamp(intensity, 0.0, 1.0), u_tam_contrast);
    return (1.0 - lit) * u_tam_tones[TAM_TONES - 1];
}

// Darkness to a tone index in [-1, TAM_TONES-1]: -1 = paper, t = tone t,
// fractions in between, linear in darkness between bracketing tones.
float tamToneIndex(float darkness) {
    float index = -1.0;
    float below = 0.0;
    for (int t = 0; t < TAM_TONES; ++t) {
        float above = u_tam_tones[t];
        index += clamp((darkness - below) / max(above - below, 1e-6), 0.0, 1.0);
        below = above;
    }
    return index;
}
