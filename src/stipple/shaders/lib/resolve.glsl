// The last step of both screen-space anti-aliasing resolves (post/downsample.glsl,
// post/msaa_resolve.glsl): a mean of samples, each paper brightness and coverage, becomes the
// output colour.

uniform bool u_straight_alpha;  // transparent output: brightness of the covered part alone

vec4 resolved_colour(vec4 mean) {
    float paper = mean.r;
    if (u_straight_alpha && mean.a > 0.0) {
        // paper samples count 1 with coverage 0: take them out of the mean
        paper = clamp((mean.r - (1.0 - mean.a)) / mean.a, 0.0, 1.0);
    }
    return vec4(vec3(paper), mean.a);
}
