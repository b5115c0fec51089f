// What the round-dot scene search (lib/dots.glsl) and the dot passes (dots/*.glsl) agree on.

const float DOT_THIN_MAX = 2.0;       // the longest thinning distance, in dot diameters
const float DOT_THIN_SPACING = 0.75;  // the thinning distance times sqrt(dots per pixel wanted)
const float DOT_EXCESS = 2.5;         // dots proposed per dot wanted, room allowing
const float DOT_DENSE_FROM = 0.6;     // dots per disc area where the thinning starts to let go
const float DOT_DENSE_TO = 2.0;       // and where it has
const float DOT_THIN_GAP = 1.5;       // pixels between two discs that must not touch
