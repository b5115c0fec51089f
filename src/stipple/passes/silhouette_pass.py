"""Silhouette pass (paper section 4): reads a G-buffer's normal and view depth; darkens its
colour target in place, with blending, where outlines and creases are.

Edges come from differences of the normal and of depth between the pixels ``reach`` before and
after each pixel, along x and y (shaders/lib/edges.glsl). The line is ``line_pixels`` wide in
the G-buffer's pixels: a caller that renders K times larger (ssaa) passes K times the width, so
lines keep their width in output pixels.

The view depth is read from the normal target's alpha when the scene pass writes it there
(``writes_view_depth``), otherwise from the depth buffer (one more fetch per neighbour).
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..camera import Framing
from ..gpu import units
from ..errors import UsageError
from ..gpu.programs import program, set_uniforms
from ..style import Style
from .fullscreen import FullscreenTriangle
from .gbuffer import GBuffer



# The widest outline drawn: each pixel compares this many neighbours along x and y, so the
# width bounds the pass's cost (and the loop bounds the shader is compiled with).
MAX_LINE_PIXELS = 64.0


def line_reach(line_pixels: float) -> tuple[int, int]:
    """Pixels before and after a pixel that the edge test compares: they add up to the line
    width rounded to whole pixels (at least one)."""
    width = max(1, int(np.floor(line_pixels + 0.5)))
    return width // 2, width - width // 2


def diagonal_reach(line_pixels: float) -> tuple[int, int] | None:
    """Diagonal steps before and after for lines of 2.5 pixels and more (a diagonal step is
    sqrt(2) pixels long), None for thinner lines."""
    if line_pixels < 2.5:
        return None
    return line_reach(line_pixels / np.sqrt(2.0))


def view_uniforms(projection: np.ndarray) -> dict[str, tuple[float, ...]]:
    """Constants that turn a pixel and its depth back into a camera-space position
    (lib/edges.glsl), for the symmetric perspective and orthographic projections of
    ``stipple.camera``."""
    p = projection
    if p[3, 2] != 0:  # perspective: view depth = P23 / (ndc_z + P22); view xy scale with it
        to_distance, perspective = (p[2, 3], 0.0, p[2, 2], 1.0), 1.0
    else:             # orthographic: view depth = (P23 - ndc_z) / P22
        to_distance, perspective = (p[2, 3], -1.0, p[2, 2], 0.0), 0.0
    return {"u_depth_to_distance": tuple(float(v) for v in to_distance),
            "u_ndc_to_view": (1.0 / float(p[0, 0]), 1.0 / float(p[1, 1]), perspective)}


class SilhouettePass:
    shader = "post/silhouette.glsl"

    def __init__(self, ctx, style: Style, size: tuple[int, int], line_pixels: float, *,
                 depth_from_texture: bool = False):
        if not line_pixels <= MAX_LINE_PIXELS:
            raise UsageError(f"--line-width is {line_pixels:g} pixels in this picture; at most "
                             f"{MAX_LINE_PIXELS:g} are drawn")
        self.ctx, self.style, self.size = ctx, style, size
        self.depth_from_texture = depth_from_texture
        self.reach = line_reach(line_pixels)
        diagonal = diagonal_reach(line_pixels)
        self.program = program(ctx, self.shader, {
            "DEPTH_FROM_TEXTURE": depth_from_texture,
            "DIAGONAL_REACH": diagonal is not None,
            "DIAGONAL_REACH_BEFORE": diagonal[0] if diagonal else None,
            "DIAGONAL_REACH_AFTER": diagonal[1] if diagonal else None})
        self.triangle = FullscreenTriangle(ctx, self.program)
        self._framebuffers: dict[int, object] = {}

    def framebuffer_for(self, target: GBuffer):
        """The colour target alone (the normal it reads must not be attached)."""
        key = id(target.colour)
        if key not in self._framebuffers:
            self._framebuffers[key] = self.ctx.framebuffer(color_attachments=[target.colour])
        return self._framebuffers[key]

    def render(self, source: GBuffer, framing: Framing,
               box: tuple[int, int, int, int] | None = None) -> None:
        """``box``: the pixels (x, y, width, height) that can hold lines; None for all."""
        ctx = self.ctx
        self.framebuffer_for(source).use()
        if box is not None:
            ctx.scissor = box
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        if self.style.line_darkness >= 1.0:
            # black lines replace what is under them: the blend below would write the same
            # (0, 0, 0, 1), and without it a software rasteriser does not read the target
            # back (the bunny's pass at 1600x1200 in 13.5-14.0 ms instead of 15.6-16.1 on
            # llvmpipe)
            ctx.disable(moderngl.BLEND)
        else:
            # colour *= 1 - darkness; coverage = max(coverage, line)
            ctx.enable(moderngl.BLEND)
            ctx.blend_func = (moderngl.DST_COLOR, moderngl.ZERO,
                              moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
        source.normal.use(units.NORMAL)
        values = {
            "t_normal": units.NORMAL,
            **view_uniforms(framing.projection),
            "u_target_size": tuple(float(v) for v in self.size),
            "u_reach": self.reach,
            "u_edge_normal": self.style.edge_normal,
            "u_edge_depth": self.style.edge_depth,
            "u_line_darkness": self.style.line_darkness,
        }
        if self.depth_from_texture:
            source.depth.use(units.DEPTH)
            values["t_depth"] = units.DEPTH
        set_uniforms(self.program, values)
        self.triangle.render()
        ctx.disable(moderngl.BLEND)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.scissor = None

    def forget_target(self, colour) -> None:
        """Release the framebuffer made for drawing on ``colour``, a texture its owner is
        about to release (a cached one would outlive it)."""
        framebuffer = self._framebuffers.pop(id(colour), None)
        if framebuffer is not None:
            framebuffer.release()

    def release(self) -> None:
        for obj in (self.triangle, *self._framebuffers.values()):
            obj.release()
        self._framebuffers.clear()
