// Round dots, pass 4 of 4 (passes/dots.py): the picture. Every pixel within the dot radius of a
// kept centre is inked, over the paper the shade asks for (white; three-tone's grey; solid ink
// in the deepest shadow). Dots are discs on the page, all of one size wherever the surface lies
// and however it is tilted. Tiles are at least a dot diameter wide (plus one pixel for an
// anti-aliased edge), so the dots that can reach a pixel lie in its own tile and the three
// neighbours on its nearer sides. Drawn only where the scene drew (a depth test), so dots end
// at the outline. AA_ANALYTIC: each disc's edge ramps over one pixel from its distance.
// DOT_IDS: instead of the picture, which kept dots cover each pixel the picture inks (vector
// output, stipple/vector/): up to three dot ids (tile index * 4 + slot + 1, 0 for none) and the
// paper under them (1 white, 2 grey, 3 solid ink; 0, the clear value, where the scene drew
// nothing), into an unsigned integer target.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

uniform sampler2D t_colour;  // the scene pass's colour: shade, coverage

#if defined DOT_IDS
uniform int u_dot_tiles_x;   // tiles across the grid, for the ids

layout(location = 0) out uvec4 o_ids;
#else
layout(location = 0) out vec4 o_colour;
#endif

void main() {
    vec2 p = gl_FragCoord.xy;
    vec4 scene = texelFetch(t_colour, ivec2(p), 0);
    ivec2 tile = ivec2(floor(p / TILE));
    vec2 local = p - vec2(tile) * TILE;
    ivec2 side = ivec2(local.x < 0.5 * TILE ? -1 : 1, local.y < 0.5 * TILE ? -1 : 1);
    float radius = 0.5 * u_dot_diameter;
    float black = 0.0;
    float grey = 0.0;
#if defined DOT_IDS
    uvec3 ids = uvec3(0u);
    int found = 0;
#endif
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
#if defined DOT_IDS
            if (cover > 0.0 && found < 3) {
                ids[found] = uint((t.y * u_dot_tiles_x + t.x) * 4 + i) + 1u;
                found += 1;
            }
#endif
            if (dot_is_grey(dots[i])) {
                grey = max(grey, cover);
            } else {
                black = max(black, cover);
            }
        }
    }
#if defined DOT_IDS
    float paper = dot_background(scene.r);
    o_ids = uvec4(ids, paper == 1.0 ? 1u : (paper > 0.0 ? 2u : 3u));
#else
    float brightness = min(dot_background(scene.r), min(1.0 - black, 1.0 - 0.5 * grey));
    o_colour = vec4(vec3(brightness), max(scene.a, max(black, grey)));
#endif
}
#endif
