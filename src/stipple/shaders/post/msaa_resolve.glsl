// Resolve of multisampling (--aa msaa:K): the mean of each pixel's MSAA_SAMPLES colour samples
// (each shaded on its own, so stipples get grey levels), and for the silhouette pass the normal
// and depth of the pixel's nearest sample. Desktop only: GLSL ES 3.00 has no sampler2DMS.

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/resolve.glsl"

uniform sampler2DMS t_colour_ms;
#if defined RESOLVE_GEOMETRY
uniform sampler2DMS t_normal_ms;
uniform sampler2DMS t_depth_ms;
layout(location = 1) out vec4 o_normal;
#endif

layout(location = 0) out vec4 o_colour;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 sum = vec4(0.0);
    for (int s = 0; s < MSAA_SAMPLES; ++s) {
        sum += texelFetch(t_colour_ms, p, s);
    }
    o_colour = resolved_colour(sum / float(MSAA_SAMPLES));
#if defined RESOLVE_GEOMETRY
    float nearest = 1.0;
    vec4 normal = texelFetch(t_normal_ms, p, 0);
    for (int s = 0; s < MSAA_SAMPLES; ++s) {
        float depth = texelFetch(t_depth_ms, p, s).r;
        if (depth < nearest) {
            nearest = depth;
            normal = texelFetch(t_normal_ms, p, s);
        }
    }
    o_normal = normal;
    gl_FragDepth = nearest;
#endif
}
#endif
