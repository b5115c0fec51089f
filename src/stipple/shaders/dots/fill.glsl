// Round dots, pass 3 of 3 (passes/dots.py): the picture. Every pixel within the dot radius of a
// kept centre is inked, over the paper the shade asks for (white; three-tone's grey; solid ink
// in the deepest shadow). Dots are discs on the page, all of one size wherever the surface lies
// and however it is tilted. Tiles are at least a dot diameter wide (plus one pixel for an
// anti-aliased edge), so the dots that can reach a pixel lie in its own tile and the three
// neighbours on its nearer sides. Drawn only where the scene drew (a depth test), so dots end
// at the outline. AA_ANALYTIC: each disc's edge ramps over one pixel from its distance.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

uniform sampler2D t_colour;  // the scene pass's colour: shade, dot record, coverage

layout(location = 0) out vec4 o_colour;

void main() {
    vec2 p = gl_FragCoord.xy;
    vec4 scene = texelFetch(t_colour, ivec2(p), 0);
    ivec2 tile = ivec2(floor(p / TILE));
    vec2 local = p - vec2(tile) * TILE;
    ivec2 side = ivec2(local.x < 0.5 * TILE ? -1 : 1, local.y < 0.5 * TILE ? -1 : 1);
    float radius = 0.5 * u_dot_diameter;
    float black = 0.0;
    float grey = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 t = tile + ivec2(k & 1, k >> 1) * side;
        uvec4 dots = tile_at(t);
        for (int i = 0; i < 4; ++i) {
            vec2 between = dot_centre(dots[i], t) - p;
#if defined AA_ANALYTIC
            float cover = clamp(radius + 0.5 - length(between), 0.0, 1.0);
#else
            float cover = dot(between, between) < radius * radius ? 1.0 : 0.0;
#endif
            cover = dot_state(dots[i]) == DOT_KEPT ? cover : 0.0;
            if (dot_is_grey(dots[i])) {
                grey = max(grey, cover);
            } else {
                black = max(black, cover);
            }
        }
    }
    float brightness = min(dot_background(scene.r), min(1.0 - black, 1.0 - 0.5 * grey));
    o_colour = vec4(vec3(brightness), max(scene.a, max(black, grey)));
}
#endif
