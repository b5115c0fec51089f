// Silhouette pass (paper section 4): reads the normal map and depth the scene pass wrote, finds
// edges by differences of normal and depth (lib/edges.glsl) and darkens the stippled colour
// there, giving outer silhouettes and inner creases.
//
// It draws into the colour target itself, with blending, and only where there is a line:
//   colour *= 1 - darkness   (blend DST_COLOR, ZERO: the output is the factor)
//   coverage = max(coverage, line)   (blend ONE, ONE_MINUS_SRC_ALPHA)
// so pixels off the lines cost neither a colour fetch nor a write. Black lines (darkness 1)
// are drawn unblended: the output, (0, 0, 0, 1), is what the blend would leave, and the
// target is not read back (passes/silhouette_pass.py).

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/edges.glsl"

uniform float u_line_darkness;  // 1: black lines

layout(location = 0) out vec4 o_colour;

void main() {
    if (edge_line(ivec2(gl_FragCoord.xy)) == 0.0) {
        discard;
    }
    // a line drawn on the background is ink on paper: it covers the pixel
    o_colour = vec4(vec3(1.0 - u_line_darkness), u_line_darkness > 0.0 ? 1.0 : 0.0);
}
#endif
