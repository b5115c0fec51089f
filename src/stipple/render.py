"""The Python API for surfaces: ``render(mesh, style=..., **overrides)``.

The flow is one way: load -> normalise -> style and camera -> noise -> passes -> image. Each step
is a function or an object you can use alone; ``SurfaceRenderer`` keeps the GPU objects of one
scene so that re-drawing (the benchmark, an animation) costs only the passes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .camera import Camera, camera_fields, frame
from .errors import UsageError
from .gpu.context import capabilities, get_context
from .image import StippleImage
from .io.mesh import MeshData, load_mesh
from .passes.gbuffer import GBuffer
from .passes.surface_pass import SurfacePass
from .style import Style, length_to_pixels, load_style, style_fields


def resolve(style: Style | str | None = None, camera: Camera | None = None,
            **overrides: Any) -> tuple[Style, Camera]:
    """A style (preset name, file path or Style) and a camera with keyword overrides applied.

    Overrides name Style or Camera fields (``gamma=2.0``, ``size=(800, 600)``).
    """
    style = load_style(style)
    camera = camera if camera is not None else Camera()
    style_keys, camera_keys = set(style_fields()), set(camera_fields())
    unknown = sorted(set(overrides) - style_keys - camera_keys)
    if unknown:
        raise UsageError(f"unknown parameter {unknown[0]!r}")
    style_changes = {k: v for k, v in overrides.items() if k in style_keys}
    camera_changes = {k: v for k, v in overrides.items() if k in camera_keys}
    if style_changes:
        style = style.replace(**style_changes)
    if camera_changes:
        camera = camera.replace(**camera_changes)
    return style, camera


def check_size(size: tuple[int, int]) -> None:
    limit = min(capabilities().max_texture_size, capabilities().max_renderbuffer_size)
    if max(size) > limit:
        raise UsageError(f"--size {size[0]}x{size[1]} is beyond the driver's maximum of "
                         f"{limit} pixels a side")


def noise_scale_for(style: Style, pixels_per_unit: float, dpi: float | None) -> float:
    """Texture periods per object unit, so one texel spans ``dot_size`` pixels at the default
    framing, or ``noise_scale`` texels span the object."""
    if style.noise_scale is not None:
        texels_per_unit = style.noise_scale
    else:
        dot_pixels = length_to_pixels(style.dot_size, dpi, "--dot-size")
        texels_per_unit = pixels_per_unit / dot_pixels
    return texels_per_unit / style.noise_res


class Renderer:
    """One view of one scene: a scene pass fills the G-buffer, post passes finish the picture.

    Subclasses (surfaces here, volumes in ``stipple.volume``) provide ``scene_pass`` and the
    bounding sphere; everything after the G-buffer (silhouettes, anti-aliasing resolve,
    read-back) is shared, so both kinds of scene get the same look.
    """

    def __init__(self, style: Style, camera: Camera, centre: np.ndarray, radius: float,
                 dpi: float | None = None):
        self.ctx = get_context()
        check_size(camera.size)
        self.style, self.camera, self.dpi = style, camera, dpi
        self.framing = frame(camera, centre, radius)
        self.noise_scale = noise_scale_for(style, self.framing.pixels_per_unit, dpi)
        self.gbuffer = GBuffer(self.ctx, camera.size)

    def scene_pass(self):
        raise NotImplementedError

    def draw(self) -> None:
        """Run every pass; the picture stays on the GPU until ``read``."""
        self.scene_pass().render(self.gbuffer, self.framing, self.noise_scale)

    def output_texture(self):
        """The RGBA8 texture holding the finished picture (paper brightness, coverage)."""
        return self.gbuffer.colour

    def finish(self) -> None:
        self.ctx.finish()

    def read(self) -> StippleImage:
        texture = self.output_texture()
        width, height = texture.size
        raw = texture.read(alignment=1)
        rgba = np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 4)[::-1]
        grey = rgba[..., 0]
        if self.style.transparent:
            return StippleImage(np.dstack([grey, rgba[..., 3]]), self.dpi)
        return StippleImage(grey, self.dpi)

    def release(self) -> None:
        self.gbuffer.release()


class SurfaceRenderer(Renderer):
    """A triangle mesh drawn by the surface pass."""

    def __init__(self, mesh: MeshData, style: Style, camera: Camera, dpi: float | None = None):
        if style.flat:
            mesh = load_mesh(mesh, flat=True)
        super().__init__(style, camera, mesh.centre, mesh.radius, dpi)
        self.mesh = mesh
        self.surface = SurfacePass(self.ctx, mesh, style)

    def scene_pass(self):
        return self.surface

    def release(self) -> None:
        self.surface.release()
        super().release()


def render(mesh: Any, style: Style | str | None = None, camera: Camera | None = None, *,
           dpi: float | None = None, **overrides: Any) -> StippleImage:
    """Render ``mesh`` (a path, a trimesh.Trimesh, (vertices, faces) or MeshData) as a stipple
    drawing. ``style`` is a preset name, a style file or a Style; keyword overrides set single
    Style or Camera fields, e.g. ``render("bunny.ply", "charcoal", gamma=2.7, size=(800, 600))``.
    """
    style, camera = resolve(style, camera, **overrides)
    if dpi is not None and not (dpi > 0):
        raise UsageError(f"--dpi must be positive, got {dpi}")
    data = load_mesh(mesh)
    renderer = SurfaceRenderer(data, style, camera, dpi)
    try:
        renderer.draw()
        return renderer.read()
    finally:
        renderer.release()
