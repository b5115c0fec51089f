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
#include "lib/view_to_object.glsl"

// -- Anti-aliasing inside the stipple test (paper section 3.2 and beyond) --------------------
// Each mode averages stipple tests whose noise values are independent and uniform, with
// weights that sum to one, so the expected brightness stays the shade: the mean tone of a
// drawing does not change, only the dots' edges turn grey.

#if defined AA_TANGENT
// Object-space anti-aliasing (paper section 3.2): AA_SAMPLES stipple tests on a disc in the
// tangent plane, all with the fragment's own shade (the surface taken as locally planar).
uniform float u_aa_radius;      // disc radius in noise coordinate units (texels / N)

float tangent_plane_paper(vec3 coord, vec3 normal, float shade) {
    vec3 n = normalize(u_view_to_object * normal);
    // Of two fixed orthogonal helper vectors take the one less collinear with the normal; two
    // cross products give the frame.
    vec3 helper = abs(n.x) < abs(n.y) ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 tangent = normalize(cross(n, helper));
    vec3 bitangent = cross(n, tangent);
    // A Vogel spiral: AA_SAMPLES points evenly spread over the disc's area.
    float sum = 0.0;
    for (int i = 0; i < AA_SAMPLES; ++i) {
        float radius = u_aa_radius * sqrt((float(i) + 0.5) / float(AA_SAMPLES));
        float angle = float(i) * 2.39996323;  // the golden angle
        vec3 offset = radius * (cos(angle) * tangent + sin(angle) * bitangent);
        sum += tone_test(solid_noise_at(coord + offset), shade);
    }
    return sum / float(AA_SAMPLES);
}
#endif

#if defined AA_ANALYTIC && defined FRAGMENT_SHADER  // derivatives exist in fragment shaders

// A stipple test that ramps from paper to ink over ``width`` of (threshold - noise), in place
// of the step: the same tone levels as tone_test when width -> 0.
float soft_step(float margin, float width) {
    return clamp(margin / width + 0.5, 0.0, 1.0);
}

float tone_ramp(float noise, float shade, float width) {
#if defined TONE_THREE
    if (shade >= 0.5) {
        return 0.5 + 0.5 * soft_step(2.0 * shade - 1.0 - noise, width);
    }
    return 0.5 * soft_step(2.0 * shade - noise, width);
#else
    return soft_step(shade - noise, width);
#endif
}

// Analytic anti-aliasing from the screen-space derivative of the noise coordinate. Call it in
// uniform control flow (derivatives need the whole 2x2 pixel quad).
float analytic_paper(vec3 coord, float shade) {
#if defined NOISE_LINEAR
    // Filtered noise is continuous: smooth the threshold over the noise's change in one pixel.
    float noise = solid_noise_at(coord);
    return tone_ramp(noise, shade, max(fwidth(noise), 1.0e-4));
#else
    // Nearest noise is constant over each texel, so the right value of a pixel is each
    // overlapped texel's test weighted by its overlap. fwidth of the texel coordinate is the
    // pixel's footprint; along each axis the share beyond the nearer texel boundary is
    // clamp(0.5 - distance / footprint, 0, 0.5). The two axes with the largest shares are
    // filtered (bilinearly in the test results: four noise values); the third, mostly the one
    // along the normal, stays sharp.
    vec3 texel = coord * u_noise_res;
    vec3 footprint = max(fwidth(texel), vec3(1.0e-6));
    vec3 f = fract(texel);
    vec3 side = step(0.5, f) * 2.0 - 1.0;  // toward the nearer boundary
    vec3 share = clamp(0.5 - min(f, 1.0 - f) / footprint, 0.0, 0.5);
    vec3 step_a, step_b;
    float share_a, share_b;
    if (share.x <= share.y && share.x <= share.z) {
        step_a = vec3(0.0, side.y, 0.0); share_a = share.y;
        step_b = vec3(0.0, 0.0, side.z); share_b = share.z;
    } else if (share.y <= share.z) {
        step_a = vec3(side.x, 0.0, 0.0); share_a = share.x;
        step_b = vec3(0.0, 0.0, side.z); share_b = share.z;
    } else {
        step_a = vec3(side.x, 0.0, 0.0); share_a = share.x;
        step_b = vec3(0.0, side.y, 0.0); share_b = share.y;
    }
    step_a /= u_noise_res;
    step_b /= u_noise_res;
    float t00 = tone_test(solid_noise_at(coord), shade);
    float t10 = tone_test(solid_noise_at(coord + step_a), shade);
    float t01 = tone_test(solid_noise_at(coord + step_b), shade);
    float t11 = tone_test(solid_noise_at(coord + step_a + step_b), shade);
    return mix(mix(t00, t10, share_a), mix(t01, t11, share_a), share_b);
#endif
}
#endif

// What every stippled surface point gets, whatever drew it (mesh or volume ray): paper
// brightness at object position ``object_pos`` with camera-space ``normal`` and ``shade``.
// Anti-aliasing modes extend this one function, so every pass gets them (the defines come from
// ``style_defines`` and the uniforms from ``bind_noise`` in passes/shading.py). Screen-space
// supersampling and MSAA need nothing here: they run this per sample.
float stippled_paper(vec3 object_pos, vec3 normal, float shade) {
    vec3 coord = noise_coord(object_pos);
#if defined AA_TANGENT && !defined TONE_PLAIN
    return tangent_plane_paper(coord, normal, shade);
#elif defined AA_ANALYTIC && !defined TONE_PLAIN && defined FRAGMENT_SHADER
    return analytic_paper(coord, shade);
#elif defined NOISE_SCREEN
    return tone_test(solid_noise(object_pos), shade);
#else
    return tone_test(solid_noise_at(coord), shade);
#endif
}
