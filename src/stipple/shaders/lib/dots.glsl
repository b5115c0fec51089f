// Round dots (--dots round), the search (dots/search.glsl): which dot centre, if any, a pixel
// holds.
//
// Dot centres are points of a periodic object-space set (stipple/pointset.py: one point per
// cell of a DOT_CELLS^3 grid, ranked), so dots stay fixed to the object. A point becomes a dot
// where
//   - it lies in a slab around the surface, measured along the view ray: the projected density
//     of such points is then the same at any tilt of the surface, and the slab is thinner than
//     the spacing of the points drawn, so two dots are never close on the page though far apart
//     in depth;
//   - its rank is below the share of points the local tone needs.
// A point is decided by the pixels around its own projection, with their surface, shade and
// tilt, so a dot is drawn whole or not at all (deciding per pixel of a disc splits discs on
// curved surfaces). The passes in passes/dots.py turn the records into discs of one size.
//
// Constant dot size at any distance: the set is nested (level l holds the points of rank below
// 1/8^l, one per cell of 2^l fine cells), and each pixel searches the coarsest level that
// still holds every point its tone needs. The points drawn depend only on the rank threshold,
// which varies smoothly with the screen footprint and the tone: as the object grows or
// shrinks on the page, dots are added or removed in rank order, never shrunk, grown or swapped.
// Close-ups beyond the finest level blend in copies of the set at finer scales (dot_record).
//
// Written for a software rasteriser as much as for a GPU: every pixel runs the same sequence of
// at most SEARCH_STEPS steps along the slab, and stops once it has walked the slab (most
// pixels need four or five cells; the steps past the walk found nothing, and skipping them
// takes about a tenth off the search on llvmpipe, with the same records).

#include "lib/dot_tone.glsl"
#include "lib/view_to_object.glsl"

uniform sampler3D t_points;         // RGBA8: position in the cell (xyz), rank within the
                                    // level; the levels' grids stacked along z (pointset.py)
uniform mat4 u_lattice_to_clip;    // the point set's axes (object units) -> clip space
uniform vec2 u_screen_size;         // pixels of the target the scene pass draws
uniform vec4 u_eye;                 // object space: the eye (w = 1), or the unit view direction (w = 0)
uniform mat3 u_lattice;             // object axes -> point-set axes (a generic rotation)
// u_cell and u_pixel_world: lib/dot_tone.glsl
uniform float u_dot_capacity;       // dots per pixel the tiles of passes/dots.py hold with room

// DOT_CELLS (cells per side of one period of the point set) and DOT_LEVELS (its grids, DOT_CELLS^3
// cells down to one) are defines from stipple/pointset.py, the one place they are set;
// DOT_FINEST_PIXELS (cells below this on the page get no larger share), DOT_DENSEST_SPACING
// (the spacing of the densest tone, in diameters) and DOT_FINER_FROM (the level-0 cells, in
// that spacing, from which a finer copy of the set blends in) from passes/shading.py; and
// DOT_FINER_COPIES where some pixel of the view may be that close (render.py close_up): the
// close-up's search, whose second walk llvmpipe would run, masked, for every pixel of every
// other view too (a third more time).
const float SLAB_RATIO = 0.6;         // slab thickness over the spacing of the points drawn
const float MAX_SLAB_CELLS = 1.5;     // the walk along the slab covers this many cells
const int SEARCH_STEPS = 6;           // cells walked along the ray
const float MIN_FACING = 0.05;        // the slab along grazing rays is held at 20 times its depth

// One cell of the search: the cell's point becomes this pixel's record if it is the most needed
// point so far that projects within a pixel of this pixel's centre, lies in the slab, and ranks
// within the level below ``share`` (the share of the level's points drawn). Each point is so
// found by the two to four pixels around it: a pixel's own ray may miss the cell of a point
// near the cell's face, and a pixel's one record may go to a more needed point; the copies
// are identical, and the compaction keeps one.
void visit_cell(inout vec3 best, ivec3 cell, int level, float cell_size,
                vec3 surface, vec4 plane, vec4 page, vec3 share_field) {
    int side = DOT_CELLS >> level;
    ivec3 wrapped = cell & (side - 1);
    int depth = 2 * DOT_CELLS - (2 * DOT_CELLS >> level);
    // 8-bit texel k reads as k / 255; it stands for (k + 0.5) / 256
    vec4 texel = texelFetch(t_points, ivec3(wrapped.xy, wrapped.z + depth), 0)
               * (255.0 / 256.0) + (0.5 / 256.0);
    // in the level's cells of the point set's (rotated) axes
    vec3 lattice = vec3(cell) + texel.xyz;
    vec4 clip = u_lattice_to_clip * vec4(lattice * cell_size, 1.0);
    vec2 local = clip.xy / clip.w * page.xy + page.zw;  // from this pixel's lower left corner
    bool near = all(greaterThan(local, vec2(-0.5))) && all(lessThan(local, vec2(1.5)));
    float share = min(share_field.x + dot(share_field.yz, local - 0.5), 1.0);
    float priority = texel.w / share;
    bool take = near && texel.w < share && priority < best.x
             && abs(dot(lattice - surface, plane.xyz)) <= plane.w;
    // the centre, quantised to 1/128 pixel, as the same code from whichever pixel finds it:
    // fine enough that, as the object moves, the distance between two dots changes about as
    // smoothly as their true centres do (1/8 pixel steps put pairs near the thinning distance
    // in and out of reach several times as often)
    vec2 code = min(floor((local + 0.5) * 128.0), vec2(255.0));
    best = take ? vec3(priority, code) : best;
}

// The points of one copy of the set, whose level-0 cells are ``cell`` object units, that give
// ``density`` points per pixel on the page where a pixel spans ``pixel_world``: returns their
// share of the copy's level-0 points; ``level``: the grid searched; ``slab``: its thickness.
float copy_share(float density, float cell, float pixel_world, out int level, out float slab) {
    // Which points: those of rank below ``rank_share`` (of all level-0 points, density rho =
    // 1 / u^3) in a slab ``slab`` thick, where rank_share rho slab w^2 = density. The slab is
    // SLAB_RATIO of the spacing of those points, u rank_share^(-1/3), so what lands on the page
    // is the same at every scale and phase of the levels: a slice of the same relative
    // thickness through a prefix of a progressive blue-noise order, whose prefixes all look
    // alike. The tone calibration, measured at a few scales, then holds at all. Solving
    // density = SLAB_RATIO rank_share^(2/3) (w/u)^2 for the share:
    float cells_per_pixel = cell / pixel_world;
    // (by square roots, not pow, which a software rasteriser computes as an exp2 of a log2 for
    // every pixel: rank_share^(-1/3) is one over the root of its two thirds)
    float two_thirds = density * cells_per_pixel * cells_per_pixel / SLAB_RATIO;
    float root = sqrt(two_thirds);
    float rank_share = two_thirds * root;
    slab = SLAB_RATIO * cell / root;
    float cell_cubed = cell * cell * cell;
    // The densest tones would need cells under a pixel, which put several points in a pixel's
    // one record: the share is held at what cells of DOT_FINEST_PIXELS give, smoothly (the cap
    // is the same at every scale), and at all the points there are; a thicker slab makes up
    // the density.
    float finest = cell / (DOT_FINEST_PIXELS * pixel_world);
    float held = min(rank_share, min(finest * finest * finest, 1.0));
    slab *= rank_share / held;
    rank_share = held;
    // The coarsest level that holds every point of rank below rank_share: 8^-l >= rank_share
    // (floor(log2) from the float's exponent bits: exact, and no transcendental function).
    int octaves = ((floatBitsToInt(1.0 / rank_share) >> 23) & 255) - 127;
    level = clamp(octaves / 3, 0, DOT_LEVELS - 1);
    float cell_size = cell * float(1 << level);
    // Views far beyond the cell scale's range (the object tiny on the page) would need a slab
    // wider than the steps cover: cover what they do, with a larger share for the density.
    if (slab > MAX_SLAB_CELLS * cell_size) {
        slab = MAX_SLAB_CELLS * cell_size;
        rank_share = density * cell_cubed / (slab * pixel_world * pixel_world);
    }
    return rank_share;
}

// Walk the slab of one copy of the set (cells of ``copy_cell`` object units at level 0) for this
// pixel's record: keep in ``best`` the most needed point found.
void walk_slab(inout vec3 best, vec3 object_pos, vec3 ray, vec4 plane, float pixel_world,
               float copy_cell, int level, float slab, vec3 share_field) {
    // Walk the slab's stretch of the ray through the level's cells (3D DDA), SEARCH_STEPS
    // cells. A point this pixel may claim lies up to a pixel and a half aside of its ray, where
    // a tilted surface, and the slab with it, sits deeper or shallower by that much times the
    // tilt's tangent: the stretch walked is so much longer, by up to half a cell each way
    // (the steps cover no more; a point farther off is the claim of a pixel on its other side,
    // whose ray meets the slab at the point's depth).
    float cell_size = copy_cell * float(1 << level);
    float half_slab = 0.5 * slab;
    float facing = plane.w;
    float tilt_tangent = sqrt(max(1.0 - facing * facing, 0.0)) / facing;
    float half_walk = half_slab + min(1.5 * pixel_world * tilt_tangent, 0.5 * cell_size);
    vec3 start = u_lattice * (object_pos - ray * half_walk) / cell_size;
    vec3 along = (u_lattice * ray) * (2.0 * half_walk / cell_size);
    vec3 magnitude = max(abs(along), vec3(1.0e-6));
    ivec3 step_sign = ivec3(sign(along) + vec3(equal(along, vec3(0.0))));
    vec3 t_delta = 1.0 / magnitude;
    ivec3 cell = ivec3(floor(start));
    vec3 to_edge = mix(start - vec3(cell), vec3(cell) + 1.0 - start, greaterThan(along, vec3(0.0)));
    vec3 t_next = to_edge * t_delta;
    // What each cell visited needs, once: the surface point and the slab's tangent plane in
    // the level's cells (the plane's normal and the slab's half depth along it), and the
    // map from normalised device coordinates to this pixel's own frame.
    vec3 surface = u_lattice * object_pos / cell_size;
    vec4 lattice_plane = vec4(u_lattice * plane.xyz, half_slab * facing / cell_size);
    vec2 half_screen = 0.5 * u_screen_size;
    vec4 page = vec4(half_screen, half_screen - floor(gl_FragCoord.xy));
    float t = 0.0;
    for (int i = 0; i < SEARCH_STEPS; ++i) {
        if (t > 1.0) {
            break;  // past the end of the walk
        }
        visit_cell(best, cell, level, cell_size, surface, lattice_plane, page, share_field);
        bool by_x = t_next.x <= t_next.y && t_next.x <= t_next.z;
        bool by_y = !by_x && t_next.y <= t_next.z;
        vec3 axis = vec3(by_x, by_y, !by_x && !by_y);
        t = dot(t_next, axis);
        cell += ivec3(axis) * step_sign;
        t_next += axis * t_delta;
    }
}

// The slope over the page of a share of the points, held to a quarter of the share per pixel:
// a 2x2 quad that straddles an outline or the edge of the stippled tones has no meaningful
// slope; along a direction in which the quad reaches paper it has none.
vec2 share_slope(float share, bvec2 reaches_paper) {
    vec2 slope = clamp(vec2(dFdx(share), dFdy(share)), vec2(-0.25 * share), vec2(0.25 * share));
    return slope * vec2(not(reaches_paper));
}

// The dot record of this pixel: (priority code 1..255, or 0 for none; offset x, offset y), for
// the records' green, blue and alpha (dots/search.glsl); ``reaches_paper``: along x and y,
// whether this pixel's 2x2 block reaches paper (its derivatives there are those of no
// surface).
// The priority code is 255 - 254 q, q the rank over the threshold; the offsets hold the
// centre in 1/128 pixel from -0.5 to 1.5 of this pixel along x and y, codes 0..255.
vec3 dot_record(vec3 object_pos, vec3 normal, float shade, float view_depth,
                bvec2 reaches_paper) {
    bool stippled = shade < EMPTY_SHADE && shade >= SOLID_SHADE;
    vec3 ray = u_eye.w > 0.5 ? normalize(object_pos - u_eye.xyz) : u_eye.xyz;
    // The slab is measured along the ray from the surface's tangent plane, not from this
    // pixel's surface point: each point is so judged the same by every pixel that finds it
    // (the plane through any of them is the same plane, to the curvature over a pixel), and
    // a point near the slab's face does not come and go as the pixels move over the surface.
    // (distance along the ray = distance to the plane / |cos| of the ray to the normal.)
    vec3 object_normal = normalize(u_view_to_object * normal);
    float tilt = abs(dot(ray, object_normal));  // |n . ray|
    vec4 plane = vec4(object_normal, max(tilt, MIN_FACING));
    float pixel_world = pixel_span(view_depth);
    // Close-ups (below): how many octaves closer than the finest cells suit
#if defined DOT_FINER_COPIES
    float closer = octaves_closer(pixel_world);
#else
    float closer = 0.0;
#endif
    // The tone's dots at the tilt to this pixel's own ray, which is what squashes the points
    // on the page and what the calibration's orthographic quads are measured at. (The tilt to
    // the optical axis, |normal.z|, overstates it towards the outline of a perspective view:
    // a sphere drawn at 12 px had up to 0.02 too little ink from it.)
    float wanted = dots_wanted(shade, tilt, pixel_world, closer);
    // Propose more dots than wanted for the thinning to pick from (dots/thin.glsl), as far as
    // the tiles have room: never fewer as the tone darkens (more proposals, a shorter thinning
    // distance), so the ink rises with the dots wanted and the calibration can invert it.
#if defined DOTS_UNTHINNED
    float excess = 1.0;  // white noise: the points as they fall
#else
    float excess = dot_excess(wanted);
#endif
    float density = wanted * clamp(u_dot_capacity / wanted, 1.0, excess);
    // Close-ups: the renderer sizes the cells for views up to ZOOM_IN_ROOM closer than the
    // default framing (render.py dot_cell); closer still, the densest spacing would need more
    // points than the set holds, and a thicker slab (which the calibration has not seen, and
    // the steps do not cover) drew up to 0.1 too much ink at 5 times the default framing and
    // left the dark tones nearly blank at 16. There the search draws copies of the set scaled by
    // 1/2, 1/4, ... instead, as a fractal texture does: the share of the dots drawn from the
    // finer of two copies rises with the octave the view has come closer, so dots come and go
    // one at a time in rank order and none pops; at the end of the octave the coarser copy
    // has none left, and the finer one alone is at the scale the coarser drew at its start.
    // The copies are held by parity (even, odd), so each one's share varies smoothly over the
    // page, as the slope below needs.
    float octave = floor(closer);
    int coarse = int(octave);
    bool coarse_even = (coarse & 1) == 0;
    float even_part = coarse_even ? 1.0 - (closer - octave) : closer - octave;
    float even_cell = u_cell / float(1 << (coarse_even ? coarse : coarse + 1));
    float odd_cell = u_cell / float(1 << (coarse_even ? coarse + 1 : coarse));
    int even_level;
    float even_slab;
    float even_share = copy_share(density * even_part, even_cell, pixel_world, even_level,
                                  even_slab);
    // The share at the point itself, from the share here and its slope over the page: every
    // pixel that finds a point then judges it by the same share, to first order, so a point
    // near the threshold does not come and go as the pixels move over it. (Derivatives of
    // the share of all points, whose level does not matter, before any pixel leaves.)
    vec2 even_slope = share_slope(even_share, reaches_paper);
#if defined DOT_FINER_COPIES
    int odd_level;
    float odd_slab;
    float odd_share = copy_share(density * (1.0 - even_part), odd_cell, pixel_world, odd_level,
                                 odd_slab);
    vec2 odd_slope = share_slope(odd_share, reaches_paper);
#endif
    if (!stippled) {
        return vec3(0.0);
    }
    vec3 best = vec3(2.0, 0.0, 0.0);
    if (even_part > 0.0) {
        vec3 share_field = vec3(even_share, even_slope) * float(1 << (3 * even_level));
        walk_slab(best, object_pos, ray, plane, pixel_world, even_cell, even_level, even_slab,
                  share_field);
    }
#if defined DOT_FINER_COPIES
    if (even_part < 1.0) {
        vec3 share_field = vec3(odd_share, odd_slope) * float(1 << (3 * odd_level));
        walk_slab(best, object_pos, ray, plane, pixel_world, odd_cell, odd_level, odd_slab,
                  share_field);
    }
#endif
    if (best.x > 1.0) {
        return vec3(0.0);
    }
    return vec3(255.0 - floor(best.x * 254.0 + 0.5), best.y, best.z) / 255.0;
}
