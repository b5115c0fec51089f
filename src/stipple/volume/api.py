"""The Python API for volumes: ``render_volume(array_or_path, ...)``, and ``as_volume``, which
turns a path, an array or a ``Volume`` into a checked ``Volume``."""

from __future__ import annotations

import os
from typing import Any

from ..camera import Camera
from ..errors import UsageError
from ..gpu import context
from ..image import StippleImage
from ..progress import Progress, progress_for
from ..render import check_dpi, draw, resolve
from ..style import Style
from .field import ScalarField, as_volume, prepare_field
from .options import VolumeOptions, split_overrides
from .renderer import VolumeScene


def render_volume(source: Any, style: Style | str | None = None, camera: Camera | None = None,
                  *, dpi: float | None = None, options: VolumeOptions | None = None,
                  shape=None, dtype=None, endian: str = "little", spacing=None,
                  series: str | None = None, progress: bool | Progress | None = None,
                  max_memory: Any = None, downsample: bool = False, vector: bool = False,
                  **overrides: Any):
    """Render a scalar volume as a stipple drawing.

    ``source`` is a volume file (NRRD, NIfTI, DICOM file or folder, .npy/.npz, raw with
    ``shape``/``dtype``/``endian``), a [z, y, x] array, a ``Volume``, or a ``ScalarField``
    from ``prepare_field`` (to draw several views without preparing it again). Keyword
    overrides set single VolumeOptions, Style or Camera fields::

        render_volume("ct.nrrd", mode="dvr", ranges=["300:3000=0.8"], view=(30, 10))

    Volumes are placed in their LPS patient frame, and the camera's up axis defaults to z
    (superior), so the default view looks at a scan from the front. ``max_memory`` (bytes, or
    ``"4G"``) replaces the memory budget a load and its render are checked against before
    anything is allocated (``stipple.limits``). A volume beyond the driver's 3D texture size
    (or too large for one texture) is drawn by bricks at full resolution; ``downsample=True``
    block-averages one with a side beyond that size down to fit instead, with a warning. ``progress`` (default: when
    stderr is a terminal; or a ``stipple.progress.Progress`` to report to) shows how far the
    load and the render are, for runs that take more than a couple of seconds. ``vector=True``
    returns a ``stipple.vector.VectorDrawing`` instead of a ``StippleImage``, as for
    ``render``.
    """
    volume_changes, rest = split_overrides(overrides)
    options = (options or VolumeOptions()).replace(**volume_changes)
    if camera is None:
        camera = Camera(up="z")
    style, camera = resolve(style, camera, **rest)
    check_dpi(dpi)
    if vector:
        from ..vector import check_vector_style
        check_vector_style(style)  # before the volume is loaded
    with progress_for(progress) as shown:
        field = as_field(source, shape=shape, dtype=dtype, endian=endian, spacing=spacing,
                         series=series, max_memory=max_memory, progress=shown,
                         downsample=downsample)
        return draw(VolumeScene(field, options), style, camera, dpi, progress=shown,
                    vector=vector)


def as_field(source: Any, *, shape=None, dtype=None, endian: str = "little", spacing=None,
             series: str | None = None, max_memory: Any = None,
             progress: bool | Progress | None = False,
             downsample: bool = False) -> ScalarField:
    """A ``ScalarField`` from anything ``as_volume`` takes (loaded and prepared), or a
    ScalarField as it is. ``downsample``: block-average a volume with a side beyond the
    driver's 3D texture size down to fit (instead of drawing it by bricks)."""
    if isinstance(source, ScalarField):
        if any(v is not None for v in (shape, dtype, spacing, series)):
            raise UsageError("shape, dtype, spacing and series describe a volume to load; "
                             "a prepared ScalarField has them already")
        return source
    with progress_for(progress) as shown:
        with shown.task(f"loading {_name(source)}"):
            volume = as_volume(source, shape=shape, dtype=dtype, endian=endian,
                               spacing=spacing, series=series, max_memory=max_memory)
        with shown.task("preparing the volume"):
            limit = context.capabilities().max_3d_texture_size if downsample else None
            return prepare_field(volume, max_size=limit, max_memory=max_memory)


def _name(source: Any) -> str:
    return str(source) if isinstance(source, (str, os.PathLike)) else "the volume"
