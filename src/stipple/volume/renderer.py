"""``VolumeRenderer``: a scalar volume drawn by the volume pass into the shared G-buffer, so the
post passes (silhouettes, anti-aliasing) apply to volumes as to meshes; ``VolumeScene``, a
prepared volume as a ``stipple.render.Scene``."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..camera import Camera, box_corners
from ..errors import UsageError
from ..passes.shading import round_dots
from ..passes.volume_pass import VolumePass
from ..render import Renderer
from ..style import Style
from .field import ScalarField, as_volume, prepare_field
from .mapping import drawn_bricks, drawn_extent, occupancy, resolve_mapping
from .options import VolumeOptions


class VolumeRenderer(Renderer):
    """A scalar volume drawn by the volume pass; GPU objects made once, so re-drawing costs only
    the passes (the benchmark, an animation)."""

    def __init__(self, volume: Any, style: Style, camera: Camera,
                 options: VolumeOptions | None = None, dpi: float | None = None, *,
                 field: ScalarField | None = None, skip_empty: bool = True,
                 max_brick: int | None = None):
        """``field`` reuses a prepared ScalarField (several views or modes of one volume);
        ``skip_empty=False`` samples every brick (to measure what empty-space skipping saves:
        the picture is the same); ``max_brick`` caps the voxels a side of one 3D texture below
        the driver's limit (a larger volume is drawn by texture bricks, as it is where the
        driver cannot hold it whole)."""
        self.options = options = options if options is not None else VolumeOptions()
        if options.composite and options.mode == "dvr" and round_dots(style):
            raise UsageError("--composite stipples every sample with the texel test: give "
                             "--dots texel with it (round dots draw one dot layer)")
        self.field = field if field is not None else prepare_field(as_volume(volume))
        self.mapping = resolve_mapping(options, self.field)
        sampled = occupancy(self.field, self.mapping)
        if not skip_empty:
            sampled = np.ones_like(sampled)
        self.box, points = drawn_extent(self.field, self.mapping)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius = max(float(np.linalg.norm(points - centre, axis=1).max()), 1e-6)
        super().__init__(style, camera, centre, radius, dpi)
        self.volume_pass = VolumePass(
            self.ctx, self.field, style, occupancy=np.where(sampled, 255, 0).astype(np.uint8),
            box=self.box, mode=options.mode, composite=options.composite,
            smooth=options.smooth, ranges=self.mapping.texel_ranges(self.field),
            ramp=self.mapping.texel_ramp(self.field), opacity=options.opacity,
            step=options.step, drawn=drawn_bricks(self.field, self.mapping),
            max_brick=max_brick)

    def scene_pass(self):
        return self.volume_pass

    def object_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The object-space box around the proxy box: post passes are scissored to it."""
        points = (self.field.tex_to_object @ box_corners(*self.box).T).T[:, :3]
        return points.min(axis=0), points.max(axis=0)

    def report_progress(self, progress) -> None:
        self.volume_pass.progress = progress

    def _release(self) -> None:
        self.volume_pass.release()
        super()._release()


class VolumeScene:
    """A volume made ready to draw (a ``ScalarField``) and the options that map its scalars.
    ``skip_empty=False`` samples every brick (to measure what empty-space skipping saves);
    ``max_brick`` as for ``VolumeRenderer``."""

    def __init__(self, field: ScalarField, options: VolumeOptions | None = None, *,
                 skip_empty: bool = True, max_brick: int | None = None):
        self.field = field
        self.options = options if options is not None else VolumeOptions()
        self.skip_empty = skip_empty
        self.max_brick = max_brick

    def default_camera(self) -> Camera:
        return Camera(up="z")

    def renderer(self, style: Style, camera: Camera, dpi: float | None = None) -> Renderer:
        return VolumeRenderer(None, style, camera, self.options, dpi, field=self.field,
                              skip_empty=self.skip_empty, max_brick=self.max_brick)
