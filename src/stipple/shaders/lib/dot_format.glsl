// What the scene pass, the round-dot search (lib/dots.glsl) and the dot passes (dots/*.glsl)
// agree on.

const float DOT_THIN_MAX = 2.0;       // the longest thinning distance, in dot diameters
const float DOT_THIN_SPACING = 0.75;  // the thinning distance times sqrt(dots per pixel wanted)
const float DOT_EXCESS = 2.5;         // dots proposed per dot wanted, room allowing
const float DOT_DENSE_FROM = 0.6;     // dots per disc area where the thinning starts to let go
const float DOT_DENSE_TO = 2.0;       // and where it has
const float DOT_THIN_GAP = 1.5;       // pixels between two discs that must not touch

// The shade rides in the colour target's 8-bit red and, for the dot search, its remainder in
// green: read back to about 1/65000, so the tone's share of points changes as smoothly as the
// shade does (8 bits alone would move it in steps of a few per cent).
float shade_low_bits(float shade) {
    return shade * 255.0 - floor(shade * 255.0 + 0.5) + 0.5;
}

float shade_from(vec4 colour) {
    return (floor(colour.r * 255.0 + 0.5) + colour.g - 0.5) / 255.0;
}
