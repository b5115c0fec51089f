"""Volume pass: reads a scalar 3D texture, a brick occupancy grid, the solid noise and the
lighting; writes the G-buffer (colour, camera-space normal, depth) like the surface pass.

One draw of the proxy box's back faces ray-casts every covered pixel in
shaders/volume/raycast.glsl (paper section 3.4). Textures are uploaded once, when the pass is
made; a frame only sets uniforms and draws. ``progress``, when set, splits the draw into bands
(scissor rectangles) and is called after each, so a long render can report how far it is.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..camera import Framing
from ..errors import GPUError
from ..gpu import units
from ..gpu.programs import column_major, program, set_uniforms
from ..style import Style
from .gbuffer import GBuffer
from .shading import bind_noise, lighting_uniforms, style_defines

MAX_RANGES = 8  # scalar ranges a volume may have: the length of raycast.glsl's u_ranges
BANDS = 16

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
                   smooth_normals: bool = False) -> dict[str, object]:
    """The compile-time switches of raycast.glsl: the style's, the mode's, and MAX_RANGES."""
    defines = dict(style_defines(style))
    defines.update(ISO_MODE=mode == "iso", DVR_MODE=mode == "dvr",
                   DVR_RAMP=mode == "dvr" and ramp, COMPOSITE=mode == "dvr" and composite,
                   SMOOTH_NORMALS=smooth_normals, MAX_RANGES=MAX_RANGES)
    return defines


class VolumePass:
    shader = "volume/raycast.glsl"
    writes_view_depth = True  # the normal target's alpha holds -z_camera (see gbuffer.py)

    def __init__(self, ctx, field, style: Style, *, occupancy: np.ndarray, box: np.ndarray,
                 mode: str, composite: bool, smoothed: np.ndarray | None,
                 ranges: list[tuple[float, float, float]] | None, ramp: tuple[float, float],
                 opacity: float, step: float):
        """``field`` is a ``stipple.volume.ScalarField``; ``occupancy`` [z, y, x] uint8 per
        brick (255: rays sample it); ``box`` the proxy box in texture coordinates;
        ``smoothed``, texels like the field's to take normals from (None: the field's own);
        ``ranges`` (texel units, opacity) or None for the DVR opacity ramp: 0 at ``ramp[0]``,
        ``opacity`` from ``ramp[1]`` up."""
        import moderngl

        self.ctx, self.field, self.style = ctx, field, style
        self.progress: Callable[[int, int], None] | None = None
        self.program = program(ctx, self.shader, volume_defines(
            style, mode=mode, ramp=ranges is None, composite=composite,
            smooth_normals=smoothed is not None))
        nx, ny, nz = field.dims
        try:
            self.volume = ctx.texture3d((nx, ny, nz), 1, field.texels, dtype="nu2")
            self.smoothed = None
            if smoothed is not None:
                self.smoothed = ctx.texture3d((nx, ny, nz), 1, smoothed, dtype="nu2")
            self.bricks = ctx.texture3d(occupancy.shape[::-1], 1,
                                        np.ascontiguousarray(occupancy), dtype="f1")
        except Exception as exc:
            raise GPUError(f"the driver cannot hold a {nx}x{ny}x{nz} 16-bit 3D texture "
                           f"({str(exc).strip() or type(exc).__name__})") from None
        for texture in (self.volume, self.smoothed):
            if texture is not None:
                texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
                texture.repeat_x = texture.repeat_y = texture.repeat_z = False
        self.bricks.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.bricks.repeat_x = self.bricks.repeat_y = self.bricks.repeat_z = False
        self.vbo = ctx.buffer(_CUBE_CORNERS.tobytes())
        self.ibo = ctx.buffer(_CUBE_TRIANGLES.tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f", "a_position")],
                                    index_buffer=self.ibo, index_element_size=4)

        packed = np.zeros((MAX_RANGES, 3))
        for i, (lo, hi, alpha) in enumerate((ranges or [])[:MAX_RANGES]):
            packed[i] = (max(lo, -1e30), min(hi, 1e30), alpha)
        dims = np.asarray(field.dims, dtype=np.float64)
        spacing = np.asarray(field.spacing, dtype=np.float64)
        diagonal = float(np.linalg.norm(dims))
        self.object_to_tex = np.linalg.inv(field.tex_to_object)
        # the back faces are drawn: one fragment per pixel, camera inside the box or not (a
        # mirroring placement, det < 0, turns the box's winding around)
        self.cull_face = "front" if np.linalg.det(field.tex_to_object[:3, :3]) > 0 else "back"
        self.static_uniforms = {
            "u_tex_to_object": column_major(field.tex_to_object),
            "u_object_to_tex": column_major(self.object_to_tex),
            "u_box_min": tuple(float(v) for v in box[0]),
            "u_box_max": tuple(float(v) for v in box[1]),
            "u_dims": tuple(dims),
            "u_voxel_length": tuple(dims * spacing / spacing.min()),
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
        }

    def render(self, target: GBuffer, framing: Framing, noise_scale: float,
               light=None) -> None:
        """``light``: a camera-space light direction in place of the style's."""
        import moderngl

        ctx = self.ctx
        target.clear()
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.disable(moderngl.BLEND)
        ctx.cull_face = self.cull_face
        model_view = framing.model_view
        mvp = framing.projection @ model_view
        normal_matrix = np.linalg.inv(model_view[:3, :3]).T
        covector = normal_matrix @ self.object_to_tex[:3, :3].T
        width, height = target.size
        set_uniforms(self.program, {
            **self.static_uniforms,
            "u_mvp": column_major(mvp),
            "u_inv_mvp": column_major(np.linalg.inv(mvp)),
            "u_model_view": column_major(model_view),
            "u_covector_to_camera": column_major(covector),
            "u_viewport": (0.0, 0.0, float(width), float(height)),
            **lighting_uniforms(self.style, light),
        })
        bind_noise(ctx, self.program, self.style, noise_scale)
        self.volume.use(units.VOLUME)
        self.bricks.use(units.BRICKS)
        if self.smoothed is not None:
            self.smoothed.use(units.SMOOTHED)
        try:
            if self.progress is None:
                self.vao.render()
            else:
                bands = max(1, min(BANDS, height))
                for i in range(bands):
                    y0, y1 = height * i // bands, height * (i + 1) // bands
                    target.framebuffer.scissor = (0, y0, width, y1 - y0)
                    self.vao.render()
                    ctx.finish()
                    self.progress(i + 1, bands)
                target.framebuffer.scissor = None
        finally:
            ctx.cull_face = "back"
            ctx.disable(moderngl.CULL_FACE)

    def release(self) -> None:
        for obj in (self.vao, self.vbo, self.ibo, self.volume, self.smoothed, self.bricks):
            if obj is not None:
                obj.release()
