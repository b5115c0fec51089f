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
// rasteriser skips the empty ones before shading them). Marking, before each later round, only
// the tiles still undecided saves little (7 % of the thinning on the bunny): they lie
// scattered, and a software rasteriser skips only whole blocks of 4 x 4 tiles.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dot_tiles.glsl"

// Slots decided greedily: the first three of the four (one uvec3 of a tile, so the greedy
// rounds compare a dot with three dots at once in vector operations, with no arrays and no
// vector indexed by a variable). The first dot alone costs about two thirds as much (the
// bunny at 1600 x 1200 on llvmpipe), but lets a tile's second dot be settled by the last
// round's rule, which changes as the tiles cut the dots differently: 0.82 of the ink
// stays on ink under a 1 degree turn with one slot, 0.85 with three (the docs/quality.md
// scene, centres to 1/8 pixel), and the fourth adds 0.002 at about a third more cost.

layout(location = 0) out uvec4 o_tile;

// Three packed dots of tile ``tile`` (lib/dot_tiles.glsl), unpacked side by side.
struct Three {
    vec3 x, y;      // centres, pixels of the target
    vec3 reach;     // thinning distances, pixels
    uvec3 key;      // priority order (dot_key)
    bvec3 present;  // not empty and not dropped
    bvec3 kept;
};

Three unpack_three(uvec3 dots, ivec2 tile) {
    Three three;
    three.x = (float(tile.x) + (vec3((dots >> 2u) & 127u) + 0.5) / 128.0) * TILE;
    three.y = (float(tile.y) + (vec3((dots >> 9u) & 127u) + 0.5) / 128.0) * TILE;
    three.reach = vec3((dots >> 16u) & 127u) / 127.0 * DOT_THIN_MAX * u_dot_diameter;
    three.key = dots >> 2u;
    uvec3 state = dots & 3u;
    three.present = bvec3(uvec3(notEqual(dots, uvec3(DOT_EMPTY)))
                          * uvec3(notEqual(state, uvec3(DOT_DROPPED))));
    three.kept = equal(state, uvec3(DOT_KEPT));
    return three;
}

// Whether ``others`` hold a dot within reach of the dot at ``centre`` (the larger of the two
// thinning distances) that is kept (x), or that is more needed than ``key`` (y).
uvec2 meets(vec2 centre, float reach, uint key, Three others) {
    vec3 dx = others.x - centre.x;
    vec3 dy = others.y - centre.y;
    vec3 limit = max(others.reach, vec3(reach));
    uvec3 near = uvec3(others.present) * uvec3(lessThan(dx * dx + dy * dy, limit * limit));
    return uvec2(any(bvec3(near * uvec3(others.kept))),
                 any(bvec3(near * uvec3(lessThan(others.key, uvec3(key))))));
}

// ``a`` where ``pick`` is 0, ``b`` where it is 1 (a select without mix(), which GLSL 3.30 and
// GLSL ES 3.00 offer only for floats).
uvec3 choose(uvec3 a, uvec3 b, uvec3 pick) {
    return a + (b - a) * pick;
}

void main() {
    ivec2 tile = this_tile();
    uvec4 own = tile_at(tile);
    uvec4 decided = own;
#if !defined THIN_LAST
    Three mine = unpack_three(own.xyz, tile);
    // (kept, more needed) within reach, for each of the three
    uvec2 first = uvec2(0u), second = uvec2(0u), third = uvec2(0u);
    // the longest reach fits in two tiles (passes/dots.py sizes the tiles so)
    for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
            ivec2 other_tile = tile + ivec2(dx, dy);
            Three others = unpack_three(tile_at(other_tile).xyz, other_tile);
            first |= meets(vec2(mine.x.x, mine.y.x), mine.reach.x, mine.key.x, others);
            second |= meets(vec2(mine.x.y, mine.y.y), mine.reach.y, mine.key.y, others);
            third |= meets(vec2(mine.x.z, mine.y.z), mine.reach.z, mine.key.z, others);
        }
    }
    uvec3 beaten = uvec3(first.x, second.x, third.x);
    uvec3 blocked = uvec3(first.y, second.y, third.y);
    // undecided dots: dropped if beaten, kept if nothing more needed is near, else undecided
    uvec3 undecided = uvec3(notEqual(own.xyz, uvec3(DOT_EMPTY)))
                    * uvec3(equal(own.xyz & 3u, uvec3(DOT_UNDECIDED)));
    uvec3 state = choose(choose(uvec3(DOT_KEPT), uvec3(DOT_UNDECIDED), blocked),
                         uvec3(DOT_DROPPED), beaten);
    decided.xyz = choose(own.xyz, (own.xyz & ~3u) | state, undecided);
#else
    // the three still undecided are dropped
    uvec3 undecided = uvec3(equal(own.xyz & 3u, uvec3(DOT_UNDECIDED)));
    decided.xyz = choose(own.xyz, (own.xyz & ~3u) | DOT_DROPPED, undecided);
    // the fourth: dropped near a kept dot of this or a neighbouring tile
    vec2 centre = dot_centre(own.w, tile);
    float reach = dot_reach(own.w);
    uint near_kept = 0u;
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
            ivec2 other_tile = tile + ivec2(dx, dy);
            Three others = unpack_three(tile_at(other_tile).xyz, other_tile);
            near_kept |= meets(centre, reach, dot_key(own.w), others).x;
        }
    }
    bool dropped = near_kept != 0u;
    if (own.w != DOT_EMPTY) {
        decided.w = with_state(own.w, dropped ? DOT_DROPPED : DOT_KEPT);
    }
#endif
    o_tile = decided;
}
#endif
