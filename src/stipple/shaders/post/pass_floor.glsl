// The least a full-resolution pass costs on this driver, for `stipple bench` (its pass_floor):
// one texel of the scene's colour read and written, with nothing computed between. The bench
// draws it as the dot search and the dot fill are drawn (passes/dots.py render_floor: a target
// cleared first, the depth test that skips bare paper, the scissor of the object's box), so
// their times less this one are what their own work costs.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
uniform sampler2D t_colour;  // the scene pass's colour

layout(location = 0) out vec4 o_colour;

void main() {
    o_colour = texelFetch(t_colour, ivec2(gl_FragCoord.xy), 0);
}
#endif
