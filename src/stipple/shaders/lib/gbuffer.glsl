// The G-buffer every scene pass writes, surfaces and volumes alike (paper section 4), and the
// stippling of a point that fills it:
//   0 colour: texel dots: paper brightness (1 paper, 0 ink) and coverage;
//             round dots: the shade to 16 bits (red and green, lib/dot_format.glsl) and
//             coverage: the dot search (dots/search.glsl) and the dot passes read it;
//   1 normal: camera-space normal, and in alpha the view depth: 0 on paper, negated where the
//             scene drew but no outline may start (dvr's faint haze).

#include "lib/stipple.glsl"

#if defined FRAGMENT_SHADER  // outputs
#if defined DOTS_ROUND
#include "lib/dot_format.glsl"
#endif

layout(location = 0) out vec4 o_colour;
layout(location = 1) out vec4 o_normal;

struct Stippled {
    float paper;  // round dots: the shade
    vec2 extra;   // round dots: the shade's low bits (green); blue unused
};

// What a stippled point at ``object_pos`` (camera-space ``normal``, ``shade``, ``view_depth``)
// gets. Call it in uniform control flow: texel anti-aliasing takes derivatives.
Stippled stipple_point(vec3 object_pos, vec3 normal, float shade, float view_depth) {
#if defined DOTS_ROUND && !defined TONE_PLAIN
    // the dots themselves are found after the scene pass, once a pixel (dots/search.glsl)
    return Stippled(shade, vec2(shade_low_bits(shade), 0.0));
#else
    return Stippled(stippled_paper(object_pos, normal, shade), vec2(0.0));
#endif
}

void write_gbuffer(Stippled stippled, float coverage, vec3 normal, float outline_depth) {
    o_colour = vec4(stippled.paper, stippled.extra, coverage);
    o_normal = vec4(normal, outline_depth);
}
#endif
