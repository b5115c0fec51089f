"""Surface pass: reads a mesh, the solid noise and the lighting; writes the G-buffer.

One draw of the mesh carries out the whole of paper sections 3.1-3.3 in its fragment shader
(shaders/surface/surface.glsl): light, sample the noise at the object position, stipple test.
"""

from __future__ import annotations

import numpy as np

from ..camera import Framing
from ..gpu.programs import column_major, program, set_uniforms
from ..io.mesh import MeshData
from ..style import Style
from .draw_order import group_by_cell
from .gbuffer import GBuffer
from .shading import bind_noise, lighting_uniforms, style_defines


# Triangles handed to the driver between waits for it to finish (see ``render``).
DRAW_PIECE = 1 << 19


class SurfacePass:
    shader = "surface/surface.glsl"
    writes_view_depth = True  # the normal target's alpha holds -z_camera (see gbuffer.py)

    def __init__(self, ctx, mesh: MeshData, style: Style):
        """The mesh is uploaded once: positions and normals as they are (float32), the
        triangles grouped by cell (``draw_order``). Each ``render`` draws the cells nearest
        first for its own view; nothing is uploaded again when the view changes."""
        self.ctx = ctx
        self.style = style
        self.mesh = mesh
        self.program = program(ctx, self.shader, style_defines(style))
        self.positions = ctx.buffer(np.ascontiguousarray(mesh.positions, dtype=np.float32))
        self.normals = ctx.buffer(np.ascontiguousarray(mesh.normals, dtype=np.float32))
        self.ibo = ctx.buffer(reserve=max(1, mesh.indices.size) * 4)
        self.order = group_by_cell(
            mesh.positions, mesh.indices,
            lambda first, rows: self.ibo.write(np.ascontiguousarray(rows, dtype=np.uint32),
                                               offset=first * 12))
        # A surface bounding solids seen from outside shows no back faces: they are culled,
        # which on llvmpipe takes about a quarter off a frame of plain shading (the viewer
        # does the same), wherever the eye lies outside the bounding sphere (culls_back_faces).
        self.cull_back_faces = mesh.encloses
        self.vao = ctx.vertex_array(self.program, [(self.positions, "3f", "a_position"),
                                                   (self.normals, "3f", "a_normal")],
                                    index_buffer=self.ibo, index_element_size=4)

    def culls_back_faces(self, model_view: np.ndarray) -> bool:
        """Whether the view of ``model_view`` culls back faces: where the mesh bounds solids
        and the eye lies outside its bounding sphere, so that only front faces can show. An
        eye inside it (a perspective view zoomed past the surface) may look out at nothing
        but back faces, and culled, they left the picture blank; drawn, they are lit as if
        they faced it, as on an open mesh."""
        if not self.cull_back_faces:
            return False
        eye = np.linalg.inv(model_view)[:3, 3]  # the camera in object space
        return float(np.linalg.norm(eye - self.mesh.centre)) > float(self.mesh.radius)

    def draws(self, model_view: np.ndarray) -> list[tuple[int, int]]:
        """(first triangle, count) of each draw for the view, nearest cells first."""
        return self.order.runs(model_view)

    def render(self, target: GBuffer, framing: Framing, noise_scale: float,
               light=None) -> None:
        """``light``: a camera-space light direction in place of the style's."""
        import moderngl

        ctx = self.ctx
        draws = self.draws(framing.model_view)
        target.clear()
        ctx.enable(moderngl.DEPTH_TEST)
        if self.culls_back_faces(framing.model_view):
            ctx.front_face = "ccw"
            ctx.cull_face = "back"
            ctx.enable(moderngl.CULL_FACE)
        else:
            ctx.disable(moderngl.CULL_FACE)
        ctx.disable(moderngl.BLEND)
        model_view = framing.model_view
        normal_matrix = np.linalg.inv(model_view[:3, :3]).T
        set_uniforms(self.program, {
            "u_model_view": column_major(model_view),
            "u_projection": column_major(framing.projection),
            "u_normal_matrix": column_major(normal_matrix),
            **lighting_uniforms(self.style, light),
        })
        bind_noise(ctx, self.program, self.style, noise_scale)
        drawn = 0
        for first, count in draws:
            for start in range(first, first + count, DRAW_PIECE):
                piece = min(DRAW_PIECE, first + count - start)
                self.vao.render(vertices=3 * piece, first=3 * start)
                drawn += piece
                if drawn >= DRAW_PIECE:
                    # let the rasteriser catch up: a software driver queues what it has set
                    # up, so without this the queue of a huge mesh grows by gigabytes
                    ctx.finish()
                    drawn = 0
        ctx.disable(moderngl.CULL_FACE)

    def release(self) -> None:
        for obj in (self.vao, self.positions, self.normals, self.ibo):
            obj.release()
