"""Resolve passes of the screen-space anti-aliasing modes.

``SupersampleResolve`` (``--aa ssaa:K``) reads the K-times larger finished colour and writes the
output-sized picture, box-filtered (shaders/post/downsample.glsl). ``MultisampleResolve``
(``--aa msaa:K``) reads a multisample G-buffer and writes a plain one: the mean colour of each
pixel's samples and, when silhouettes follow, the normal and depth of its nearest sample
(shaders/post/msaa_resolve.glsl).
"""

from __future__ import annotations

import moderngl

from ..gpu import units
from ..gpu.programs import program, set_uniforms
from .fullscreen import FullscreenTriangle
from .gbuffer import GBuffer



class SupersampleResolve:
    shader = "post/downsample.glsl"

    def __init__(self, ctx, factor: int, size: tuple[int, int], transparent: bool,
                 offset: int = 0):
        """``offset``: source pixels beyond each edge of the picture it holds (a guard band)."""
        self.ctx, self.factor, self.size, self.offset = ctx, factor, size, offset
        self.program = program(ctx, self.shader, {"SSAA_FACTOR": factor})
        self.triangle = FullscreenTriangle(ctx, self.program)
        self.output = ctx.texture(size, 4, dtype="f1")
        self.output.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.output])
        self.transparent = transparent

    def render(self, source, box: tuple[int, int, int, int] | None = None) -> None:
        """``source``: an RGBA8 texture ``factor`` times the output size; ``box``: the output
        pixels (x, y, width, height) that can differ from bare paper, None for all."""
        ctx = self.ctx
        self.framebuffer.use()
        if box is not None:  # paper outside, filtered picture inside
            self.framebuffer.clear(1.0, 1.0, 1.0, 0.0)
            ctx.scissor = box
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        source.filter = (moderngl.LINEAR, moderngl.LINEAR)
        source.repeat_x = source.repeat_y = False
        source.use(units.SOURCE)
        set_uniforms(self.program, {"t_colour": units.SOURCE,
                                    "u_straight_alpha": self.transparent,
                                    "u_source_offset": float(self.offset)})
        self.triangle.render()
        ctx.scissor = None

    def release(self) -> None:
        for obj in (self.triangle, self.framebuffer, self.output):
            obj.release()


class MultisampleResolve:
    shader = "post/msaa_resolve.glsl"

    def __init__(self, ctx, samples: int, size: tuple[int, int], transparent: bool,
                 geometry: bool):
        self.ctx, self.samples, self.size = ctx, samples, size
        self.geometry = geometry
        self.program = program(ctx, self.shader, {"MSAA_SAMPLES": samples,
                                                  "RESOLVE_GEOMETRY": geometry})
        self.triangle = FullscreenTriangle(ctx, self.program)
        self.target = GBuffer(ctx, size, normals=geometry)
        if geometry:
            framebuffer = self.target.framebuffer
        else:  # no depth to write: colour alone
            framebuffer = ctx.framebuffer(color_attachments=[self.target.colour])
        self.framebuffer = framebuffer
        self.transparent = transparent

    def render(self, source: GBuffer, box: tuple[int, int, int, int] | None = None) -> None:
        """``box``: the pixels (x, y, width, height) the object can cover, None for all."""
        ctx = self.ctx
        self.framebuffer.use()
        if box is not None:  # bare paper outside
            self.target.clear()
            self.framebuffer.use()
            ctx.scissor = box
        ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
        values = {"t_colour_ms": units.SOURCE, "u_straight_alpha": self.transparent}
        source.colour.use(units.SOURCE)
        if self.geometry:
            # gl_FragDepth is written only while the depth test is on: let every pixel pass
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = "1"
            source.normal.use(units.NORMAL)
            source.depth.use(units.DEPTH)
            values.update(t_normal_ms=units.NORMAL, t_depth_ms=units.DEPTH)
        else:
            ctx.disable(moderngl.DEPTH_TEST)
        set_uniforms(self.program, values)
        self.triangle.render()
        ctx.scissor = None
        if self.geometry:
            ctx.depth_func = "<"

    def release(self) -> None:
        self.triangle.release()
        if self.framebuffer is not self.target.framebuffer:
            self.framebuffer.release()
        self.target.release()
