// Silhouette pass (paper section 4): reads the G-buffer the scene pass wrote (stippled colour,
// normal map, depth), finds edges by differences of normal and depth (lib/edges.glsl) and
// darkens the colour there, giving outer silhouettes and inner creases.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/edges.glsl"

uniform sampler2D t_colour;     // paper brightness, coverage
uniform float u_line_darkness;  // 1: black lines

layout(location = 0) out vec4 o_colour;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 colour = texelFetch(t_colour, p, 0);
    float line = edge_line(p);
    float paper = colour.r * (1.0 - u_line_darkness * line);
    // a line drawn on the background is ink on paper: it covers the pixel
    float coverage = max(colour.a, u_line_darkness > 0.0 ? line : 0.0);
    o_colour = vec4(vec3(paper), coverage);
}
#endif
