// The G-buffer every scene pass writes, surfaces and volumes alike (paper section 4), and the
// stippling of a point that fills it:
//   0 colour: texel dots: paper brightness (1 paper, 0 ink) and coverage;
//             round dots: the shade, the dot record of lib/dots.glsl (priority code, offset
//             code) and coverage: passes/dots.py draws the discs from it;
//   1 normal: camera-space normal, and in alpha the view depth (0: no outline here).

#include "lib/stipple.glsl"

#if defined FRAGMENT_SHADER  // outputs, and gl_FragCoord in the dot search
#if defined DOTS_ROUND
#include "lib/dots.glsl"
#endif

layout(location = 0) out vec4 o_colour;
layout(location = 1) out vec4 o_normal;

struct Stippled {
    float paper;  // round dots: the shade
    vec2 dot;     // round dots: the record
};

// What a stippled point at ``object_pos`` (camera-space ``normal``, ``shade``, ``view_depth``)
// gets. Call it in uniform control flow: texel anti-aliasing takes derivatives.
Stippled stipple_point(vec3 object_pos, vec3 normal, float shade, float view_depth) {
#if defined DOTS_ROUND && !defined TONE_PLAIN
    return Stippled(shade, dot_record(object_pos, normal, shade, view_depth));
#else
    return Stippled(stippled_paper(object_pos, normal, shade), vec2(0.0));
#endif
}

void write_gbuffer(Stippled stippled, float coverage, vec3 normal, float outline_depth) {
    o_colour = vec4(stippled.paper, stippled.dot, coverage);
    o_normal = vec4(normal, outline_depth);
}
#endif
