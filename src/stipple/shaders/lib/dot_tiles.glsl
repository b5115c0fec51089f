// Dot centres gathered into tiles of DOT_TILE x DOT_TILE pixels, up to four per tile, for the
// round-dot passes (passes/dots.py). A tile is a uvec4 of packed dots sorted ascending, empty
// slots DOT_EMPTY last. A packed dot, from the top bit down:
//   priority code (8 bits: 0 the most needed dot, 255 empty) | grey (1) |
//   thinning distance (7: 0..127 of DOT_THIN_MAX diameters) | y (7) | x (7) | state (2),
// the centre in 1/128 of the tile; state 0 undecided, 1 kept, 2 dropped (dots/thin.glsl).
// The distance is stored as finely as the centre: a step of it would decide pairs of dots
// near the distance one way or the other as a dot's centre moves from pixel to pixel.
// The bits above the state are the dot's key: sorting by it sorts by priority, and the other
// bits break ties, so two different dots never compare equal. DOT_TILE is a define, so every
// loop over a tile has a fixed length.

#include "lib/dot_tone.glsl"

const float TILE = float(DOT_TILE);
const uint DOT_EMPTY = 0xFFFFFFFFu;
const uint DOT_UNDECIDED = 0u;
const uint DOT_KEPT = 1u;
const uint DOT_DROPPED = 2u;

// ``code``: the priority code (0 the most needed); ``thinning``: the distance in diameters.
// The distance is rounded up or down by a threshold that each dot takes from its own priority
// code (a golden-ratio sequence over the codes): rounded alike, the distances of all the tiles
// of an evenly shaded surface moved by one step at once as the tone changed, and the ink with
// them, in steps of up to 0.023 (4 px dots at 70 % ink) that the calibration's samples could not
// follow. Rounded by each dot's own threshold, a step changes a share of the dots in step with
// the tone, and the ink rises smoothly.
uint pack_dot(float code, bool grey, float thinning, vec2 in_tile) {
    uvec2 position = uvec2(clamp(floor(in_tile / TILE * 128.0), 0.0, 127.0));
    float threshold = fract(code * 0.6180340 + 0.5);
    uint distance = uint(clamp(floor(thinning / DOT_THIN_MAX * 127.0 + threshold), 0.0, 127.0));
    return (uint(code) << 24) | (uint(grey) << 23) | (distance << 16)
         | (position.y << 9) | (position.x << 2);
}

uint dot_key(uint dot) {
    return dot >> 2;
}

uint dot_state(uint dot) {
    return dot & 3u;
}

uint with_state(uint dot, uint state) {
    return (dot & ~3u) | state;
}

// The centre of a packed dot of tile ``tile``, in pixels of the target.
vec2 dot_centre(uint dot, ivec2 tile) {
    vec2 position = vec2(float((dot >> 2) & 127u), float((dot >> 9) & 127u)) + 0.5;
    return (vec2(tile) + position / 128.0) * TILE;
}

bool dot_is_grey(uint dot) {
    return ((dot >> 23) & 1u) == 1u;
}

// The thinning distance in pixels.
float dot_reach(uint dot) {
    return float((dot >> 16) & 127u) / 127.0 * DOT_THIN_MAX * u_dot_diameter;
}

// The four lowest of ``tile`` and ``dot``, sorted; a dot already there is not added twice.
// The copies of one dot found by different pixels share their centre to the bit but may
// differ by one in the priority code (each pixel rounds its own share): the centre decides.
uvec4 insert_dot(uvec4 tile, uint dot) {
    const uint PLACE = 0xFFFCu;  // the centre's bits (y, x)
    if (any(equal(tile & uvec4(PLACE), uvec4(dot & PLACE)))) {
        return tile;
    }
    uint w = min(tile.w, dot);
    uint z = min(tile.z, w);
    w = max(tile.z, w);
    uint y = min(tile.y, z);
    z = max(tile.y, z);
    uint x = min(tile.x, y);
    y = max(tile.x, y);
    return uvec4(x, y, z, w);
}

// The tile textures keep DOT_BORDER empty tiles around the grid, so the passes read their
// neighbours (two tiles at most) without a test for the edge; tile (0, 0) is texel
// (DOT_BORDER, DOT_BORDER).
const int DOT_BORDER = 2;

uniform highp usampler2D t_tiles;

uvec4 tile_at(ivec2 tile) {
    return texelFetch(t_tiles, tile + DOT_BORDER, 0);
}

// The tile this fragment of a tile-resolution pass stands for.
ivec2 this_tile() {
    return ivec2(gl_FragCoord.xy) - DOT_BORDER;
}
