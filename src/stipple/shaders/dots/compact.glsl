// Round dots, pass 2 of 4 (passes/dots.py): the dot records the search left (dots/search.glsl,
// lib/dots.glsl) gathered into tiles, the four most needed of each tile kept, all undecided
// for the thinning (DOTS_UNTHINNED, white noise: all kept, and no thinning runs). A record may
// sit in any of the pixels around its centre, so the pixels one beyond the tile are read too,
// and a dot belongs to the tile its centre lies in.
// Drawn at tile resolution: one fragment per tile. Its depth marks the tiles that hold a dot
// (0) and those that hold none (1): the thinning rounds run only on the former (a depth test
// GREATER, so a software rasteriser skips the empty tiles before shading them; empty tiles stay
// empty in every round, so nothing else needs them).

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"
#include "lib/view_position.glsl"

uniform sampler2D t_colour;  // the dot records (dots/search.glsl): shade, record
uniform sampler2D t_normal;

layout(location = 0) out uvec4 o_tile;

void main() {
    ivec2 tile = this_tile();
    ivec2 origin = tile * DOT_TILE;
    ivec2 last = textureSize(t_colour, 0) - 1;
    // the thinning distance from the tone at the tile's middle, at the tilt to the middle's
    // own ray as the search takes it (lib/dots.glsl): the spacing the tone wants (read once a
    // tile: per dot it costs a software rasteriser two fetches a pixel read, and changes no
    // more under motion)
    ivec2 middle = min(origin + DOT_TILE / 2, last);
    vec4 normal = texelFetch(t_normal, middle, 0);
    float tilt = abs(dot(view_ray(middle, abs(normal.a)), normal.xyz))
               * inversesqrt(max(dot(normal.xyz, normal.xyz), 1.0e-12));
    // (how much closer than the finest cells: 0 wherever the search runs without its
    // close-up copies, render.py close_up)
    float pixel_world = pixel_span(abs(normal.a));
    float wanted = dots_wanted(texelFetch(t_colour, middle, 0).r, tilt, pixel_world,
                               octaves_closer(pixel_world));
    float thinning = thinning_distance(wanted) / u_dot_diameter;
    uvec4 kept = uvec4(DOT_EMPTY);
    for (int y = -1; y <= DOT_TILE; ++y) {
        for (int x = -1; x <= DOT_TILE; ++x) {
            ivec2 pixel = origin + ivec2(x, y);
            vec4 record = texelFetch(t_colour, clamp(pixel, ivec2(0), last), 0);
            vec2 offset = (floor(record.ba * 255.0 + 0.5) + 0.5) / 128.0 - 0.5;
            vec2 in_tile = vec2(pixel - origin) + offset;
            bool mine = record.g > 0.0 && pixel == clamp(pixel, ivec2(0), last)
                     && all(greaterThanEqual(in_tile, vec2(0.0)))
                     && all(lessThan(in_tile, vec2(TILE)));
            if (mine) {
                float priority = 255.0 - floor(record.g * 255.0 + 0.5);
                kept = insert_dot(kept, pack_dot(priority, dots_are_grey(record.r), thinning,
                                                 in_tile));
            }
        }
    }
#if defined DOTS_UNTHINNED
    for (int i = 0; i < 4; ++i) {
        kept[i] = kept[i] == DOT_EMPTY ? kept[i] : with_state(kept[i], DOT_KEPT);
    }
#endif
    o_tile = kept;
    gl_FragDepth = kept.x == DOT_EMPTY ? 1.0 : 0.0;
}
#endif
