// The solid noise texture of paper section 3.1: uniform values in (0, 1), tiled through space
// with REPEAT and indexed by object position, so dots stay fixed to the object.

uniform sampler3D t_noise;
uniform float u_noise_scale;  // texture periods per object unit
uniform float u_noise_res;    // texels per period

#if defined NOISE_LINEAR
// Trilinear filtering averages neighbouring texels, which piles values up around 0.5 and bends
// the tone curve. This table is the CDF of the filtered values; passing a value through it makes
// the result uniform again, so the stipple test keeps its mean tone.
uniform sampler2D t_noise_cdf;
uniform float u_noise_cdf_size;
#endif

vec3 noise_coord(vec3 object_pos) {
    return object_pos * u_noise_scale;
}

#if defined NOISE_HASHED
// White noise without filtering: each texel's level is a hash of its index and the seed
// (stipple/noise.py white_levels makes the same levels, for the texture of linear filtering,
// the viewer and the tests), which a software rasteriser computes in less time than it
// fetches a texel (the bench's `stipple` mode, the paper's texel test: docs/bench/).
uniform uint u_noise_seed;

// pcg3d (Jarzynski and Olano 2020, "Hash Functions for GPU Rendering"): a linear congruential
// step, then two rounds that mix each input with the product of the other two, an xor-shift
// between them.
uvec3 pcg3d(uvec3 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v ^= v >> 16u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    return v;
}

// The level 0..255 of the texel holding ``coord`` (in periods), repeating as the texture does.
uint white_level(vec3 coord) {
    vec3 texel = floor(coord * u_noise_res);
    texel -= u_noise_res * floor(texel / u_noise_res);
    uvec3 key = uvec3(texel) + u_noise_seed * uvec3(0x9E3779B9u, 0x85EBCA6Bu, 0xC2B2AE35u);
    return pcg3d(key).x >> 24u;
}
#endif

float solid_noise_at(vec3 coord) {
#if defined NOISE_HASHED
    float value = (float(white_level(coord)) + 0.5) / 256.0;
#else
    // 8-bit texel k reads as k / 255; the noise value it stands for is (k + 0.5) / 256.
    float value = texture(t_noise, coord).r * (255.0 / 256.0) + (0.5 / 256.0);
#endif
#if defined NOISE_LINEAR
    float u = (value * (u_noise_cdf_size - 1.0) + 0.5) / u_noise_cdf_size;
    value = texture(t_noise_cdf, vec2(u, 0.5)).r;
#endif
    return value;
}

#if defined NOISE_SCREEN
// --dot-scaling screen for texel dots: texels keep their size on the page. The texel size an
// object unit needs at this depth lies between two octaves of the texture (2^o and 2^(o+1)
// object units per texel); their values are blended by where it lies, in the manner of fractal
// solid textures (Benard et al. 2009), and the blend passed through its own CDF, so the value
// stays uniform and the stipple test keeps its mean tone.
uniform vec4 u_noise_depth;        // object position -> view depth: -(row 2 of the model-view)
uniform vec2 u_noise_pixel_world;  // object units one pixel spans at view depth z: x + y z
uniform float u_texel_pixels;      // pixels a texel spans on the page

// P(a U + b V <= s) for independent uniform U, V and a + b = 1: the CDF of the blend.
float blend_cdf(float s, float a) {
    float lo = min(a, 1.0 - a);
    float hi = max(a, 1.0 - a);
    if (lo < 1.0e-3) {
        return s;
    }
    if (s <= lo) {
        return s * s / (2.0 * lo * hi);
    }
    if (s >= hi) {
        return 1.0 - (1.0 - s) * (1.0 - s) / (2.0 * lo * hi);
    }
    return (2.0 * s - lo) / (2.0 * hi);
}
#endif

float solid_noise(vec3 object_pos) {
#if defined NOISE_SCREEN
    float depth = dot(u_noise_depth, vec4(object_pos, 1.0));
    float texel_world = (u_noise_pixel_world.x + u_noise_pixel_world.y * depth) * u_texel_pixels;
    float level = log2(max(texel_world, 1.0e-12));
    float octave = floor(level);
    float weight = level - octave;
    // another corner of the texture for every octave, so octaves never line up
    vec3 shift = fract(octave * vec3(0.7548776662, 0.5698402910, 0.4142135624));
    float fine = solid_noise_at(object_pos * exp2(-octave) / u_noise_res + shift);
    float coarse = solid_noise_at(object_pos * exp2(-octave - 1.0) / u_noise_res + shift.yzx);
    return blend_cdf((1.0 - weight) * fine + weight * coarse, weight);
#else
    return solid_noise_at(noise_coord(object_pos));
#endif
}
