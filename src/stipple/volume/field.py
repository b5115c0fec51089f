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
from ..limits import VOLUME_DRAW_BYTES_PER_VOXEL, check_memory

TEXEL_MAX = 65535          # scalars live in a normalised 16-bit texture
BRICK_SIZE = 8              # voxels per side of one empty-space-skipping brick


@dataclass
class ScalarField:
    """A volume made ready for 3D textures: its values as normalised 16-bit texels, made a
    region at a time, and where they lie.

    Texels [z, y, x] uint16 map linearly to data values: texel 0 is ``value_lo``, 65535 is
    ``value_hi``. ``data`` is the volume's own array (not copied; block means of it where it
    was downsampled): ``texel_region`` and ``smoothed_region`` make the texels of any block
    from it, so a gigabyte volume is never held twice. ``texels`` and ``smoothed`` give the
    whole volume (made on first use and kept: for small volumes, the viewer and tests).
    ``tex_to_object`` takes texture coordinates (0..1 over the voxels' outer faces) to the
    unit-cube object coordinates that index the noise: the physical (LPS) extent scaled
    uniformly into [0, 1]^3, aspect kept, as meshes are.
    """

    data: np.ndarray
    value_lo: float
    value_hi: float
    spacing: tuple[float, float, float]
    tex_to_object: np.ndarray
    histogram: np.ndarray  # counts per texel value
    brick_min: np.ndarray  # per brick [z, y, x], texel units, with a one-voxel overlap
    brick_max: np.ndarray
    source: str = ""
    downsampled: tuple[int, int, int] = (1, 1, 1)
    # the extrema of the framing cells (mapping.drawn_extent): (cell size, min, max)
    framing: tuple[int, np.ndarray, np.ndarray] | None = None

    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def texels(self) -> np.ndarray:
        """Every texel, [z, y, x] uint16 (made on first use and kept)."""
        if "texels" not in self._cache:
            self._cache["texels"] = self.texel_region((0, 0, 0), self.dims)
        return self._cache["texels"]

    def smoothed(self, sigma: float) -> np.ndarray:
        """The texels blurred with a Gaussian of ``sigma`` voxels (computed once per sigma)."""
        key = ("smoothed", sigma)
        if key not in self._cache:
            self._cache[key] = self.smoothed_region(sigma, (0, 0, 0), self.dims)
        return self._cache[key]

    def texel_region(self, lo: tuple[int, int, int], hi: tuple[int, int, int]) -> np.ndarray:
        """The texels of voxels ``lo`` to ``hi`` (x, y, z, ``hi`` excluded), [z, y, x]."""
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        if "texels" in self._cache:
            return self._cache["texels"][z0:z1, y0:y1, x0:x1]
        return texels_of(self.data[z0:z1, y0:y1, x0:x1], self.value_lo, self.value_hi)

    def smoothed_region(self, sigma: float, lo: tuple[int, int, int],
                        hi: tuple[int, int, int]) -> np.ndarray:
        """The blurred texels of voxels ``lo`` to ``hi``: the blur of the region grown by the
        kernel's reach (within the volume), cropped, so it equals that region of the whole
        volume's blur."""
        key = ("smoothed", sigma)
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        if key in self._cache:
            return self._cache[key][z0:z1, y0:y1, x0:x1]
        reach = blur_reach(sigma)
        dims = self.dims
        grown_lo = [max(0, v - reach) for v in lo]
        grown_hi = [min(n, v + reach) for v, n in zip(hi, dims)]
        blurred = gaussian_blur(self.texel_region(grown_lo, grown_hi), sigma)
        return np.ascontiguousarray(blurred[z0 - grown_lo[2]:z1 - grown_lo[2],
                                            y0 - grown_lo[1]:y1 - grown_lo[1],
                                            x0 - grown_lo[0]:x1 - grown_lo[0]])

    @property
    def dims(self) -> tuple[int, int, int]:
        nz, ny, nx = self.data.shape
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


SLAB_VOXELS = 1 << 22  # voxels normalised per step (a few planes of a large scan)


def texels_of(data: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """uint16 texels of a block of data, slab by slab through one float buffer, so no float
    copy of the block is made."""
    texels = np.empty(data.shape, dtype=np.uint16)
    scale = TEXEL_MAX / (hi - lo)
    precision = np.float64 if data.dtype.itemsize > 4 else np.float32
    slab = max(1, SLAB_VOXELS // max(1, data.shape[1] * data.shape[2]))
    work = np.empty((min(slab, data.shape[0]),) + data.shape[1:], dtype=precision)
    for z in range(0, data.shape[0], slab):
        part = work[:min(slab, data.shape[0] - z)]
        np.subtract(data[z:z + slab], precision(lo), out=part, dtype=precision,
                    casting="unsafe")
        part *= precision(scale)
        np.rint(part, out=part)
        np.clip(part, 0, TEXEL_MAX, out=part)
        texels[z:z + slab] = part
    return texels


def blur_reach(sigma: float) -> int:
    """Voxels either side a blur of ``sigma`` reads (scipy's radius at ``truncate=2.5``)."""
    return int(2.5 * float(sigma) + 0.5)


def gaussian_blur(texels: np.ndarray, sigma: float) -> np.ndarray:
    """A Gaussian blur of [z, y, x] uint16 texels (edges repeated), back to uint16."""
    from scipy import ndimage

    blurred = ndimage.gaussian_filter(texels, sigma, mode="nearest", truncate=2.5,
                                      output=np.float32)
    np.rint(blurred, out=blurred)
    np.clip(blurred, 0, TEXEL_MAX, out=blurred)
    return blurred.astype(np.uint16)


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


def _regrid(lo: np.ndarray, hi: np.ndarray, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """Extrema per block of ``factor``³ cells of a min/max grid: the grid of cells ``factor``
    times larger (cells with a one-voxel overlap join into cells with one)."""
    for axis in range(3):
        n = lo.shape[axis]
        pad = [(0, 0)] * 3
        pad[axis] = (0, (-n) % factor)
        lo, hi = np.pad(lo, pad, mode="edge"), np.pad(hi, pad, mode="edge")
        shape = list(lo.shape)
        shape[axis:axis + 1] = [shape[axis] // factor, factor]
        lo = lo.reshape(shape).min(axis=axis + 1)
        hi = hi.reshape(shape).max(axis=axis + 1)
    return lo, hi


def texel_extrema(data: np.ndarray, value_lo: float, value_hi: float,
                  size: int = BRICK_SIZE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The texel histogram and the min/max grid of bricks of ``size``³ (each with a one-voxel
    overlap), made from the data a slab of bricks at a time."""
    nz = data.shape[0]
    histogram = np.zeros(TEXEL_MAX + 1, dtype=np.int64)
    bricks_z = -(-nz // size)
    per_slab = max(1, SLAB_VOXELS // max(1, size * data.shape[1] * data.shape[2]))
    lows, highs = [], []
    for b0 in range(0, bricks_z, per_slab):
        b1 = min(bricks_z, b0 + per_slab)
        z0, z1 = b0 * size, min(nz, b1 * size)
        read0, read1 = max(0, z0 - 1), min(nz, z1 + 1)
        texels = texels_of(data[read0:read1], value_lo, value_hi)
        counted = texels[z0 - read0:z1 - read0].reshape(-1)
        for start in range(0, len(counted), 1 << 16):  # bincount widens to int64: a chunk
            histogram += np.bincount(counted[start:start + (1 << 16)],
                                     minlength=TEXEL_MAX + 1)
        # planes z0 - 1 .. b1 * size: edge planes repeated beyond the volume
        padded = np.pad(texels, ((1 - (z0 - read0), b1 * size + 1 - z1 - (read1 - z1)),
                                 (0, 0), (0, 0)), mode="edge")
        count = b1 - b0
        core = padded[1:1 + count * size].reshape(count, size, *padded.shape[1:])
        left = padded[0:count * size:size]
        right = padded[size + 1:count * size + 2:size]
        lo = np.minimum(core.min(axis=1), np.minimum(left, right))
        hi = np.maximum(core.max(axis=1), np.maximum(left, right))
        for axis in (1, 2):
            lo = _window_reduce(lo, axis, size, np.minimum)
            hi = _window_reduce(hi, axis, size, np.maximum)
        lows.append(lo)
        highs.append(hi)
    return histogram, np.concatenate(lows), np.concatenate(highs)


def prepare_field(volume, max_size: int | None = None, max_memory=None) -> ScalarField:
    """Normalise ``volume`` (a ``stipple.io.volume.Volume``) into 16-bit texel terms and place it
    in object space: the value range, the histogram and the min/max grids, made a slab at a
    time from the volume's own array (no copy of it is made). ``max_size`` block-averages a
    volume with a side beyond it down to fit, with a warning (``--downsample``, and the
    viewer); otherwise a volume beyond the driver's 3D texture size is drawn by bricks.
    What drawing it takes beyond its data must fit in memory (``stipple.limits``)."""
    data = volume.data
    check_memory(data.size * VOLUME_DRAW_BYTES_PER_VOXEL,
                 f"{'x'.join(str(n) for n in data.shape[::-1])} voxels",
                 volume.source or "volume", max_memory)
    spacing = np.asarray(volume.spacing, dtype=np.float64)
    shape_zyx = np.asarray(data.shape)
    factors = (1, 1, 1)
    if max_size is not None:
        factors = tuple(int(-(-n // max_size)) for n in shape_zyx)
    if any(f > 1 for f in factors):
        new_shape = -(-shape_zyx // np.asarray(factors))
        warnings.warn(
            f"{volume.source or 'volume'}: {data.shape[2]}x{data.shape[1]}x{data.shape[0]} "
            f"voxels exceed {max_size} voxels a side; drawing it downsampled to "
            f"{new_shape[2]}x{new_shape[1]}x{new_shape[0]}", VolumeWarning, stacklevel=3)
        # keep the physical extent: spacing grows by the ratio of the voxel counts
        spacing = spacing * (shape_zyx / new_shape)[::-1]
        data = _downsample(data, factors)
    lo, hi = float(data.min()), float(data.max())
    if not hi > lo:
        raise InputError(f"{volume.source or 'volume'}: every voxel has the value {lo}: "
                         "nothing to draw")
    histogram, brick_lo, brick_hi = texel_extrema(data, lo, hi)
    prepared = ScalarField(data, lo, hi, tuple(spacing),
                           _tex_to_object(volume, data.shape, spacing), histogram, brick_lo,
                           brick_hi, volume.source, factors[::-1])
    prepared.framing = _framing_extrema(prepared)
    return prepared


FRAMING_CELLS = 64  # cells per side, at most, of the grid that finds the drawn part's extent


def _framing_extrema(field: ScalarField) -> tuple[int, np.ndarray, np.ndarray]:
    """The min/max grid ``mapping.drawn_extent`` frames the view with: cells of about 1/64 of
    the largest side; for volumes beyond 512 voxels a side a multiple of the brick size, so it
    comes from the brick grid without another pass over the data."""
    cell = max(1, -(-max(field.dims) // FRAMING_CELLS))
    if cell == BRICK_SIZE:
        return cell, field.brick_min, field.brick_max
    if cell > BRICK_SIZE:
        factor = -(-cell // BRICK_SIZE)
        return (factor * BRICK_SIZE, *_regrid(field.brick_min, field.brick_max, factor))
    _histogram, lo, hi = texel_extrema(field.data, field.value_lo, field.value_hi, cell)
    return cell, lo, hi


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
