// The solid noise texture of paper section 3.1: uniform values in (0, 1), tiled through space
// with REPEAT and indexed by object position, so dots stay fixed to the object.

uniform sampler3D t_noise;
uniform float u_noise_scale;  // texture periods per object unit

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

float solid_noise_at(vec3 coord) {
    // 8-bit texel k reads as k / 255; the noise value it stands for is (k + 0.5) / 256.
    float value = texture(t_noise, coord).r * (255.0 / 256.0) + (0.5 / 256.0);
#if defined NOISE_LINEAR
    float u = (value * (u_noise_cdf_size - 1.0) + 0.5) / u_noise_cdf_size;
    value = texture(t_noise_cdf, vec2(u, 0.5)).r;
#endif
    return value;
}

float solid_noise(vec3 object_pos) {
    return solid_noise_at(noise_coord(object_pos));
}
