"""Volume pass: reads a scalar 3D texture, a brick occupancy grid, the solid noise and the
lighting; writes the G-buffer (colour, camera-space normal, depth) like the surface pass.

One draw of the proxy box's back faces ray-casts every covered pixel in
shaders/volume/raycast.glsl (paper section 3.4). Textures are uploaded once, when the pass is
made, a slab of planes at a time (no copy of the whole volume is made on the CPU); a frame only
sets uniforms and draws. A volume the driver cannot hold in one 3D texture (a side beyond its
limit, or more than it allocates at once), or larger than WHOLE_TEXTURE_BYTES, is drawn by
texture bricks (``stipple.volume.bricks``): one pass per brick that may hold what is drawn
(the others are never uploaded), walked front to back with each ray's state carried from brick
to brick, then one pass that finishes the pixels.
``progress``, when set, is called as the draw goes (after each of 16 bands of the picture, or
each brick), so a long render can report how far it is.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..camera import Framing, box_corners
from ..errors import GPUError
from ..gpu import units
from ..gpu import context
from ..gpu.programs import column_major, program, set_uniforms
from ..style import Style
from ..volume.bricks import TextureBrick, apron_for, brick_grid, core_side, front_to_back, touched
from .fullscreen import FullscreenTriangle
from .gbuffer import GBuffer
from .shading import bind_noise, lighting_uniforms, style_defines

MAX_RANGES = 8  # scalar ranges a volume may have: the length of raycast.glsl's u_ranges
BANDS = 16
SLAB_VOXELS = 1 << 24  # voxels uploaded per step (16 planes of a 1024^2 scan)
# A volume of more texels than this is drawn by bricks even where the driver would hold it
# whole: only the bricks that hold what is drawn are uploaded (a scan's air is not), and
# drivers refuse single textures of a gigabyte or two (llvmpipe: beyond 1 GiB).
WHOLE_TEXTURE_BYTES = 512 << 20

# The 12 triangles of the unit cube, outward-facing counter-clockwise.
_CUBE_CORNERS = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], "f4")
_CUBE_TRIANGLES = np.array([
    [0, 2, 1], [1, 2, 3],  # z = 0
    [4, 5, 6], [5, 7, 6],  # z = 1
    [0, 1, 4], [1, 5, 4],  # y = 0
    [2, 6, 3], [3, 6, 7],  # y = 1
    [0, 4, 2], [2, 4, 6],  # x = 0
    [1, 3, 5], [3, 7, 5],  # x = 1
], "u4")


def volume_defines(style: Style, *, mode: str, ramp: bool = False, composite: bool = False,
                   smooth_normals: bool = False, bricked: str | None = None
                   ) -> dict[str, object]:
    """The compile-time switches of raycast.glsl: the style's, the mode's, and MAX_RANGES;
    ``bricked``: "march" (a brick's pass) or "resolve" (the pass after them)."""
    defines = dict(style_defines(style))
    defines.update(ISO_MODE=mode == "iso", DVR_MODE=mode == "dvr",
                   DVR_RAMP=mode == "dvr" and ramp, COMPOSITE=mode == "dvr" and composite,
                   SMOOTH_NORMALS=smooth_normals, MAX_RANGES=MAX_RANGES)
    if bricked is not None:
        defines.update(BRICKED=True, BRICK_PASS=bricked == "march",
                       BRICK_RESOLVE=bricked == "resolve")
    return defines


class VolumePass:
    shader = "volume/raycast.glsl"
    copy_shader = "volume/ray_state_copy.glsl"
    writes_view_depth = True  # the normal target's alpha holds -z_camera (see gbuffer.py)

    def __init__(self, ctx, field, style: Style, *, occupancy: np.ndarray, box: np.ndarray,
                 mode: str, composite: bool, smooth: float,
                 ranges: list[tuple[float, float, float]] | None, ramp: tuple[float, float],
                 opacity: float, step: float, drawn: np.ndarray | None = None,
                 max_brick: int | None = None):
        """``field`` is a ``stipple.volume.ScalarField``; ``occupancy`` [z, y, x] uint8 per
        brick (255: rays sample it); ``box`` the proxy box in texture coordinates; ``smooth``
        the blur (voxels) of the copy normals are taken from (0: the field's own texels);
        ``ranges`` (texel units, opacity) or None for the DVR opacity ramp: 0 at ``ramp[0]``,
        ``opacity`` from ``ramp[1]`` up. ``drawn`` [z, y, x] per skipping brick: where
        something may be drawn, which decides the texture bricks uploaded (None: all).
        ``max_brick``: voxels a side one texture may have (None: the driver's limit, and
        WHOLE_TEXTURE_BYTES); a larger volume is drawn by bricks."""
        import moderngl

        self.ctx, self.field, self.style, self.mode = ctx, field, style, mode
        self.progress: Callable[[int, int], None] | None = None
        switches = dict(mode=mode, ramp=ranges is None, composite=composite,
                        smooth_normals=smooth > 0)
        self.program = program(ctx, self.shader, volume_defines(style, **switches))
        self.smooth = smooth
        self.vbo = ctx.buffer(_CUBE_CORNERS.tobytes())
        self.ibo = ctx.buffer(_CUBE_TRIANGLES.tobytes())
        self.bricks: list[tuple[TextureBrick, object, object]] = []  # brick, volume, smoothed
        self.whole = None  # (volume, smoothed) textures of the unbricked volume
        limit = context.capabilities().max_3d_texture_size  # looked up now: tests stand in
        dims = field.dims
        fits = max(dims) <= min(limit, max_brick or limit)
        wanted = None if max_brick is None else max_brick - 2 * apron_for(step)
        if fits and (max_brick is not None or 2 * int(np.prod(dims)) <= WHOLE_TEXTURE_BYTES):
            self.whole = self._upload_whole()
            if self.whole is None:  # refused (out of memory): bricks of at most half a side
                wanted = max(dims) // 2
        if self.whole is None:  # too large a side, or more than the driver allocates at once
            apron = apron_for(step)
            core = core_side(dims, min(limit, max_brick or limit), apron, wanted)
            grid = brick_grid(dims, core, apron)
            chosen = grid if drawn is None else touched(grid, drawn)
            self.core = core
            self.brick_count = len(grid)
            for brick in chosen:
                self.bricks.append((brick, *self._upload(brick.tex_lo, brick.tex_hi)))
            self.brick_program = program(ctx, self.shader,
                                         volume_defines(style, bricked="march", **switches))
            self.resolve_program = program(ctx, self.shader, volume_defines(
                style, bricked="resolve", **switches))
            self.copy_program = program(ctx, self.copy_shader)
            self.copy_triangle = FullscreenTriangle(ctx, self.copy_program)
            self.resolve_vao = self._cube(self.resolve_program)
            self.brick_vao = self._cube(self.brick_program)
            self._states = None  # the rays' state targets, made at the first draw
        self.bricks_texture = ctx.texture3d(occupancy.shape[::-1], 1,
                                            np.ascontiguousarray(occupancy), dtype="f1")
        self.bricks_texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.bricks_texture.repeat_x = self.bricks_texture.repeat_y = False
        self.bricks_texture.repeat_z = False
        self.vao = self._cube(self.program)

        packed = np.zeros((MAX_RANGES, 3))
        for i, (lo, hi, alpha) in enumerate((ranges or [])[:MAX_RANGES]):
            packed[i] = (max(lo, -1e30), min(hi, 1e30), alpha)
        dims_v = np.asarray(dims, dtype=np.float64)
        spacing = np.asarray(field.spacing, dtype=np.float64)
        diagonal = float(np.linalg.norm(dims_v))
        self.box = np.asarray(box, dtype=np.float64)
        self.object_to_tex = np.linalg.inv(field.tex_to_object)
        # the back faces are drawn: one fragment per pixel, camera inside the box or not (a
        # mirroring placement, det < 0, turns the box's winding around)
        self.cull_face = "front" if np.linalg.det(field.tex_to_object[:3, :3]) > 0 else "back"
        self.static_uniforms = {
            "u_tex_to_object": column_major(field.tex_to_object),
            "u_object_to_tex": column_major(self.object_to_tex),
            "u_box_min": tuple(float(v) for v in box[0]),
            "u_box_max": tuple(float(v) for v in box[1]),
            "u_dims": tuple(dims_v),
            "u_voxel_length": tuple(dims_v * spacing / spacing.min()),
            "u_brick_size": float(field.brick_size),
            "u_brick_count": tuple(int(n) for n in occupancy.shape[::-1]),
            "u_step": float(step),
            # every iteration advances at least one step; a ray crosses at most the diagonal
            "u_max_steps": int(np.ceil(diagonal / step)) + 4,
            "u_ranges": [tuple(float(v) for v in row) for row in packed],
            "u_range_count": min(len(ranges or []), MAX_RANGES),
            "u_ramp": tuple(float(w) for w in ramp),
            "u_opacity": float(opacity),
            "t_volume": units.VOLUME,
            "t_bricks": units.BRICKS,
            "t_smoothed": units.SMOOTHED,
            "t_ray_state": units.RAY_STATE,
            "t_ray_gradient": units.RAY_GRADIENT,
        }

    @property
    def bricked(self) -> bool:
        return self.whole is None

    def textures(self) -> list:
        """The 3D textures of the volume (and of its blurred copy), whole or by bricks."""
        made = list(self.whole) if self.whole is not None else [
            texture for _brick, volume, smoothed in self.bricks for texture in (volume, smoothed)]
        return [texture for texture in made if texture is not None]

    def _cube(self, prog):
        return self.ctx.vertex_array(prog, [(self.vbo, "3f", "a_position")],
                                     index_buffer=self.ibo, index_element_size=4)

    def _texture(self, dims: tuple[int, int, int]):
        """An empty 16-bit 3D texture, or None where the driver will not allocate it."""
        import moderngl

        ctx = self.ctx
        _ = ctx.error  # clear what came before
        try:
            texture = ctx.texture3d(dims, 1, None, dtype="nu2")
        except Exception:
            return None
        if ctx.error != "GL_NO_ERROR":
            texture.release()
            return None
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = texture.repeat_z = False
        return texture

    def _upload(self, lo: tuple[int, int, int], hi: tuple[int, int, int], *,
                required: bool = True):
        """The texels of voxels ``lo`` to ``hi`` (and their blurred copy) as textures, filled a
        slab of planes at a time; None where the driver will not hold them (and not
        ``required``, else GPUError)."""
        dims = tuple(int(b - a) for a, b in zip(lo, hi))
        textures = []
        for blurred in (False, True) if self.smooth > 0 else (False,):
            texture = self._texture(dims)
            if texture is None:
                for made in textures:
                    made.release()
                if not required:
                    return None
                raise GPUError(f"the driver cannot hold a {dims[0]}x{dims[1]}x{dims[2]} "
                               "16-bit 3D texture (a brick of the volume)")
            textures.append(texture)
            planes = max(1, SLAB_VOXELS // max(1, dims[0] * dims[1]))
            for z in range(lo[2], hi[2], planes):
                z1 = min(hi[2], z + planes)
                slab_lo, slab_hi = (lo[0], lo[1], z), (hi[0], hi[1], z1)
                texels = (self.field.smoothed_region(self.smooth, slab_lo, slab_hi) if blurred
                          else self.field.texel_region(slab_lo, slab_hi))
                texture.write(np.ascontiguousarray(texels),
                              viewport=(0, 0, z - lo[2], dims[0], dims[1], z1 - z))
        return textures[0], (textures[1] if len(textures) > 1 else None)

    def _upload_whole(self):
        return self._upload((0, 0, 0), self.field.dims, required=False)

    def _uniforms(self, framing: Framing, size: tuple[int, int], light) -> dict:
        model_view = framing.model_view
        mvp = framing.projection @ model_view
        normal_matrix = np.linalg.inv(model_view[:3, :3]).T
        covector = normal_matrix @ self.object_to_tex[:3, :3].T
        width, height = size
        return {
            **self.static_uniforms,
            "u_mvp": column_major(mvp),
            "u_inv_mvp": column_major(np.linalg.inv(mvp)),
            "u_model_view": column_major(model_view),
            "u_covector_to_camera": column_major(covector),
            "u_viewport": (0.0, 0.0, float(width), float(height)),
            # tangent-plane anti-aliasing builds its disc in object space (lib/stipple.glsl)
            "u_view_to_object": column_major(model_view[:3, :3].T),
            **lighting_uniforms(self.style, light),
        }

    @property
    def stippling_programs(self) -> list:
        """The programs that stipple a pixel, for the renderer's view and dot uniforms: the
        whole volume's, or the resolve that finishes a bricked volume's rays."""
        return [self.program] if self.whole is not None else [self.resolve_program]

    def render(self, target: GBuffer, framing: Framing, noise_scale: float,
               light=None) -> None:
        """``light``: a camera-space light direction in place of the style's."""
        import moderngl

        ctx = self.ctx
        target.clear()
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.disable(moderngl.BLEND)
        ctx.cull_face = self.cull_face
        uniforms = self._uniforms(framing, target.size, light)
        self.bricks_texture.use(units.BRICKS)
        try:
            if self.whole is not None:
                self._render_whole(target, uniforms, noise_scale)
            else:
                self._render_bricks(target, framing, uniforms, noise_scale)
        finally:
            ctx.cull_face = "back"
            ctx.disable(moderngl.CULL_FACE)
            ctx.scissor = None

    def _render_whole(self, target: GBuffer, uniforms: dict, noise_scale: float) -> None:
        ctx = self.ctx
        set_uniforms(self.program, uniforms)
        bind_noise(ctx, self.program, self.style, noise_scale)
        volume, smoothed = self.whole
        volume.use(units.VOLUME)
        if smoothed is not None:
            smoothed.use(units.SMOOTHED)
        if self.progress is None:
            self.vao.render()
            return
        width, height = target.size
        bands = max(1, min(BANDS, height))
        for i in range(bands):
            y0, y1 = height * i // bands, height * (i + 1) // bands
            target.framebuffer.scissor = (0, y0, width, y1 - y0)
            self.vao.render()
            ctx.finish()
            self.progress(i + 1, bands)
        target.framebuffer.scissor = None

    def _bind_brick(self, prog, brick: TextureBrick, volume, smoothed) -> None:
        set_uniforms(prog, brick.uniforms(self.field.dims))
        volume.use(units.VOLUME)
        if smoothed is not None:
            smoothed.use(units.SMOOTHED)

    def _ordered_bricks(self, framing: Framing) -> list[tuple[TextureBrick, object, object]]:
        """The uploaded bricks, front to back along every ray."""
        tex_to_camera = framing.model_view @ self.field.tex_to_object
        camera_to_tex = np.linalg.inv(tex_to_camera)
        dims = np.asarray(self.field.dims, dtype=np.float64)
        if abs(framing.projection[3, 3]) > 0.5:  # orthographic: the rays run along -z
            eye, direction = None, camera_to_tex[:3, :3] @ np.array([0.0, 0.0, -1.0]) * dims
        else:
            eye, direction = (camera_to_tex @ np.array([0.0, 0.0, 0.0, 1.0]))[:3] * dims, None
        by_brick = {brick: (brick, volume, smoothed) for brick, volume, smoothed in self.bricks}
        return [by_brick[b] for b in front_to_back(list(by_brick), eye, direction, self.core)]

    def _report(self, done: int, total: int) -> None:
        if self.progress is not None:
            self.ctx.finish()
            self.progress(done, total)

    def _state_targets(self, size: tuple[int, int]):
        """The rays' state (written by a brick's pass) and its copy (read by it): for each,
        the two textures, the framebuffer of both, and one of each alone (to clear them to
        their own "nothing yet": 0, and -1 for where along the ray)."""
        import moderngl

        if self._states is None or self._states[0] != size:
            if self._states is not None:
                self._release_states()
            made = []
            for _ in range(2):
                textures = [self.ctx.texture(size, 4, dtype="f4") for _ in range(2)]
                for texture in textures:
                    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
                made.append((textures, self.ctx.framebuffer(color_attachments=textures),
                             [self.ctx.framebuffer(color_attachments=[t]) for t in textures]))
            self._states = (size, made[0], made[1])
        return self._states[1], self._states[2]

    def _render_bricks(self, target: GBuffer, framing: Framing, uniforms: dict,
                           noise_scale: float) -> None:
        import moderngl

        ctx = self.ctx
        (state, state_fbo, (clear_state, clear_gradient)), (copy, copy_fbo, _) = \
            self._state_targets(target.size)
        state_fbo.scissor = copy_fbo.scissor = None  # a clear is scissored too
        clear_state.use()
        clear_state.clear(0.0, 0.0, 0.0, 0.0)
        clear_gradient.use()
        clear_gradient.clear(0.0, 0.0, 0.0, -1.0)
        ctx.disable(moderngl.DEPTH_TEST)
        march = self.brick_program
        set_uniforms(march, uniforms)
        bind_noise(ctx, march, self.style, noise_scale)
        set_uniforms(self.copy_program, {"t_ray_state": units.RAY_STATE,
                                         "t_ray_gradient": units.RAY_GRADIENT})
        ordered = self._ordered_bricks(framing)
        total = len(ordered) + 1
        for done, (brick, volume, smoothed) in enumerate(ordered, 1):
            box = self._screen_box(brick, framing, target.size)
            if box == (0, 0, 0, 0):
                continue
            # the state so far, copied where this brick can write, is what its pass reads
            copy_fbo.use()
            ctx.scissor = box
            for unit, texture in zip((units.RAY_STATE, units.RAY_GRADIENT), state):
                texture.use(unit)
            ctx.disable(moderngl.CULL_FACE)
            self.copy_triangle.render()
            state_fbo.use()
            ctx.scissor = box
            ctx.enable(moderngl.CULL_FACE)
            ctx.cull_face = self.cull_face
            for unit, texture in zip((units.RAY_STATE, units.RAY_GRADIENT), copy):
                texture.use(unit)
            self._bind_brick(march, brick, volume, smoothed)
            self.brick_vao.render()
            self._report(done, total)
        state_fbo.scissor = copy_fbo.scissor = None
        # what the rays gathered, finished as the unbricked pass finishes a pixel
        target.framebuffer.use()
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.cull_face = self.cull_face
        resolve = self.resolve_program
        set_uniforms(resolve, uniforms)
        set_uniforms(resolve, {"u_core_min": (-1.0, -1.0, -1.0), "u_core_max": (2.0, 2.0, 2.0)})
        bind_noise(ctx, resolve, self.style, noise_scale)
        for unit, texture in zip((units.RAY_STATE, units.RAY_GRADIENT), state):
            texture.use(unit)
        self.resolve_vao.render()
        self._report(total, total)

    def _screen_box(self, brick: TextureBrick, framing: Framing,
                    size: tuple[int, int]) -> tuple[int, int, int, int] | None:
        """The pixels (x, y, width, height) the brick's part of the proxy box can cover, None
        for all of them (where it reaches behind the camera)."""
        dims = np.asarray(self.field.dims, dtype=np.float64)
        lo = np.maximum(np.asarray(brick.core_lo) / dims, self.box[0])
        hi = np.minimum(np.asarray(brick.core_hi) / dims, self.box[1])
        if (hi <= lo).any():
            return (0, 0, 0, 0)
        corners = box_corners(lo, hi)
        clip = corners @ (framing.projection @ framing.model_view
                          @ self.field.tex_to_object).T
        if (clip[:, 3] <= 1e-9).any():
            return None
        pixels = (clip[:, :2] / clip[:, 3:4] * 0.5 + 0.5) * np.asarray(size, dtype=np.float64)
        x0, y0 = np.floor(np.maximum(pixels.min(axis=0) - 1, 0)).astype(int)
        x1, y1 = np.ceil(np.minimum(pixels.max(axis=0) + 1, size)).astype(int)
        if x1 <= x0 or y1 <= y0:
            return (0, 0, 0, 0)
        return int(x0), int(y0), int(x1 - x0), int(y1 - y0)

    def _release_states(self) -> None:
        _size, *made = self._states
        for textures, framebuffer, singles in made:
            for obj in (framebuffer, *singles, *textures):
                obj.release()
        self._states = None

    def release(self) -> None:
        objects = [self.vao, self.vbo, self.ibo, self.bricks_texture, *self.textures()]
        if self.whole is None:
            objects += [self.brick_vao, self.resolve_vao, self.copy_triangle]
            if self._states is not None:
                self._release_states()
        for obj in objects:
            if obj is not None:
                obj.release()
