// A pixel's surface point in camera space, from its depth: for the post passes that work on the
// G-buffer (lib/edges.glsl, dots/search.glsl). The constants come from the projection
// (passes/silhouette_pass.py view_uniforms), for the perspective and orthographic cameras.

uniform vec2 u_target_size;        // pixels of the G-buffer
uniform vec3 u_ndc_to_view;        // view xy = ndc xy * u_ndc_to_view.xy * (depth if .z = 1)
uniform vec4 u_depth_to_distance;  // view depth = (x + y ndc_z) / (z + w ndc_z)

// The view depth (-z in camera space) of window depth ``window_z``.
float view_depth_at(float window_z) {
    float ndc_z = window_z * 2.0 - 1.0;
    return (u_depth_to_distance.x + u_depth_to_distance.y * ndc_z)
         / (u_depth_to_distance.z + u_depth_to_distance.w * ndc_z);
}

// The camera-space position of a pixel's surface point at view depth ``depth``.
vec3 view_position(ivec2 pixel, float depth) {
    vec2 ndc_xy = (vec2(pixel) + 0.5) / u_target_size * 2.0 - 1.0;
    return vec3(ndc_xy * u_ndc_to_view.xy * mix(1.0, depth, u_ndc_to_view.z), -depth);
}

// The unit camera-space direction of a pixel's ray (from the eye through it, or the view
// direction of an orthographic camera), given its view depth.
vec3 view_ray(ivec2 pixel, float depth) {
    return u_ndc_to_view.z > 0.5 ? normalize(view_position(pixel, max(depth, 1.0e-6)))
                                 : vec3(0.0, 0.0, -1.0);
}
