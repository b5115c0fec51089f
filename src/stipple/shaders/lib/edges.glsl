// Edge detection on the G-buffer (paper section 4): differences of the camera-space normal and
// of depth between two pixels, thresholded separately. Shared by every post pass that draws
// outlines.
//
// A pixel p lies on a line when the pixels u_reach.x before and u_reach.y after it, along x or
// along y, are separated by an edge: a central difference when the two reaches are equal; the
// line is u_reach.x + u_reach.y pixels wide, centred on the edge.
//
// Between two pixels a and b there is an edge when
//   - one is covered and the other is paper (the outer silhouette);
//   - their unit normals differ by more than u_edge_normal (creases);
//   - one lies off the other's tangent plane by more than u_edge_depth times the depth
//     (occlusions). Measuring depth off the tangent plane, not along the view ray, gives a
//     plane seen at any grazing angle no false edges; dividing by the depth makes the
//     threshold scale with distance.
//
// The view depth comes from the normal target's alpha, one fetch per pixel (scene passes with
// ``writes_view_depth``), or with DEPTH_FROM_TEXTURE from the depth buffer, a second fetch.

uniform sampler2D t_normal;   // camera-space normal; alpha the view depth, 0 on paper and
                              // negated where no outline may start (lib/gbuffer.glsl)
uniform ivec2 u_reach;
uniform float u_edge_normal;
uniform float u_edge_depth;

#include "lib/view_position.glsl"

#if defined DEPTH_FROM_TEXTURE
uniform sampler2D t_depth;         // window-space depth (comparison off)

float view_depth(ivec2 pixel, vec4 normal) {
    return view_depth_at(texelFetch(t_depth, pixel, 0).r);
}
#else
float view_depth(ivec2 pixel, vec4 normal) {
    return normal.a;
}
#endif

// Written without early returns: a software rasteriser runs every branch that the pixels of
// one SIMD group disagree on, so computing everything and selecting is the cheaper form.
bool edge_between(ivec2 a, ivec2 b) {
    vec4 normal_a = texelFetch(t_normal, a, 0);
    vec4 normal_b = texelFetch(t_normal, b, 0);
    float depth_a = view_depth(a, normal_a);
    float depth_b = view_depth(b, normal_b);
    vec3 between = view_position(b, depth_b) - view_position(a, depth_a);
    float off_plane = max(abs(dot(normal_a.xyz, between)), abs(dot(normal_b.xyz, between)));
    bool covered_a = normal_a.a > 0.0;
    bool covered_b = normal_b.a > 0.0;
    bool crease = distance(normal_a.xyz, normal_b.xyz) > u_edge_normal;
    bool occlusion = off_plane > u_edge_depth * min(depth_a, depth_b);
    return (covered_a != covered_b) || (covered_a && covered_b && (crease || occlusion));
}

// 1.0 where pixel p lies on a line, 0.0 elsewhere.
float edge_line(ivec2 p) {
    ivec2 last = ivec2(u_target_size) - 1;
    ivec2 before = ivec2(u_reach.x, 0);
    ivec2 after = ivec2(u_reach.y, 0);
    bool across_x = edge_between(clamp(p - before, ivec2(0), last),
                                 clamp(p + after, ivec2(0), last));
    bool across_y = edge_between(clamp(p - before.yx, ivec2(0), last),
                                 clamp(p + after.yx, ivec2(0), last));
    bool across = across_x || across_y;
#if defined DIAGONAL_REACH
    // Along x and y alone a line at 45 degrees is only 1/sqrt(2) as wide as one along an axis;
    // the diagonals, with the reach divided by sqrt(2), even the width out (wide lines only:
    // below 2.5 pixels no whole-pixel diagonal reach fits).
    ivec2 diagonal_before = ivec2(DIAGONAL_REACH_BEFORE);
    ivec2 diagonal_after = ivec2(DIAGONAL_REACH_AFTER);
    ivec2 flip = ivec2(1, -1);
    across = across
        || edge_between(clamp(p - diagonal_before, ivec2(0), last),
                        clamp(p + diagonal_after, ivec2(0), last))
        || edge_between(clamp(p - diagonal_before * flip, ivec2(0), last),
                        clamp(p + diagonal_after * flip, ivec2(0), last));
#endif
    return across ? 1.0 : 0.0;
}
