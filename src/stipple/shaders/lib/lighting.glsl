// Achromatic lighting of paper section 3.3, shared by surfaces and volumes.
//   linear: I = a + max(L.N, 0) d
//   gamma:  I = a + ((L.N + 1) / 2)^alpha d
// The gamma model wraps light around the terminator, so it never leaves a hard black cut-off;
// alpha > 1 compresses the light tones and widens the dark ones (charcoal), alpha < 1 the reverse.

uniform vec3 u_light_dir;  // camera space, unit length, pointing toward the light
uniform float u_ambient;   // a = a_l a_m
uniform float u_diffuse;   // d = d_l d_m
uniform float u_gamma;     // alpha of the gamma model

float illumination(vec3 normal) {
    float n_dot_l = dot(normalize(normal), u_light_dir);
#if defined GAMMA_LIGHTING
    float diffuse_term = pow(clamp(0.5 * (n_dot_l + 1.0), 0.0, 1.0), u_gamma);
#else
    float diffuse_term = max(n_dot_l, 0.0);
#endif
    return clamp(u_ambient + diffuse_term * u_diffuse, 0.0, 1.0);
}
