// Volumes drawn by bricks in dvr (see volume/raycast.glsl, BRICK_PASS): the rays' state is
// copied, within one brick's box on screen, to the textures that brick's pass reads while it
// writes the state anew (a pass cannot read the targets it writes).

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
uniform sampler2D t_ray_state;
uniform sampler2D t_ray_gradient;

layout(location = 0) out vec4 o_state;
layout(location = 1) out vec4 o_gradient;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    o_state = texelFetch(t_ray_state, pixel, 0);
    o_gradient = texelFetch(t_ray_gradient, pixel, 0);
}
#endif
