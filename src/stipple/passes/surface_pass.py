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
from .gbuffer import GBuffer
from .shading import bind_noise, lighting_uniforms, style_defines

DEPTH_LAYERS = 32


def front_to_back(positions: np.ndarray, indices: np.ndarray,
                  model_view: np.ndarray, centroids: np.ndarray | None = None) -> np.ndarray:
    """Triangles reordered nearest first for one view, in ``DEPTH_LAYERS`` slabs of depth.

    The depth test then rejects most hidden fragments before they are shaded (early depth
    testing), so a covered pixel runs the stipple shader about once instead of once per layer.
    Within a slab the file's order is kept: neighbouring triangles share vertices, and a full
    sort would scatter them and defeat the vertex cache (on a 1.3M-triangle mesh it costs more
    than the overdraw it saves). ``centroids`` (the triangles' centres) saves recomputing them
    when one mesh is ordered for many views.
    """
    if centroids is None:
        centroids = triangle_centroids(positions, indices)
    view_depth = -(centroids @ model_view[2, :3] + model_view[2, 3])
    span = float(np.ptp(view_depth)) or 1.0
    layer = np.minimum(((view_depth - view_depth.min()) / span * DEPTH_LAYERS).astype(np.int64),
                       DEPTH_LAYERS - 1)
    # 8-bit keys: numpy sorts them stably by radix, ten times faster than 64-bit ones (the
    # order is the same), which matters when every frame of an animation re-orders
    return indices[np.argsort(layer.astype(np.uint8), kind="stable")]


def triangle_centroids(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    return positions[indices].mean(axis=1)


class SurfacePass:
    shader = "surface/surface.glsl"
    writes_view_depth = True  # the normal target's alpha holds -z_camera (see gbuffer.py)

    def __init__(self, ctx, mesh: MeshData, style: Style, model_view: np.ndarray | None = None):
        """``model_view``: order the triangles nearest first for that view, and again for each
        new view ``render`` is given (None: the file's order, always)."""
        self.ctx = ctx
        self.style = style
        self.mesh = mesh
        self.program = program(ctx, self.shader, style_defines(style))
        self.vbo = ctx.buffer(np.hstack([mesh.positions, mesh.normals]).astype("f4").tobytes())
        self.reorders = model_view is not None
        self._centroids = (triangle_centroids(mesh.positions, mesh.indices)
                           if self.reorders else None)
        self._ordered_for = model_view
        indices = mesh.indices
        if self.reorders:
            indices = front_to_back(mesh.positions, indices, model_view, self._centroids)
        self.ibo = ctx.buffer(indices.astype("u4").tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f 3f", "a_position", "a_normal")],
                                    index_buffer=self.ibo, index_element_size=4)

    def order_for(self, model_view: np.ndarray) -> None:
        """Put the triangles nearest first for ``model_view``, unless they already are: the
        order is view-dependent state, redone only when the view changes."""
        if not self.reorders or np.array_equal(model_view, self._ordered_for):
            return
        indices = front_to_back(self.mesh.positions, self.mesh.indices, model_view,
                                self._centroids)
        self.ibo.write(indices.astype("u4").tobytes())
        self._ordered_for = model_view.copy()

    def render(self, target: GBuffer, framing: Framing, noise_scale: float,
               light=None) -> None:
        """``light``: a camera-space light direction in place of the style's."""
        import moderngl

        ctx = self.ctx
        self.order_for(framing.model_view)
        target.clear()
        ctx.enable(moderngl.DEPTH_TEST)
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
        self.vao.render()

    def release(self) -> None:
        for obj in (self.vao, self.vbo, self.ibo):
            obj.release()
