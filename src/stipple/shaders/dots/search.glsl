// Round dots, pass 1 of 4 (passes/dots.py), the search: which dot centre, if any, each pixel
// the scene drew holds (lib/dots.glsl), from the G-buffer: the surface point from the view
// depth, the camera-space normal, the shade. Run after the scene pass, once a pixel, rather
// than inside it: a software rasteriser shades whole blocks of pixels for every triangle that
// touches one, so on a mesh of small triangles a search made while drawing them ran several
// times a pixel. Writes the shade (8 bits) and the record (priority code, the centre's offset
// along x and y) for the dot passes after it; they read the coverage from the scene's
// colour. Drawn at the far plane with the depth test GREATER, so bare paper is skipped before
// it is shaded (the view depth comes from the normal target, not from the depth buffer the
// test reads).

#include "lib/fullscreen.glsl"

#if defined FRAGMENT_SHADER
#include "lib/dots.glsl"
#include "lib/view_position.glsl"

uniform sampler2D t_colour;  // the scene pass's colour: shade (16 bits), coverage
uniform sampler2D t_normal;  // camera-space normal; alpha the view depth, 0 on paper,
                             // negated where no outline may start (lib/gbuffer.glsl)
uniform mat4 u_camera_to_object;

layout(location = 0) out vec4 o_record;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 colour = texelFetch(t_colour, pixel, 0);
    vec4 normal = texelFetch(t_normal, pixel, 0);
    // The pixels of a 2x2 block beside the drawn ones run too, for the derivatives the search
    // takes: on paper they get a harmless surface facing the camera, and no dot.
    bool drawn = normal.a != 0.0;
    float view_depth = drawn ? abs(normal.a) : 1.0;
    vec3 surface_normal = drawn ? normalize(normal.xyz) : vec3(0.0, 0.0, 1.0);
    vec3 object_pos = (u_camera_to_object * vec4(view_position(pixel, view_depth), 1.0)).xyz;
    float shade = drawn ? shade_from(colour) : 1.0;
    // along the directions in which the block reaches paper its derivatives mean nothing
    float inside = drawn ? 1.0 : 0.0;
    bvec2 reaches_paper = notEqual(vec2(dFdx(inside), dFdy(inside)), vec2(0.0));
    vec3 record = dot_record(object_pos, surface_normal, shade, view_depth, reaches_paper);
    o_record = vec4(colour.r, record);
}
#endif
