"""Silhouette pass (paper section 4): reads a G-buffer (colour, normal, depth); writes the colour
with outlines and creases darkened into its own RGBA8 texture of the same size.

Edges come from differences of the normal and of depth between the pixels ``reach`` before and
after each pixel, along x and y (shaders/lib/edges.glsl). The line is ``line_pixels`` wide in
the G-buffer's pixels: a caller that renders K times larger (ssaa) passes K times the width, so
lines keep their width in output pixels.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..camera import Framing
from ..gpu.programs import program, set_uniforms
from ..style import Style
from .gbuffer import GBuffer

COLOUR_UNIT, NORMAL_UNIT, DEPTH_UNIT = 4, 5, 6


def line_reach(line_pixels: float) -> tuple[int, int]:
    """Pixels before and after a pixel that the edge test compares: they add up to the line
    width rounded to whole pixels (at least one)."""
    width = max(1, int(np.floor(line_pixels + 0.5)))
    return width // 2, width - width // 2


class SilhouettePass:
    shader = "post/silhouette.glsl"

    def __init__(self, ctx, style: Style, size: tuple[int, int], line_pixels: float):
        self.ctx, self.style, self.size = ctx, style, size
        self.program = program(ctx, self.shader)
        self.vao = ctx.vertex_array(self.program, [])
        self.output = ctx.texture(size, 4, dtype="f1")
        self.output.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.output])
        self.reach = line_reach(line_pixels)

    def render(self, source: GBuffer, framing: Framing) -> None:
        ctx = self.ctx
        self.framebuffer.use()
        ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        source.colour.use(COLOUR_UNIT)
        source.normal.use(NORMAL_UNIT)
        source.depth.use(DEPTH_UNIT)
        set_uniforms(self.program, {
            "t_colour": COLOUR_UNIT, "t_normal": NORMAL_UNIT, "t_depth": DEPTH_UNIT,
            "u_inverse_projection": tuple(np.linalg.inv(framing.projection).T.flatten()),
            "u_target_size": tuple(float(v) for v in self.size),
            "u_reach": self.reach,
            "u_edge_normal": self.style.edge_normal,
            "u_edge_depth": self.style.edge_depth,
            "u_line_darkness": self.style.line_darkness,
        })
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        for obj in (self.vao, self.framebuffer, self.output):
            obj.release()
