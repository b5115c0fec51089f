"""The volume on the GPU's terms: normalised 16-bit texels, their histogram, the coarse min/max
grid of empty-space skipping, and where the texels lie in the unit-cube object space."""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..camera import box_corners
from ..errors import InputError, UsageError, VolumeWarning
from ..gpu.context import capabilities
from ..limits import VOLUME_DRAW_BYTES_PER_VOXEL, check_memory

TEXEL_MAX = 65535          # scalars live in a normalised 16-bit texture
BRICK_SIZE = 8              # voxels per side of one empty-space-skipping brick


@dataclass
class ScalarField:
    """A volume made ready for a 3D texture: normalised 16-bit texels and where they lie.

    ``texels`` [z, y, x] uint16 map linearly to data values: texel 0 is ``value_lo``, 65535 is
    ``value_hi``. ``tex_to_object`` takes texture coordinates (0..1 over the voxels' outer faces)
    to the unit-cube object coordinates that index the noise: the physical (LPS) extent scaled
    uniformly into [0, 1]^3, aspect kept, as meshes are.
    """

    texels: np.ndarray
    value_lo: float
    value_hi: float
    spacing: tuple[float, float, float]
    tex_to_object: np.ndarray
    histogram: np.ndarray  # counts per texel value
    brick_min: np.ndarray  # per brick [z, y, x], texel units, with a one-voxel overlap
    brick_max: np.ndarray
    source: str = ""
    downsampled: tuple[int, int, int] = (1, 1, 1)

    _smoothed: dict = field(default_factory=dict, repr=False)

    def smoothed(self, sigma: float) -> np.ndarray:
        """The texels blurred with a Gaussian of ``sigma`` voxels (computed once per sigma)."""
        if sigma not in self._smoothed:
            self._smoothed[sigma] = gaussian_blur(self.texels, sigma)
        return self._smoothed[sigma]

    @property
    def dims(self) -> tuple[int, int, int]:
        nz, ny, nx = self.texels.shape
        return nx, ny, nz

    @property
    def brick_size(self) -> int:
        return BRICK_SIZE

    def to_texel(self, value: float) -> float:
        """A data value in texel units (0..1 over the data's range; may lie outside)."""
        if math.isinf(value):
            return math.copysign(1e30, value)
        return (value - self.value_lo) / (self.value_hi - self.value_lo)

    def to_value(self, texel: float) -> float:
        return self.value_lo + texel * (self.value_hi - self.value_lo)

    def percentile(self, q: float) -> float:
        """The ``q``-th percentile of the voxel values, from the texel histogram."""
        cumulative = np.cumsum(self.histogram)
        index = int(np.searchsorted(cumulative, q / 100.0 * cumulative[-1], side="left"))
        return self.to_value(min(index, TEXEL_MAX) / TEXEL_MAX)


def _downsample(data: np.ndarray, factors: tuple[int, int, int]) -> np.ndarray:
    """Block means over ``factors`` (z, y, x) voxels; edges padded by repetition."""
    out = data
    for axis, f in enumerate(factors):
        if f == 1:
            continue
        n = out.shape[axis]
        pad = [(0, 0)] * 3
        pad[axis] = (0, (-n) % f)
        padded = np.pad(out, pad, mode="edge")
        shape = list(padded.shape)
        shape[axis:axis + 1] = [shape[axis] // f, f]
        out = padded.reshape(shape).mean(axis=axis + 1, dtype=np.float64).astype(np.float32)
    return out


def _normalised_texels(data: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """uint16 texels and their histogram, slab by slab so a 512³ volume needs no float copy."""
    texels = np.empty(data.shape, dtype=np.uint16)
    histogram = np.zeros(TEXEL_MAX + 1, dtype=np.int64)
    scale = TEXEL_MAX / (hi - lo)
    slab = max(1, (1 << 22) // max(1, data.shape[1] * data.shape[2]))
    for z in range(0, data.shape[0], slab):
        part = data[z:z + slab].astype(np.float64 if data.dtype.itemsize > 4 else np.float32)
        part -= lo
        part *= scale
        np.rint(part, out=part)
        np.clip(part, 0, TEXEL_MAX, out=part)
        texels[z:z + slab] = part
        histogram += np.bincount(texels[z:z + slab].ravel(), minlength=TEXEL_MAX + 1)
    return texels, histogram


def gaussian_blur(texels: np.ndarray, sigma: float) -> np.ndarray:
    """A Gaussian blur of [z, y, x] uint16 texels (edges repeated), back to uint16."""
    from scipy import ndimage

    blurred = ndimage.gaussian_filter(texels, sigma, mode="nearest", truncate=2.5,
                                      output=np.float32)
    np.rint(blurred, out=blurred)
    return np.clip(blurred, 0, TEXEL_MAX).astype(np.uint16)


def _window_reduce(a: np.ndarray, axis: int, size: int, reduce) -> np.ndarray:
    """Per block of ``size`` along ``axis``, ``reduce`` over the block and one voxel either
    side: what trilinear samples and central differences inside the block can touch."""
    n = a.shape[axis]
    blocks = -(-n // size)
    pad = [(0, 0)] * 3
    pad[axis] = (1, blocks * size - n + 1)
    padded = np.pad(a, pad, mode="edge")
    core = np.take(padded, np.arange(1, 1 + blocks * size), axis=axis)
    shape = list(core.shape)
    shape[axis:axis + 1] = [blocks, size]
    inner = reduce.reduce(core.reshape(shape), axis=axis + 1)
    left = np.take(padded, np.arange(0, blocks * size, size), axis=axis)
    right = np.take(padded, np.arange(size + 1, blocks * size + 2, size), axis=axis)
    return reduce(inner, reduce(left, right))


def brick_min_max(texels: np.ndarray, size: int = BRICK_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """The coarse min/max grid of empty-space skipping, [z, y, x] per brick of ``size``³."""
    lo, hi = texels, texels
    for axis in range(3):
        lo = _window_reduce(lo, axis, size, np.minimum)
        hi = _window_reduce(hi, axis, size, np.maximum)
    return lo, hi


def prepare_field(volume, max_size: int | None = None, max_memory=None) -> ScalarField:
    """Normalise ``volume`` (a ``stipple.io.volume.Volume``) into 16-bit texels, downsampling
    with a warning where it exceeds the driver's 3D texture size, and place it in object space.
    What drawing it takes beyond its data must fit in memory (``stipple.limits``)."""
    data = volume.data
    check_memory(data.size * VOLUME_DRAW_BYTES_PER_VOXEL,
                 f"{'x'.join(str(n) for n in data.shape[::-1])} voxels",
                 volume.source or "volume", max_memory)
    spacing = np.asarray(volume.spacing, dtype=np.float64)
    limit = max_size or capabilities().max_3d_texture_size
    shape_zyx = np.asarray(data.shape)
    factors = tuple(int(-(-n // limit)) for n in shape_zyx)
    if any(f > 1 for f in factors):
        new_shape = -(-shape_zyx // np.asarray(factors))
        warnings.warn(
            f"{volume.source or 'volume'}: {data.shape[2]}x{data.shape[1]}x{data.shape[0]} "
            f"voxels exceed the driver's 3D texture size of {limit}; drawing it downsampled to "
            f"{new_shape[2]}x{new_shape[1]}x{new_shape[0]}", VolumeWarning, stacklevel=3)
        # keep the physical extent: spacing grows by the ratio of the voxel counts
        spacing = spacing * (shape_zyx / new_shape)[::-1]
        data = _downsample(data, factors)
    lo, hi = float(data.min()), float(data.max())
    if not hi > lo:
        raise InputError(f"{volume.source or 'volume'}: every voxel has the value {lo}: "
                         "nothing to draw")
    texels, histogram = _normalised_texels(data, lo, hi)
    brick_lo, brick_hi = brick_min_max(texels)
    return ScalarField(texels, lo, hi, tuple(spacing), _tex_to_object(volume, texels.shape,
                                                                      spacing),
                       histogram, brick_lo, brick_hi, volume.source, factors[::-1])


def _tex_to_object(volume, shape_zyx: tuple[int, int, int], spacing: np.ndarray) -> np.ndarray:
    """Texture coordinates -> LPS millimetres -> the unit cube (aspect kept)."""
    dims = np.asarray(shape_zyx[::-1], dtype=np.float64)
    tex_to_index = np.eye(4)
    tex_to_index[:3, :3] = np.diag(dims)
    tex_to_index[:3, 3] = -0.5  # voxel centres sit at integer indices
    # the volume's own placement, with the voxel size of the (maybe downsampled) texels
    index_to_lps = dataclasses.replace(volume, spacing=tuple(spacing)).index_to_lps
    tex_to_lps = index_to_lps @ tex_to_index
    lps = (tex_to_lps @ box_corners((0, 0, 0), (1, 1, 1)).T).T[:, :3]
    low, extent = lps.min(axis=0), float((lps.max(axis=0) - lps.min(axis=0)).max())
    lps_to_object = np.eye(4)
    lps_to_object[:3, :3] /= extent
    lps_to_object[:3, 3] = -low / extent
    return lps_to_object @ tex_to_lps


def as_volume(source: Any, *, shape=None, dtype=None, endian: str = "little", spacing=None,
              series: str | None = None, max_memory=None):
    """A ``Volume`` from a path (any format ``load_volume`` reads), a [z, y, x] array, or a
    ``Volume``. ``spacing`` (x, y, z mm) applies to arrays and replaces a file's own."""
    from ..io.volume import Volume, checked_spacing_option, from_array, load_volume

    if isinstance(source, Volume):
        if spacing is not None:
            source = dataclasses.replace(source, spacing=checked_spacing_option(spacing,
                                                                               source.source))
        return source
    if isinstance(source, (str, os.PathLike)):
        return load_volume(source, shape=shape, dtype=dtype, endian=endian, spacing=spacing,
                           series=series, max_memory=max_memory)
    if isinstance(source, np.ndarray) or hasattr(source, "__array__"):
        if shape is not None or dtype is not None or series is not None:
            raise UsageError("shape, dtype and series describe files; an array has its own")
        return from_array(np.asarray(source), spacing if spacing is not None else (1, 1, 1))
    raise InputError(f"cannot render {type(source).__name__} as a volume: give a volume file "
                     "path, a [z, y, x] array or a stipple Volume")
