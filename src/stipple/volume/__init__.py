"""Volumes (paper section 3.4): ``render_volume(array_or_path, ...)``.

A scalar volume (CT, MR, simulation) is drawn with no surface extraction step: the voxels go
into a 3D texture once, and a ray per pixel either finds where it first enters the chosen scalar
ranges (``iso``) or composites shade and opacity through them (``dvr``). Either way the result is
stippled with the same lighting, noise and stipple test as a mesh, indexed by the sample's object
position in the same unit-cube convention, and written to the same G-buffer, so the shared post
passes (silhouettes, anti-aliasing) apply to volumes too.

The steps, one module each, each usable alone:

- ``options``: ``VolumeOptions``, how scalar values become a picture (the CLI's flags);
- ``field``: ``as_volume`` and ``prepare_field``, a volume made ready for a 3D texture;
- ``mapping``: ``resolve_mapping``, the options resolved against one volume, and the bricks
  and the box the rays visit;
- ``renderer``: ``VolumeRenderer``, the volume pass and the shared post passes, and
  ``VolumeScene``, what ``stipple.render.draw`` and ``stipple.animate`` draw;
- ``api``: ``render_volume``, and ``as_field`` (a path, an array or a Volume, prepared).
"""

from ..errors import VolumeWarning
from .api import as_field, render_volume
from .field import (BRICK_SIZE, TEXEL_MAX, ScalarField, as_volume, brick_min_max,
                    gaussian_blur, prepare_field)
from .mapping import ScalarMapping, drawn_extent, occupancy, resolve_mapping
from .options import (MODES, VolumeOptions, parse_ranges, parse_span, parse_window,
                      split_overrides, volume_fields)
from .renderer import VolumeRenderer, VolumeScene

__all__ = [
    "BRICK_SIZE", "MODES", "TEXEL_MAX", "ScalarField", "ScalarMapping", "VolumeOptions",
    "VolumeRenderer", "VolumeScene", "VolumeWarning", "as_field", "as_volume", "brick_min_max", "drawn_extent",
    "gaussian_blur", "occupancy", "parse_ranges", "parse_span", "parse_window",
    "prepare_field", "render_volume", "resolve_mapping", "split_overrides", "volume_fields",
]
