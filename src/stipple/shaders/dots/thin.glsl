// Round dots, pass 3 of 4 (passes/dots.py), run for a few rounds: screen-space thinning, a
// greedy pick in priority order. Object-fixed points are squashed together on the page where a
// surface turns away, and a thin slab of any point set is only loosely spaced; so twice the
// dots the tone needs are proposed, and a dot is kept when every more needed dot within the
// thinning distance (the larger of the two dots' own) is dropped, and dropped when one of them
// is kept. Each round settles what the last one allows.
//
// The greedy rounds decide the first (most needed) dot of every tile: where dots are sparse
// enough to need spacing, a tile holds one. The last round (THIN_LAST) drops the first dots
// still undecided and decides the others, which only dense tones have: dropped where a kept
// first dot of the tile or a neighbour, or a more needed dot of the tile, lies within reach.
// Priorities come from the object-fixed ranks, so under motion only dots on the margin change.
// Drawn at tile resolution, ping-ponging between two tile targets.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

layout(location = 0) out uvec4 o_tile;

// Whether dots a and b lie within the larger of their thinning distances.
bool within_reach(vec2 a, float reach_a, vec2 b, float reach_b) {
    vec2 between = b - a;
    float limit = max(reach_a, reach_b);
    return dot(between, between) < limit * limit;
}

void main() {
    ivec2 tile = this_tile();
    uvec4 own = tile_at(tile);
    uvec4 decided = own;
#if !defined THIN_LAST
    uint first = own.x;
    if (first != DOT_EMPTY && dot_state(first) == DOT_UNDECIDED) {
        vec2 centre = dot_centre(first, tile);
        float reach = dot_reach(first);
        bool beaten = false;
        bool blocked = false;
        // the longest reach fits in two tiles (passes/dots.py sizes the tiles so)
        for (int dy = -2; dy <= 2; ++dy) {
            for (int dx = -2; dx <= 2; ++dx) {
                ivec2 other_tile = tile + ivec2(dx, dy);
                uint other = tile_at(other_tile).x;
                bool present = other != DOT_EMPTY && dot_state(other) != DOT_DROPPED;
                bool near = within_reach(centre, reach, dot_centre(other, other_tile),
                                         dot_reach(other));
                beaten = beaten || (present && near && dot_state(other) == DOT_KEPT);
                blocked = blocked || (present && near && dot_key(other) < dot_key(first));
            }
        }
        decided.x = with_state(first, beaten ? DOT_DROPPED
                                             : (blocked ? DOT_UNDECIDED : DOT_KEPT));
    }
#else
    if (dot_state(own.x) == DOT_UNDECIDED) {
        decided.x = with_state(own.x, DOT_DROPPED);
    }
    // the other dots: dropped near a kept first dot of this or a neighbouring tile, or near a
    // more needed dot of their own tile
    vec2 centres[4];
    for (int i = 0; i < 4; ++i) {
        centres[i] = dot_centre(own[i], tile);
    }
    for (int i = 1; i < 4; ++i) {
        uint dot = own[i];
        float reach = dot_reach(dot);
        bool dropped = false;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                ivec2 other_tile = tile + ivec2(dx, dy);
                uint first = tile_at(other_tile).x;
                dropped = dropped || (dot_state(first) == DOT_KEPT
                                      && within_reach(centres[i], reach,
                                                      dot_centre(first, other_tile),
                                                      dot_reach(first)));
            }
        }
        for (int j = 1; j < i; ++j) {
            dropped = dropped || within_reach(centres[i], reach, centres[j], dot_reach(own[j]));
        }
        if (dot != DOT_EMPTY) {
            decided[i] = with_state(dot, dropped ? DOT_DROPPED : DOT_KEPT);
        }
    }
#endif
    o_tile = decided;
}
#endif
