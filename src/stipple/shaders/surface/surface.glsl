// Surface pass: shades a triangle mesh, carves the stipple pattern out of the solid noise and
// writes the G-buffer the post passes read (paper section 4): colour, camera-space normal, depth.

#include "lib/lighting.glsl"
#include "lib/gbuffer.glsl"

uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;

#if defined VERTEX_SHADER
layout(location = 0) in vec3 a_position;  // object position in the unit cube
layout(location = 1) in vec3 a_normal;

out vec3 v_object_pos;
out vec3 v_normal;
out float v_shade;
out float v_distance;

void main() {
    v_object_pos = a_position;
    v_normal = u_normal_matrix * a_normal;
    // Gouraud shading: lit once per vertex; only used when VERTEX_SHADING is defined.
    v_shade = illumination(v_normal);
    vec4 view = u_model_view * vec4(a_position, 1.0);
    v_distance = -view.z;
    gl_Position = u_projection * view;
}
#endif

#if defined FRAGMENT_SHADER
in vec3 v_object_pos;
in vec3 v_normal;
in float v_shade;
in float v_distance;  // view depth, -z in camera space

void main() {
    vec3 normal = normalize(v_normal);
    // Open meshes show their inside; light it as if it faced us.
    if (!gl_FrontFacing) {
        normal = -normal;
    }
#if defined VERTEX_SHADING
    float shade = v_shade;
#else
    float shade = illumination(normal);
#endif
    // the view depth rides in the normal's alpha (0 on paper): the silhouette pass reads one
    // texel per neighbour instead of two
    write_gbuffer(stipple_point(v_object_pos, normal, shade, v_distance), 1.0, normal,
                  v_distance);
}
#endif
