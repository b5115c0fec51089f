// Edge detection on the G-buffer (paper section 4): differences of the camera-space normal and
// of depth between two pixels, thresholded separately. Shared by every post pass that draws
// outlines.
//
// A pixel p lies on a line when the pixels u_reach.x before and u_reach.y after it, along x or
// along y, are separated by an edge: that is a central difference when the two reaches are
// equal, and the line is u_reach.x + u_reach.y pixels wide, centred on the edge.
//
// Between two pixels a and b there is an edge when
//   - one is covered and the other is paper (the outer silhouette);
//   - their unit normals differ by more than u_edge_normal (creases);
//   - each lies off the other's tangent plane by more than u_edge_depth times its depth
//     (occlusions). Measuring depth off the tangent plane, not along the view ray, gives a
//     plane seen at any grazing angle no false edges; dividing by the depth makes the
//     threshold scale with distance.

uniform sampler2D t_normal;          // camera-space normal; alpha 0 on paper
uniform sampler2D t_depth;           // window-space depth (comparison off)
uniform mat4 u_inverse_projection;
uniform vec2 u_target_size;          // pixels of the G-buffer
uniform ivec2 u_reach;
uniform float u_edge_normal;
uniform float u_edge_depth;

vec3 view_position(ivec2 pixel, float depth) {
    vec3 ndc = vec3((vec2(pixel) + 0.5) / u_target_size, depth) * 2.0 - 1.0;
    vec4 position = u_inverse_projection * vec4(ndc, 1.0);
    return position.xyz / position.w;
}

bool edge_between(ivec2 a, ivec2 b) {
    vec4 normal_a = texelFetch(t_normal, a, 0);
    vec4 normal_b = texelFetch(t_normal, b, 0);
    bool covered_a = normal_a.a > 0.5;
    if (covered_a != (normal_b.a > 0.5)) {
        return true;
    }
    if (!covered_a) {
        return false;
    }
    if (distance(normal_a.xyz, normal_b.xyz) > u_edge_normal) {
        return true;
    }
    vec3 position_a = view_position(a, texelFetch(t_depth, a, 0).r);
    vec3 position_b = view_position(b, texelFetch(t_depth, b, 0).r);
    vec3 between = position_b - position_a;
    float off_plane = max(abs(dot(normal_a.xyz, between)), abs(dot(normal_b.xyz, between)));
    return off_plane > u_edge_depth * min(-position_a.z, -position_b.z);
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
    return (across_x || across_y) ? 1.0 : 0.0;
}
