// Round dots: how many dots a shade needs, and the paper under them. Shared by the scene search
// (lib/dots.glsl) and the dot passes (dots/*.glsl).

#include "lib/dot_format.glsl"

uniform sampler2D t_dot_density;  // dots per disc area for (cover, tilt): the tone calibration
uniform float u_dot_diameter;     // pixels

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

// Dots per disc area (lambda = density * pi r^2) that cover ``cover`` of the area on a surface
// at ``tilt`` (|n . view|), from the calibration measured on this very point set
// (stipple/calibration.py).
float dots_per_area(float cover, float tilt) {
    vec2 size = vec2(textureSize(t_dot_density, 0));
    vec2 uv = (vec2(cover, tilt) * (size - 1.0) + 0.5) / size;
    return texture(t_dot_density, uv).r;
}

// The dots wanted per pixel on the page for ``shade`` at ``tilt``.
float dots_wanted(float shade, float tilt) {
    return dots_per_area(dot_cover(shade), tilt) / (0.7853982 * u_dot_diameter * u_dot_diameter);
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
