// Round dots, pass 3 of 4 (passes/dots.py), run for a few rounds: screen-space thinning, a
// greedy pick in priority order. Object-fixed points are squashed together on the page where a
// surface turns away, and a thin slab of any point set is only loosely spaced; so twice the
// dots the tone needs are proposed, and a dot is kept when every more needed dot within the
// thinning distance (the larger of the two dots' own) is dropped, and dropped when one of them
// is kept. Each round settles what the last one allows.
//
// The greedy rounds decide the three most needed dots of every tile, each against the same
// dots of the tile and its neighbours: where dots are sparse enough to need spacing, a tile
// holds no more. The pick among them is then the greedy one, which depends only on the dots
// and their priorities, not on how the screen-fixed tiles cut them, so a dot moving from one
// tile to the next under motion keeps its fate. The last round (THIN_LAST) drops the dots
// still undecided and decides the fourth, which only dense tones have: dropped where a kept
// dot of the tile or a neighbour lies within reach. Priorities come from the object-fixed
// ranks, so under motion only dots on the margin change.
//
// Drawn at tile resolution, ping-ponging between two tile targets, only on the tiles that hold
// a dot (a depth test against the compaction's tile mask, dots/compact.glsl: a software
// rasteriser skips the empty ones before shading them). A tile with nothing left to decide
// leaves its loop over the neighbours before the first fetch: a software rasteriser runs both
// sides of an if for a block of 4 x 4 tiles, but leaves a loop once no tile of the block is
// still in it, so the later rounds, in which most blocks are settled, and the last round, in
// which most tiles hold fewer than four dots, cost it less (the thinning of the bunny at
// 1600 x 1200 on llvmpipe: a quarter to a third less, with the same dots). Marking the tiles
// still undecided with the depth test instead saved little (7 %): they lie scattered, and it
// skips only whole blocks too.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

// Slots decided greedily: the first three of the four. The first dot alone costs about two
// thirds as much (the bunny at 1600 x 1200 on llvmpipe), but lets a tile's second dot be
// settled by the last round's rule, which changes as the tiles cut the dots differently: 0.82
// of the ink stays on ink under a 1 degree turn with one slot, 0.85 with three (the
// docs/quality.md scene, centres to 1/8 pixel), and the fourth adds 0.002 at about a third
// more cost.

layout(location = 0) out uvec4 o_tile;

// Whether dots a and b lie within the larger of their thinning distances.
bool within_reach(vec2 a, float reach_a, vec2 b, float reach_b) {
    vec2 between = b - a;
    float limit = max(reach_a, reach_b);
    return dot(between, between) < limit * limit;
}

// For the dot at ``centre`` (thinning distance ``reach``, key ``key``): whether one of the
// three greedy slots of ``others``, tile ``other_tile``, lies within reach and is kept (x), or
// lies within reach and is more needed (y).
bvec2 meets(vec2 centre, float reach, uint key, uvec4 others, ivec2 other_tile) {
    bool kept = false;
    bool needier = false;
    for (int j = 0; j < 3; ++j) {
        uint other = others[j];
        bool near = other != DOT_EMPTY && dot_state(other) != DOT_DROPPED
                 && within_reach(centre, reach, dot_centre(other, other_tile), dot_reach(other));
        kept = kept || (near && dot_state(other) == DOT_KEPT);
        needier = needier || (near && dot_key(other) < key);
    }
    return bvec2(kept, needier);
}

// An undecided ``dot`` after a greedy round: dropped where a kept dot is near (met.x), kept
// where no more needed one is (met.y), else still undecided. Empty and decided slots stay.
uint decide(uint dot, bvec2 met) {
    if (dot == DOT_EMPTY || dot_state(dot) != DOT_UNDECIDED) {
        return dot;
    }
    return with_state(dot, met.x ? DOT_DROPPED : (met.y ? DOT_UNDECIDED : DOT_KEPT));
}

void main() {
    ivec2 tile = this_tile();
    uvec4 own = tile_at(tile);
    uvec4 decided = own;
#if !defined THIN_LAST
    vec2 centres[3];
    float reaches[3];
    bvec2 met[3];
    for (int i = 0; i < 3; ++i) {
        centres[i] = dot_centre(own[i], tile);
        reaches[i] = dot_reach(own[i]);
        met[i] = bvec2(false);
    }
    bool open = false;  // whether a greedy slot is still undecided
    for (int i = 0; i < 3; ++i) {
        open = open || (own[i] != DOT_EMPTY && dot_state(own[i]) == DOT_UNDECIDED);
    }
    // the 5 x 5 tiles around: the longest reach fits in two tiles (passes/dots.py sizes the
    // tiles so)
    for (int n = 0; n < 25; ++n) {
        if (!open) {
            break;  // settled: the loop a software rasteriser leaves (above)
        }
        ivec2 other_tile = tile + ivec2(n % 5 - 2, n / 5 - 2);
        uvec4 others = tile_at(other_tile);
        for (int i = 0; i < 3; ++i) {
            bvec2 now = meets(centres[i], reaches[i], dot_key(own[i]), others, other_tile);
            met[i] = bvec2(met[i].x || now.x, met[i].y || now.y);
        }
    }
    for (int i = 0; i < 3; ++i) {
        decided[i] = decide(own[i], met[i]);
    }
#else
    // the three still undecided are dropped
    for (int i = 0; i < 3; ++i) {
        if (dot_state(own[i]) == DOT_UNDECIDED) {
            decided[i] = with_state(own[i], DOT_DROPPED);
        }
    }
    // the fourth: dropped near a kept dot of this or a neighbouring tile
    bool dropped = false;
    for (int n = 0; n < 9; ++n) {
        if (own.w == DOT_EMPTY) {
            break;  // most tiles hold fewer than four (above)
        }
        ivec2 other_tile = tile + ivec2(n % 3 - 1, n / 3 - 1);
        dropped = dropped || meets(dot_centre(own.w, tile), dot_reach(own.w),
                                   dot_key(own.w), tile_at(other_tile), other_tile).x;
    }
    if (own.w != DOT_EMPTY) {
        decided.w = with_state(own.w, dropped ? DOT_DROPPED : DOT_KEPT);
    }
#endif
    o_tile = decided;
}
#endif
