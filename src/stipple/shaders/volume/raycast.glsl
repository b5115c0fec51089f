// Volume pass (paper section 3.4): casts one ray per pixel through a scalar 3D texture and
// writes the same G-buffer as the surface pass (colour; camera-space normal with the view depth
// in its alpha; the depth buffer, from the hit's clip-space z), so the post passes
// (silhouettes, anti-aliasing resolve) treat a volume like any surface.
//
// The proxy geometry is the box around the visible bricks; its back faces are rasterised, so
// every covered pixel runs this shader once, also when the camera is inside the box. Rays are
// marched in texture coordinates; lighting, noise and the stipple test come from shaders/lib,
// indexed by the sample's object position (the unit cube, as meshes), so dots stay on the
// anatomy and match a mesh's dot size.
//
// Modes (defines): ISO_MODE, the first entry of the ray into the scalar ranges, refined by
// bisection and shaded from the gradient like a surface; DVR_MODE, front-to-back compositing
// of shade and opacity with early ray termination, then one stipple test per pixel at the
// position where the accumulated opacity reaches one half (COMPOSITE: a stipple test per
// sample instead, composited into greys). DVR_RAMP: no ranges, opacity ramps up over u_ramp.
//
// Empty space is skipped brick by brick: t_bricks holds one texel per brick (1: the brick may
// hold something this mode draws, 0: nothing), from a min/max grid computed on the CPU.
//
// BRICKED: a volume too large for one 3D texture is drawn by texture bricks, each its own
// texture holding a core of voxels and an apron around it. The bricks are walked front to back,
// one pass (BRICK_PASS) per brick over the part of the proxy box inside its core, and each
// ray's state is carried from brick to brick in t_ray_state and t_ray_gradient; BRICK_RESOLVE
// then reads what the rays gathered and finishes every pixel as the unbricked pass does.
// Samples stay on the one lattice of the whole ray (from the proxy box's entry), so the picture
// is the unbricked one. In iso a brick examines every step that touches its core (the apron
// serves the samples beyond it) and keeps its first hit; a ray that has hit is done. In dvr each
// sample belongs to the brick whose core holds it (the normal of a ray that never reaches half
// opacity is then its opacity-weighted mean gradient); a ray at full opacity is done.

#include "lib/lighting.glsl"
#include "lib/gbuffer.glsl"

// MAX_RANGES, the length of u_ranges, is defined by the loader from the one constant in
// stipple/passes/volume_pass.py (python -m stipple.gpu.programs ... -D MAX_RANGES=8).
#ifndef MAX_RANGES
#error "MAX_RANGES must be defined by the shader loader"
#endif

uniform mat4 u_mvp;              // object -> clip
uniform mat4 u_model_view;       // object -> camera
uniform mat4 u_tex_to_object;    // texture coordinates -> object (unit cube)
uniform vec3 u_box_min;          // the proxy box, in texture coordinates
uniform vec3 u_box_max;
#if defined BRICKED
uniform vec3 u_core_min;         // the brick's core, in the whole volume's texture coordinates
uniform vec3 u_core_max;         // (beyond 0 and 1 where the core reaches the volume's faces)
#endif

#if defined VERTEX_SHADER
layout(location = 0) in vec3 a_position;  // a corner of [0, 1]^3

void main() {
#if defined BRICKED
    vec3 tex = mix(max(u_box_min, u_core_min), min(u_box_max, u_core_max), a_position);
#else
    vec3 tex = mix(u_box_min, u_box_max, a_position);
#endif
    gl_Position = u_mvp * (u_tex_to_object * vec4(tex, 1.0));
}
#endif

#if defined FRAGMENT_SHADER
uniform mat4 u_inv_mvp;           // clip -> object
uniform mat4 u_object_to_tex;     // object -> texture coordinates
uniform mat3 u_covector_to_camera;// texture-space gradient -> camera-space normal
uniform vec4 u_viewport;          // x, y, width, height of the whole picture
uniform vec3 u_dims;              // voxels along x, y, z
uniform vec3 u_voxel_length;      // texture units -> reference voxels (mm / smallest spacing)
uniform float u_brick_size;       // voxels per brick side
uniform ivec3 u_brick_count;
uniform float u_step;             // ray step in voxels
uniform int u_max_steps;
uniform vec3 u_ranges[MAX_RANGES];// lo, hi (texel units) and opacity per reference voxel
uniform int u_range_count;
uniform vec2 u_ramp;              // DVR_RAMP: opacity 0 at x, u_opacity from y (texel units)
uniform float u_opacity;

uniform sampler3D t_volume;       // normalised scalar, trilinear
#if defined SMOOTH_NORMALS
uniform sampler3D t_smoothed;     // the same, blurred: normals without the scan's noise
#endif
uniform sampler3D t_bricks;       // occupancy, one texel per brick
#if defined BRICKED
uniform vec3 u_brick_scale;       // the whole volume's texture coordinates -> the brick's
uniform vec3 u_brick_offset;
#endif
#if defined BRICK_PASS || defined BRICK_RESOLVE
uniform sampler2D t_ray_state;    // dvr, per pixel: accumulated opacity, shade, paper, sum w t
uniform sampler2D t_ray_gradient; // dvr: gradient (see BRICK_PASS), t at half opacity or -1;
                                  // iso: the hit's normal, its t or -1
#endif

// Where a texture coordinate of the whole volume lies in the texture bound: the brick's, with
// its apron, when drawn by bricks.
vec3 volume_coord(vec3 tex) {
#if defined BRICKED
    return tex * u_brick_scale + u_brick_offset;
#else
    return tex;
#endif
}

float scalar_at(vec3 tex) {
    return texture(t_volume, volume_coord(tex)).r;
}

#if defined BRICKED
// Whether a sample belongs to this brick (half-open cores: a sample on a shared face is one
// brick's only).
bool in_core(vec3 tex) {
    return all(greaterThanEqual(tex, u_core_min)) && all(lessThan(tex, u_core_max));
}
#endif

bool brick_occupied(vec3 tex) {
    ivec3 brick = clamp(ivec3(floor(tex * u_dims / u_brick_size)), ivec3(0), u_brick_count - 1);
    return texelFetch(t_bricks, brick, 0).r > 0.5;
}

// Parametric distance to where the ray leaves the brick holding ``tex``.
float brick_exit(vec3 tex, vec3 origin, vec3 inv_dir) {
    vec3 brick = floor(tex * u_dims / u_brick_size);
    vec3 lo = brick * u_brick_size / u_dims;
    vec3 hi = (brick + 1.0) * u_brick_size / u_dims;
    vec3 far_side = mix(lo, hi, step(0.0, inv_dir));
    vec3 t = (far_side - origin) * inv_dir;
    return min(t.x, min(t.y, t.z));
}

float gradient_source(vec3 tex) {
#if defined SMOOTH_NORMALS
    return texture(t_smoothed, volume_coord(tex)).r;
#else
    return texture(t_volume, volume_coord(tex)).r;
#endif
}

#if defined BRICK_RESOLVE
// The rays were walked by the bricks' passes: the gradient they kept for this pixel.
vec3 stored_gradient = vec3(0.0);

vec3 gradient_at(vec3 tex) {
    return stored_gradient;
}
#else
// Central differences over one voxel, as a covector in texture coordinates.
vec3 gradient_at(vec3 tex) {
    vec3 h = 1.0 / u_dims;
    vec3 dx = vec3(h.x, 0.0, 0.0);
    vec3 dy = vec3(0.0, h.y, 0.0);
    vec3 dz = vec3(0.0, 0.0, h.z);
    return vec3(gradient_source(tex + dx) - gradient_source(tex - dx),
                gradient_source(tex + dy) - gradient_source(tex - dy),
                gradient_source(tex + dz) - gradient_source(tex - dz)) * (0.5 * u_dims);
}
#endif

// Camera-space unit normal facing the viewer; ``fallback`` where the gradient vanishes.
vec3 facing_normal(vec3 covector, vec3 view_dir, vec3 fallback) {
    vec3 n = u_covector_to_camera * covector;
    float len = length(n);
    if (len < 1e-6) {
        return fallback;
    }
    n /= len;
    return dot(n, view_dir) > 0.0 ? -n : n;
}

#if defined DVR_MODE
float opacity_of(float v) {
#if defined DVR_RAMP
    return u_opacity * clamp((v - u_ramp.x) / (u_ramp.y - u_ramp.x), 0.0, 1.0);
#else
    float alpha = 0.0;
    for (int i = 0; i < u_range_count; ++i) {
        if (v >= u_ranges[i].x && v <= u_ranges[i].y) {
            alpha = max(alpha, u_ranges[i].z);
        }
    }
    return alpha;
#endif
}
#else
bool in_ranges(float v) {
    for (int i = 0; i < u_range_count; ++i) {
        if (v >= u_ranges[i].x && v <= u_ranges[i].y) {
            return true;
        }
    }
    return false;
}

// The range bound a step from ``prev`` to ``cur`` enters the ranges through, if any: the
// first lower end a rising value meets, or the first upper end a falling one meets.
bool entry_bound(float prev, float cur, out float bound) {
    bool found = false;
    bound = 0.0;
    for (int i = 0; i < u_range_count; ++i) {
        float lo = u_ranges[i].x;
        float hi = u_ranges[i].y;
        if (cur > prev && prev < lo && lo <= cur && (!found || lo < bound)) {
            bound = lo;
            found = true;
        } else if (cur < prev && prev > hi && hi >= cur && (!found || hi > bound)) {
            bound = hi;
            found = true;
        }
    }
    return found;
}
#endif

void main() {
    // The ray through this pixel from the near to the far plane, t in [0, 1].
    vec2 ndc = (gl_FragCoord.xy - u_viewport.xy) / u_viewport.zw * 2.0 - 1.0;
    vec4 near_h = u_inv_mvp * vec4(ndc, -1.0, 1.0);
    vec4 far_h = u_inv_mvp * vec4(ndc, 1.0, 1.0);
    vec3 near_obj = near_h.xyz / near_h.w;
    vec3 far_obj = far_h.xyz / far_h.w;
    vec3 origin = (u_object_to_tex * vec4(near_obj, 1.0)).xyz;
    vec3 dir = (u_object_to_tex * vec4(far_obj - near_obj, 0.0)).xyz;
    vec3 view_dir = normalize(mat3(u_model_view) * (far_obj - near_obj));

    vec3 inv_dir = 1.0 / mix(dir, vec3(1e-12), lessThan(abs(dir), vec3(1e-12)));
    vec3 ta = (u_box_min - origin) * inv_dir;
    vec3 tb = (u_box_max - origin) * inv_dir;
    vec3 tmin = min(ta, tb);
    vec3 tmax = max(ta, tb);
    float t_enter = max(max(tmin.x, tmin.y), tmin.z);
    float t_leave = min(min(tmax.x, tmax.y), tmax.z);
    // The face the ray enters through, for cut surfaces where the data meets the box.
    vec3 entry_face = vec3(0.0);
    if (t_enter == tmin.x) {
        entry_face.x = -sign(dir.x);
    } else if (t_enter == tmin.y) {
        entry_face.y = -sign(dir.y);
    } else {
        entry_face.z = -sign(dir.z);
    }
    if (t_enter < 0.0) {
        entry_face = vec3(0.0);  // the camera is inside the box: the near plane cuts it
    }
    t_enter = max(t_enter, 0.0);
    t_leave = min(t_leave, 1.0);
    float dt = u_step / max(length(dir * u_dims), 1e-6);

    bool hit = false;
    vec3 hit_tex = origin;
    vec3 normal = -view_dir;
    float shade = 1.0;
    float coverage = 1.0;
#if defined DVR_MODE
    float accumulated = 0.0;
    float shade_sum = 0.0;
#if defined COMPOSITE
    float paper_sum = 0.0;
#endif
    vec3 weighted_pos = vec3(0.0);
    bool half_found = false;
    vec3 half_tex = origin;
    // Opacity of one step: alpha per reference voxel, corrected for the step length.
    float step_voxels = dt * length(dir * u_voxel_length);
#else
    float prev_v = 0.0;
    float prev_t = t_enter;
#endif

    float hit_t = 0.0;  // where along the ray the hit is
#if defined BRICK_PASS || defined BRICK_RESOLVE
    // what the bricks' passes gathered along the ray so far (the resolve: all of it)
    vec4 state = texelFetch(t_ray_state, ivec2(gl_FragCoord.xy), 0);
    vec4 state_gradient = texelFetch(t_ray_gradient, ivec2(gl_FragCoord.xy), 0);
#if defined DVR_MODE
    accumulated = state.x;
    shade_sum = state.y;
#if defined COMPOSITE
    paper_sum = state.z;
#endif
#endif
#endif
#if defined BRICK_RESOLVE
#if defined DVR_MODE
    weighted_pos = accumulated * origin + state.w * dir;
    half_found = state_gradient.w >= 0.0;
    half_tex = origin + state_gradient.w * dir;
    stored_gradient = state_gradient.xyz;
#else
    hit = state_gradient.w >= 0.0;
    hit_tex = origin + state_gradient.w * dir;
    if (hit) {
        normal = state_gradient.xyz;
    }
#endif
#else
    int k = 0;
    float t_stop = t_leave;  // the last sample's place
#if defined BRICKED
    // the part of the ray in this brick's core, a step more either side in iso (the steps
    // that cross its faces); the lattice is the whole ray's
    vec3 ca = (u_core_min - origin) * inv_dir;
    vec3 cb = (u_core_max - origin) * inv_dir;
    vec3 cmin = min(ca, cb);
    vec3 cmax = max(ca, cb);
    float seg_enter = max(max(max(cmin.x, cmin.y), cmin.z), t_enter);
    float seg_leave = min(min(cmax.x, cmax.y), cmax.z);
    k = max(0, int(floor((seg_enter - t_enter) / dt)) - 1);
    t_stop = min(t_leave, seg_leave + dt);
#endif
#if defined BRICK_PASS
    // where earlier bricks left the ray
#if defined DVR_MODE
    float weighted_t = state.w;
    // the opacity-weighted sum of gradients until half opacity, then the gradient there
    vec3 gradient_sum = state_gradient.xyz;
    half_found = state_gradient.w >= 0.0;
    float half_t = state_gradient.w;
    if (accumulated >= 0.99) {
        discard;  // the ray ended in an earlier brick: its state stays
    }
#else
    if (state_gradient.w >= 0.0) {
        discard;  // an earlier brick found the surface
    }
#endif
#endif
    float brick_end = -1.0;  // where the ray leaves the brick it is in
    bool occupied = true;
    for (int i = 0; i < u_max_steps; ++i) {
        float t = t_enter + float(k) * dt;
        if (t > t_stop) {
            break;
        }
        vec3 p = origin + t * dir;
        if (t >= brick_end) {  // a new brick: is there anything in it?
            brick_end = max(brick_exit(p, origin, inv_dir), t + 0.5 * dt);
            occupied = brick_occupied(p);
        }
        float v = scalar_at(p);
#if defined DVR_MODE
#if defined BRICKED
        float alpha = in_core(p) ? opacity_of(v) : 0.0;  // each sample is one brick's
#else
        float alpha = opacity_of(v);
#endif
        if (alpha > 0.0) {
            float a = 1.0 - pow(1.0 - min(alpha, 0.9999), step_voxels);
            float w = (1.0 - accumulated) * a;
            vec3 g = gradient_at(p);
            vec3 n = facing_normal(g, view_dir, -view_dir);
            float s = illumination(n);
            shade_sum += w * s;
#if defined COMPOSITE
            vec3 object_pos = (u_tex_to_object * vec4(p, 1.0)).xyz;
            paper_sum += w * tone_test(solid_noise(object_pos), s);
#endif
            weighted_pos += w * p;
#if defined BRICK_PASS
            weighted_t += w * t;
            if (!half_found) {
                gradient_sum += w * g;
            }
#endif
            if (!half_found && accumulated + w >= 0.5) {
                // where within this step the opacity reaches one half
                float f = (0.5 - accumulated) / w;
                half_tex = origin + (t + (f - 0.5) * dt) * dir;
                half_found = true;
#if defined BRICK_PASS
                half_t = t + (f - 0.5) * dt;
                gradient_sum = gradient_at(half_tex);
#endif
            }
            accumulated += w;
            if (accumulated >= 0.99) {
                break;
            }
        }
#else
        if (i == 0) {
#if defined BRICKED
            // the cut face is the brick's that holds the ray's first sample
            bool cut = k == 0 && in_core(p) && in_ranges(v);
#else
            bool cut = in_ranges(v);
#endif
            if (cut) {
                // the data is cut by the box (or the near plane): draw the cut face
                hit = true;
                hit_tex = p;
                hit_t = t;
                vec3 face = u_covector_to_camera * entry_face;
                normal = length(face) > 0.0 ? normalize(face) : -view_dir;
                break;
            }
        } else {
            float bound;
            if (entry_bound(prev_v, v, bound)) {
                // bisect the step for the crossing, then interpolate the last bracket
                float ta0 = prev_t, tb0 = t;
                float fa = prev_v - bound, fb = v - bound;
                for (int j = 0; j < 6; ++j) {
                    float tm = 0.5 * (ta0 + tb0);
                    float fm = scalar_at(origin + tm * dir) - bound;
                    if ((fm < 0.0) == (fa < 0.0)) {
                        ta0 = tm;
                        fa = fm;
                    } else {
                        tb0 = tm;
                        fb = fm;
                    }
                }
                float th = ta0 + (tb0 - ta0) * clamp(fa / (fa - fb), 0.0, 1.0);
                hit = true;
                hit_tex = origin + th * dir;
                hit_t = th;
                normal = facing_normal(gradient_at(hit_tex), view_dir, -view_dir);
                break;
            }
        }
        prev_v = v;
        prev_t = t;
#endif
        // Empty-space skipping: jump to the last lattice point inside an empty brick, so the
        // samples stay on one lattice (no banding) and the sample before the next brick
        // still brackets any crossing at its border.
        int next = k + 1;
        if (!occupied) {
            next = max(next, int(floor((min(brick_end, t_leave) - t_enter) / dt)));
        }
        k = next;
    }
#endif
#if defined BRICK_PASS
    // the ray as this brick leaves it, for the next brick behind and for BRICK_RESOLVE
#if defined DVR_MODE
#if defined COMPOSITE
    o_colour = vec4(accumulated, shade_sum, paper_sum, weighted_t);
#else
    o_colour = vec4(accumulated, shade_sum, 0.0, weighted_t);
#endif
    o_normal = vec4(gradient_sum, half_found ? half_t : -1.0);
#else
    if (!hit) {
        discard;  // nothing here: the state stays
    }
    o_colour = vec4(0.0);
    o_normal = vec4(normal, hit_t);
#endif
    return;
#endif

#if defined DVR_MODE
    hit = accumulated > 0.004;
    if (hit) {
        hit_tex = half_found ? half_tex : weighted_pos / accumulated;
        normal = facing_normal(gradient_at(hit_tex), view_dir, -view_dir);
        // composited over white paper: what shows through is paper
        shade = 1.0 - accumulated + shade_sum;
        coverage = accumulated;
    }
#else
    if (hit) {
        shade = illumination(normal);
    }
#endif

    // Stippled in uniform control flow, so anti-aliasing that takes derivatives works here.
    vec3 object_pos = (u_tex_to_object * vec4(hit_tex, 1.0)).xyz;
    float view_depth = -(u_model_view * vec4(object_pos, 1.0)).z;
    Stippled stippled = stipple_point(object_pos, normal, shade, view_depth);
#if defined DVR_MODE && defined COMPOSITE
    stippled.paper = 1.0 - accumulated + paper_sum;
#endif
    if (!hit) {
        discard;
    }
    vec4 clip = u_mvp * vec4(object_pos, 1.0);
    gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);
    // the view depth rides in the normal's alpha (0: paper to the silhouette pass); in dvr,
    // negated where the ray never reached half opacity, so faint haze draws no outline but
    // the round-dot search still finds where it lies
#if defined DVR_MODE
    write_gbuffer(stippled, coverage, normal, half_found ? view_depth : -view_depth);
#else
    write_gbuffer(stippled, coverage, normal, view_depth);
#endif
}
#endif
