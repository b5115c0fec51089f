"""The triangle every post pass draws: shaders/lib/fullscreen.glsl makes its three corners from
gl_VertexID, so it needs no buffers, and it covers the viewport (or the scissor box) once."""

from __future__ import annotations

import moderngl


class FullscreenTriangle:
    def __init__(self, ctx, program):
        self.vao = ctx.vertex_array(program, [])

    def render(self) -> None:
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        self.vao.release()
