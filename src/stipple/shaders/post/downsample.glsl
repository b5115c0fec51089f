// Resolve of screen-space supersampling (--aa ssaa:K): each output pixel is the box-filtered
// mean of its K x K block of the K-times larger picture. Bilinear taps read two texels per axis
// at once: ceil(K / 2) taps per axis, at the middle of each pair of texels (weight 2 / K) and,
// for odd K, at the centre of the last texel (weight 1 / K); the source must filter LINEAR.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/resolve.glsl"

uniform sampler2D t_colour;       // paper brightness and coverage, SSAA_FACTOR times larger
uniform float u_source_offset;    // source pixels beyond each edge of the picture (a guard band)

layout(location = 0) out vec4 o_colour;

const int PAIRS = SSAA_FACTOR / 2;
const int TAPS = (SSAA_FACTOR + 1) / 2;

float tap_offset(int i) {
    return i < PAIRS ? 2.0 * float(i) + 1.0 : float(SSAA_FACTOR) - 0.5;
}

float tap_weight(int i) {
    return i < PAIRS ? 2.0 / float(SSAA_FACTOR) : 1.0 / float(SSAA_FACTOR);
}

void main() {
    vec2 texel = 1.0 / vec2(textureSize(t_colour, 0));
    vec2 corner = floor(gl_FragCoord.xy) * float(SSAA_FACTOR) + u_source_offset;
    vec4 sum = vec4(0.0);
    for (int j = 0; j < TAPS; ++j) {
        for (int i = 0; i < TAPS; ++i) {
            vec2 at = (corner + vec2(tap_offset(i), tap_offset(j))) * texel;
            sum += tap_weight(i) * tap_weight(j) * texture(t_colour, at);
        }
    }
    o_colour = resolved_colour(sum);
}
#endif
