"""Surface pass: reads a mesh, the solid noise and the lighting; writes the G-buffer.

One draw of the mesh carries out the whole of paper sections 3.1-3.3 in its fragment shader
(shaders/surface/surface.glsl): light, sample the noise at the object position, stipple test.
"""

from __future__ import annotations

import numpy as np

from ..camera import Framing
from ..gpu.programs import column_major, program, set_uniforms
from ..io.mesh import MeshData
from ..noise import noise_textures
from ..style import Style, aa_mode
from .gbuffer import GBuffer

NOISE_UNIT = 0
NOISE_CDF_UNIT = 1


def style_defines(style: Style) -> dict[str, object]:
    """Compile-time switches for a style, shared by every pass that shades and stipples."""
    aa, count = aa_mode(style.aa)
    return {
        "GAMMA_LIGHTING": style.lighting == "gamma",
        "NOISE_LINEAR": style.noise_filter == "linear",
        "TONE_PLAIN": style.tone == "plain",
        "TONE_THREE": style.tone == "three-tone",
        "VERTEX_SHADING": style.shading == "vertex",
        # anti-aliasing inside stippled_paper (lib/stipple.glsl); ssaa and msaa need no define
        "AA_TANGENT": aa == "tangent",
        "AA_SAMPLES": count if aa == "tangent" else None,
        "AA_ANALYTIC": aa == "analytic",
    }


def lighting_uniforms(style: Style) -> dict[str, object]:
    light = np.asarray(style.light, dtype=np.float64)
    norm = np.linalg.norm(light)
    light = light / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
    return {"u_light_dir": tuple(light), "u_ambient": style.ambient,
            "u_diffuse": style.diffuse, "u_gamma": style.gamma}


def bind_noise(ctx, prog, style: Style, noise_scale: float) -> None:
    """Bind the style's noise texture (and the CDF table for linear filtering) to ``prog``."""
    noise, cdf = noise_textures(ctx, style.noise_res, style.seed,
                                style.noise_filter == "linear")
    noise.use(NOISE_UNIT)
    values = {"t_noise": NOISE_UNIT, "u_noise_scale": noise_scale,
              # anti-aliasing (lib/stipple.glsl): texels per period, disc radius in periods
              "u_noise_res": float(style.noise_res),
              "u_aa_radius": style.aa_radius / style.noise_res}
    if cdf is not None:
        cdf.use(NOISE_CDF_UNIT)
        values.update(t_noise_cdf=NOISE_CDF_UNIT, u_noise_cdf_size=float(cdf.width))
    set_uniforms(prog, values)


DEPTH_LAYERS = 32


def front_to_back(positions: np.ndarray, indices: np.ndarray,
                  model_view: np.ndarray) -> np.ndarray:
    """Triangles reordered nearest first for one view, in ``DEPTH_LAYERS`` slabs of depth.

    The depth test then rejects most hidden fragments before they are shaded (early depth
    testing), so a covered pixel runs the stipple shader about once instead of once per layer.
    Within a slab the file's order is kept: neighbouring triangles share vertices, and a full
    sort would scatter them and defeat the vertex cache (on a 1.3M-triangle mesh it costs more
    than the overdraw it saves).
    """
    centroids = positions[indices].mean(axis=1)
    view_depth = -(centroids @ model_view[2, :3] + model_view[2, 3])
    span = float(np.ptp(view_depth)) or 1.0
    layer = np.minimum(((view_depth - view_depth.min()) / span * DEPTH_LAYERS).astype(np.int64),
                       DEPTH_LAYERS - 1)
    return indices[np.argsort(layer, kind="stable")]


class SurfacePass:
    shader = "surface/surface.glsl"
    writes_view_depth = True  # the normal target's alpha holds -z_camera (see gbuffer.py)

    def __init__(self, ctx, mesh: MeshData, style: Style, model_view: np.ndarray | None = None):
        self.ctx = ctx
        self.style = style
        self.program = program(ctx, self.shader, style_defines(style))
        self.vbo = ctx.buffer(np.hstack([mesh.positions, mesh.normals]).astype("f4").tobytes())
        indices = mesh.indices
        if model_view is not None:
            indices = front_to_back(mesh.positions, indices, model_view)
        self.ibo = ctx.buffer(indices.astype("u4").tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f 3f", "a_position", "a_normal")],
                                    index_buffer=self.ibo, index_element_size=4)

    def render(self, target: GBuffer, framing: Framing, noise_scale: float) -> None:
        import moderngl

        ctx = self.ctx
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
            **lighting_uniforms(self.style),
        })
        bind_noise(ctx, self.program, self.style, noise_scale)
        self.vao.render()

    def release(self) -> None:
        for obj in (self.vao, self.vbo, self.ibo):
            obj.release()
