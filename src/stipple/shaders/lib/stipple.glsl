// The stipple test of paper section 3.1 and its variants. Results are paper brightness:
// 1.0 is white paper, 0.0 is black ink.

// Paper where the noise value does not exceed the shade, ink elsewhere: over uniform noise the
// ink fraction is exactly 1 - shade.
float stipple_test(float noise, float shade) {
    return noise <= shade ? 1.0 : 0.0;
}

// Three-level halftoning with the same noise (paper Fig. 10): light tones mix paper and grey,
// dark tones grey and ink, so the expected brightness is still the shade.
float three_tone_test(float noise, float shade) {
    if (shade >= 0.5) {
        return noise <= 2.0 * shade - 1.0 ? 1.0 : 0.5;
    }
    return noise <= 2.0 * shade ? 0.5 : 0.0;
}

// The tone a style asks for: TONE_PLAIN writes the continuous shade (the reference the
// benchmark compares with), TONE_THREE the three-level test, otherwise the stipple test.
float tone_test(float noise, float shade) {
#if defined TONE_PLAIN
    return shade;
#elif defined TONE_THREE
    return three_tone_test(noise, shade);
#else
    return stipple_test(noise, shade);
#endif
}

#include "lib/noise.glsl"

// What every stippled surface point gets, whatever drew it (mesh or volume ray): paper
// brightness at object position ``object_pos`` with camera-space ``normal`` and ``shade``.
// Anti-aliasing modes extend this one function, so every pass gets them.
float stippled_paper(vec3 object_pos, vec3 normal, float shade) {
    return tone_test(solid_noise(object_pos), shade);
}
