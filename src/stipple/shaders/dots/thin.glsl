// Round dots, pass 3 of 4 (passes/dots.py), run for a few rounds: screen-space thinning, a
// greedy pick in priority order. Object-fixed points are squashed together on the page where a
// surface turns away, and a thin slab of any point set is only loosely spaced; so twice the
// dots the tone needs are proposed, and a dot is kept when every more needed dot within the
// thinning distance (the larger of the two dots' own) is dropped, and dropped when one of them
// is kept. Each round settles what the last one allows.
//
// The greedy rounds decide the THIN_SLOTS most needed dots of every tile, each against the
// same slots of the tile and its neighbours: where dots are sparse enough to need spacing, a
// tile holds no more. The pick among them is then the exact greedy one, which depends only on
// the dots and their priorities, not on how the screen-fixed tiles cut them, so a dot moving
// from one tile to the next under motion keeps its fate. The last round (THIN_LAST) drops the
// dots still undecided and decides the others, which only dense tones have: dropped where a
// kept dot of the tile or a neighbour, or a more needed one of those others, lies within reach.
// Priorities come from the object-fixed ranks, so under motion only dots on the margin change.
// Drawn at tile resolution, ping-ponging between two tile targets, only on the tiles that hold
// a dot (dots/compact.glsl).

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

// Slots decided greedily. One slot (the first dot of each tile only) is about half the cost
// but lets a second dot of a tile be settled by the last round's rule, which changes as the
// tiles cut the dots differently: 0.82 of the ink stays on ink under a 1 degree turn with one
// slot, 0.85 with three, and a fourth adds 0.002 at a third more cost (docs/quality.md scene).
const int THIN_SLOTS = 3;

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
    vec2 centres[4];
    float reaches[4];
    for (int i = 0; i < 4; ++i) {
        centres[i] = dot_centre(own[i], tile);
        reaches[i] = dot_reach(own[i]);
    }
#if !defined THIN_LAST
    bool beaten[THIN_SLOTS];
    bool blocked[THIN_SLOTS];
    for (int i = 0; i < THIN_SLOTS; ++i) {
        beaten[i] = false;
        blocked[i] = false;
    }
    // the longest reach fits in two tiles (passes/dots.py sizes the tiles so)
    for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
            ivec2 other_tile = tile + ivec2(dx, dy);
            uvec4 others = tile_at(other_tile);
            for (int j = 0; j < THIN_SLOTS; ++j) {
                uint other = others[j];
                bool present = other != DOT_EMPTY && dot_state(other) != DOT_DROPPED;
                bool kept = dot_state(other) == DOT_KEPT;
                vec2 centre = dot_centre(other, other_tile);
                float reach = dot_reach(other);
                for (int i = 0; i < THIN_SLOTS; ++i) {
                    bool near = present && within_reach(centres[i], reaches[i], centre, reach);
                    beaten[i] = beaten[i] || (near && kept);
                    blocked[i] = blocked[i] || (near && dot_key(other) < dot_key(own[i]));
                }
            }
        }
    }
    for (int i = 0; i < THIN_SLOTS; ++i) {
        if (own[i] != DOT_EMPTY && dot_state(own[i]) == DOT_UNDECIDED) {
            decided[i] = with_state(own[i], beaten[i] ? DOT_DROPPED
                                                      : (blocked[i] ? DOT_UNDECIDED : DOT_KEPT));
        }
    }
#else
    for (int i = 0; i < THIN_SLOTS; ++i) {
        if (dot_state(own[i]) == DOT_UNDECIDED) {
            decided[i] = with_state(own[i], DOT_DROPPED);
        }
    }
    // the other dots: dropped near a kept dot of this or a neighbouring tile, or near a more
    // needed other dot of their own tile
    for (int i = THIN_SLOTS; i < 4; ++i) {
        bool dropped = false;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                ivec2 other_tile = tile + ivec2(dx, dy);
                uvec4 others = tile_at(other_tile);
                for (int j = 0; j < THIN_SLOTS; ++j) {
                    dropped = dropped || (dot_state(others[j]) == DOT_KEPT
                                          && within_reach(centres[i], reaches[i],
                                                          dot_centre(others[j], other_tile),
                                                          dot_reach(others[j])));
                }
            }
        }
        for (int j = THIN_SLOTS; j < i; ++j) {
            dropped = dropped || within_reach(centres[i], reaches[i], centres[j], reaches[j]);
        }
        if (own[i] != DOT_EMPTY) {
            decided[i] = with_state(own[i], dropped ? DOT_DROPPED : DOT_KEPT);
        }
    }
#endif
    o_tile = decided;
}
#endif
