// Round dots: how many dots a shade needs, and the paper under them. Shared by the scene search
// (lib/dots.glsl) and the dot passes (dots/*.glsl).

#include "lib/dot_format.glsl"

uniform sampler2D t_dot_density;  // dots per disc area for (cover, tilt) at each of
                                  // DOT_TONE_PHASES level phases, then DOT_CLOSE_PHASES
                                  // phases of close-ups: the calibration
uniform float u_dot_diameter;     // pixels
uniform float u_cell;             // object units of a level-0 cell of the point set
uniform vec2 u_pixel_world;       // object units one pixel spans at view depth z: x + y z

const float EMPTY_SHADE = 0.985;  // from here on: paper
const float SOLID_SHADE = 0.02;   // below: solid ink (dots would cover it all but specks)

// The paper under the dots: white, the grey of three-tone's dark half, or solid ink.
float dot_background(float shade) {
    if (shade < SOLID_SHADE) {
        return 0.0;
    }
#if defined TONE_THREE
    return shade < 0.5 ? 0.5 : 1.0;
#else
    return 1.0;
#endif
}

// Three-tone: whether the dots of this shade are grey (light half) or black (over grey).
bool dots_are_grey(float shade) {
#if defined TONE_THREE
    return shade >= 0.5;
#else
    return false;
#endif
}

// The share of the area the dots of this shade must cover: ink, or three-tone's grey in the
// light half and black over the grey in the dark half, so the mean brightness is the shade.
float dot_cover(float shade) {
#if defined TONE_THREE
    return shade >= 0.5 ? 2.0 * (1.0 - shade) : 1.0 - 2.0 * shade;
#else
    return 1.0 - shade;
#endif
}

const int MAX_FINER_COPIES = 12;  // close-ups: copies down to 1/4096 of the set's scale

// The object units a pixel at view depth ``view_depth`` spans (held off zero for the paper a
// tile's middle may be on, at depth 0).
float pixel_span(float view_depth) {
    return max(u_pixel_world.x + u_pixel_world.y * view_depth, 1.0e-20);
}

// How many octaves of scale a pixel spanning ``pixel_world`` is closer than the point set's
// finest cells suit (0 where they do), from DOT_FINER_FROM of the densest spacing drawn: there
// the search blends in copies of the set at finer scales (lib/dots.glsl).
float octaves_closer(float pixel_world) {
    float spacing = max(DOT_FINEST_PIXELS, DOT_DENSEST_SPACING * u_dot_diameter);
    return clamp(log2(u_cell / (DOT_FINER_FROM * spacing * pixel_world)), 0.0,
                 float(MAX_FINER_COPIES));
}

// Where within an octave of scale the point set's cells fall on a pixel spanning
// ``pixel_world``, 0..1: the levels repeat every octave, but what a tone draws is not quite the
// same at every phase of them (the share of a level's points it takes runs from an eighth to
// all), so the calibration is measured at several (calibration.py level_phase).
float level_phase(float pixel_world) {
    return fract(log2(u_cell / pixel_world));
}

// One block of the calibration's rows (``height`` of them, ``tilts`` a phase), at ``phase``
// (0..1 around the octave) of ``count`` phases from block ``first`` on, read between the two
// phases either side (they wrap around).
float phase_table(float u, float row, float height, float tilts, float first, float count,
                  float phase) {
    float at = phase * count;
    float below = floor(at);
    float above = mod(below + 1.0, count);
    float lower = texture(t_dot_density, vec2(u, ((first + below) * tilts + row) / height)).r;
    float upper = texture(t_dot_density, vec2(u, ((first + above) * tilts + row) / height)).r;
    return mix(lower, upper, at - below);
}

// Dots per disc area (lambda = density * pi r^2) that cover ``cover`` of the area on a surface
// at ``tilt`` (|n . view|), from the calibration measured on this very point set
// (stipple/calibration.py). Its rows are blocks of tilts: DOT_TONE_PHASES tables at the level
// phases, then DOT_CLOSE_PHASES at the phases of a close-up's blend (``closer`` octaves past
// the finest cells; its fraction is how far the finer copy has blended in). Over the first
// octave of close-ups the two mix: at its start the search draws what the level tables measured.
float dots_per_area(float cover, float tilt, float phase, float closer) {
    vec2 size = vec2(textureSize(t_dot_density, 0));
    float tilts = size.y / float(DOT_TONE_PHASES + DOT_CLOSE_PHASES);
    float u = (cover * (size.x - 1.0) + 0.5) / size.x;
    float row = tilt * (tilts - 1.0) + 0.5;
    float far = phase_table(u, row, size.y, tilts, 0.0, float(DOT_TONE_PHASES), phase);
    if (closer <= 0.0) {
        return far;
    }
    float near = phase_table(u, row, size.y, tilts, float(DOT_TONE_PHASES),
                             float(DOT_CLOSE_PHASES), fract(closer));
    return mix(far, near, min(closer, 1.0));
}

// The dots wanted per pixel on the page for ``shade`` at ``tilt``, on a pixel spanning
// ``pixel_world`` that is ``closer`` octaves past the finest cells (octaves_closer).
float dots_wanted(float shade, float tilt, float pixel_world, float closer) {
    return dots_per_area(dot_cover(shade), tilt, level_phase(pixel_world), closer)
         / (0.7853982 * u_dot_diameter * u_dot_diameter);
}


// How far the thinning (dots/thin.glsl) spaces dots apart, in pixels: DOT_THIN_SPACING over the
// square root of the dots wanted per pixel, up to DOT_THIN_MAX diameters, and tapering to none
// over dense tones (lambda DOT_DENSE_FROM to DOT_DENSE_TO dots per disc area), where discs
// overlap anyway and thinning would only make the ink depend on how the proposals happen to
// fall. The taper is wide: the ink rises steeply as the thinning lets go, and a gentle slope
// is what the calibration's table can follow.
float dot_sparseness(float wanted) {
    float lambda = wanted * 0.7853982 * u_dot_diameter * u_dot_diameter;
    return clamp((DOT_DENSE_TO - lambda) / (DOT_DENSE_TO - DOT_DENSE_FROM), 0.0, 1.0);
}

// Dots proposed per dot wanted: DOT_EXCESS at light tones; over dense tones the extra stays a
// constant number of dots (what DOT_DENSE_FROM asks), so the proposals still grow with the
// tone where the thinning lets go.
float dot_excess(float wanted) {
    float lambda = wanted * 0.7853982 * u_dot_diameter * u_dot_diameter;
    return 1.0 + (DOT_EXCESS - 1.0) * min(1.0, DOT_DENSE_FROM / max(lambda, 1.0e-6));
}

float thinning_distance(float wanted) {
    float spacing = DOT_THIN_SPACING * inversesqrt(max(wanted, 1.0e-6));
    float apart = u_dot_diameter + DOT_THIN_GAP;
    return min(spacing, min(apart, DOT_THIN_MAX * u_dot_diameter)) * dot_sparseness(wanted);
}
