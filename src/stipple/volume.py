"""The Python API for volumes: ``render_volume(array_or_path, ...)`` (paper section 3.4).

A scalar volume (CT, MR, simulation) is drawn with no surface extraction step: the voxels go
into a 3D texture once, and a ray per pixel either finds where it first enters the chosen scalar
ranges (``iso``) or composites shade and opacity through them (``dvr``). Either way the result is
stippled with the same lighting, noise and stipple test as a mesh, indexed by the sample's object
position in the same unit-cube convention, and written to the same G-buffer, so the shared post
passes (silhouettes, anti-aliasing) apply to volumes too.

``VolumeOptions`` holds the parameters that map scalars to the picture; like ``Style`` its fields
carry the CLI's help and parsers, so ``stipple volume`` builds its flags from them.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .camera import Camera, box_corners
from .errors import InputError, UsageError
from .gpu.context import capabilities
from .image import StippleImage
from .passes.volume_pass import MAX_RANGES, VolumePass
from .render import Renderer, check_dpi, draw, resolve
from .style import (Style, option, parse_bool, parse_choice, parse_number,
                    parse_option_fields)

MODES = ("iso", "dvr")
TEXEL_MAX = 65535          # scalars live in a normalised 16-bit texture
BRICK_SIZE = 8              # voxels per side of one empty-space-skipping brick
PROGRESS_AFTER_S = 2.0     # show progress when a render is expected to take longer


class VolumeWarning(UserWarning):
    """Something about a volume the user should know, that does not stop the render
    (downsampling beyond the driver's 3D texture size, ranges that hold no voxel)."""


# -- value parsers -------------------------------------------------------------------------

def _number(text: str, what: str, original: Any) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{what} must be LO:HI with numbers, got {original!r}") from None
    if math.isnan(value):
        raise UsageError(f"{what} must be LO:HI with numbers, got {original!r}")
    return value


def parse_span(value: Any, what: str, open_ends: bool) -> tuple[float, float]:
    """``"LO:HI"`` (or a pair) to two floats with LO < HI; with ``open_ends`` an empty side is
    unbounded (``"300:"`` is everything from 300 up)."""
    if isinstance(value, str):
        parts = value.split(":")
        if len(parts) != 2:
            raise UsageError(f"{what} must be LO:HI, got {value!r}")
        texts = [p.strip() for p in parts]
        if open_ends:
            lo = -math.inf if texts[0] == "" else _number(texts[0], what, value)
            hi = math.inf if texts[1] == "" else _number(texts[1], what, value)
        else:
            lo, hi = (_number(t, what, value) for t in texts)
    elif isinstance(value, (list, tuple)) and len(value) == 2:
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise UsageError(f"{what} must be LO:HI with numbers, got {value!r}") from None
        if math.isnan(lo) or math.isnan(hi):
            raise UsageError(f"{what} must be LO:HI with numbers, got {value!r}")
    else:
        raise UsageError(f"{what} must be LO:HI, got {value!r}")
    if not open_ends and not (math.isfinite(lo) and math.isfinite(hi)):
        raise UsageError(f"{what} must be LO:HI with finite numbers, got {value!r}")
    if not lo < hi:
        raise UsageError(f"{what} must have LO < HI, got {value!r}")
    return lo, hi


def parse_window(value: Any, what: str) -> tuple[float, float] | None:
    return None if value is None else parse_span(value, what, open_ends=False)


Range = tuple[float, float, "float | None"]


def _parse_range(value: Any, what: str) -> Range:
    opacity = None
    if isinstance(value, str):
        span, _, alpha = value.partition("=")
        if _:
            opacity = parse_number(float, 0.0, 1.0)(alpha.strip(), f"{what} opacity")
        lo, hi = parse_span(span, what, open_ends=True)
    elif isinstance(value, (list, tuple)) and len(value) in (2, 3):
        lo, hi = parse_span(tuple(value[:2]), what, open_ends=True)
        if len(value) == 3 and value[2] is not None:
            opacity = parse_number(float, 0.0, 1.0)(value[2], f"{what} opacity")
    else:
        raise UsageError(f"{what} must be LO:HI or LO:HI=OPACITY, got {value!r}")
    return lo, hi, opacity


def parse_ranges(value: Any, what: str) -> tuple[Range, ...]:
    """One range (``"300:3000"``, ``"300:3000=0.8"``, ``(300, 3000)``, ``(300, 3000, 0.8)``)
    or a sequence of them."""
    if value is None:
        return ()
    if isinstance(value, str):
        items = [value]
    elif (isinstance(value, (list, tuple)) and len(value) in (2, 3)
          and all(isinstance(v, (int, float)) or v is None for v in value)
          and not isinstance(value[0], bool)):
        items = [value]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        raise UsageError(f"{what} must be LO:HI or LO:HI=OPACITY, got {value!r}")
    if len(items) > MAX_RANGES:
        raise UsageError(f"at most {MAX_RANGES} {what} options, got {len(items)}")
    return tuple(_parse_range(item, what) for item in items)


@dataclass(frozen=True)
class VolumeOptions:
    """How scalar values become a picture. Values are in the data's own units (Hounsfield
    units for a CT)."""

    mode: str = option("iso", parse_choice(MODES),
                       "iso: the first entry of each ray into the ranges, drawn as a surface; "
                       "dvr: direct volume rendering, one stipple test at half opacity", "MODE")
    iso: float | None = option(None, parse_number(float),
                               "iso mode: the surface value [default: the lower end of the first "
                               "range, else the middle of the window]", "VALUE")
    window: tuple[float, float] | None = option(
        None, parse_window, "the values of interest, LO:HI: iso mode's default surface is at "
        "its middle, and dvr without ranges ramps opacity from its middle to HI [default: the "
        "data's 1st to 99th percentile]", "LO:HI")
    ranges: tuple[Range, ...] = option(
        (), parse_ranges, "a scalar range that carries stipples, repeatable; LO: or :HI are open; "
        "in dvr it may carry its own opacity, 300:3000=0.8", "LO:HI[=OPACITY]", flag="--range",
        multiple=True)
    opacity: float = option(0.3, parse_number(float, 0.0, 1.0),
                            "dvr: opacity per voxel of ranges without their own, and at the top "
                            "of the ramp used when no range is given", "ALPHA")
    step: float = option(0.5, parse_number(float, 0.05, 4.0),
                         "ray step in voxels (smaller: finer and slower)", "VOXELS")
    smooth: float = option(1.0, parse_number(float, 0.0, 4.0),
                           "blur (Gaussian sigma in voxels) of the copy that normals are taken "
                           "from, so a scan's noise does not speckle the shading; 0: the data "
                           "itself", "SIGMA")
    composite: bool = option(False, parse_bool,
                             "dvr: stipple every sample and composite them into greys, instead "
                             "of one black-or-white test per pixel", negatable=True)

    def __post_init__(self):
        parse_option_fields(self)

    def replace(self, **changes: Any) -> "VolumeOptions":
        unknown = sorted(set(changes) - set(volume_fields()))
        if unknown:
            raise UsageError(f"unknown volume parameter {unknown[0]!r}")
        return dataclasses.replace(self, **changes)


def volume_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(VolumeOptions)}


# -- the volume on the GPU's terms ----------------------------------------------------------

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


def prepare_field(volume, max_size: int | None = None) -> ScalarField:
    """Normalise ``volume`` (a ``stipple.io.volume.Volume``) into 16-bit texels, downsampling
    with a warning where it exceeds the driver's 3D texture size, and place it in object space."""
    data = volume.data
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


# -- scalar mapping: window, ranges, iso ----------------------------------------------------

@dataclass(frozen=True)
class ScalarMapping:
    """The options resolved against one volume, in data units and in texel units."""

    mode: str
    window: tuple[float, float]
    iso: float | None
    ranges: tuple[tuple[float, float, float], ...]  # data units, opacity filled in
    # dvr with no ranges: opacity ramps from 0 at the window's middle to --opacity at its top
    ramp: tuple[float, float] | None

    def texel_ranges(self, field: ScalarField) -> list[tuple[float, float, float]] | None:
        if self.ramp is not None:
            return None
        if self.mode == "iso" and self.iso is not None:
            return [(field.to_texel(self.iso), 1e30, 1.0)]
        return [(field.to_texel(lo), field.to_texel(hi), a) for lo, hi, a in self.ranges]

    def texel_ramp(self, field: ScalarField) -> tuple[float, float]:
        lo, hi = self.ramp if self.ramp is not None else self.window
        return field.to_texel(lo), field.to_texel(hi)


def _fmt(value: float) -> str:
    return f"{value:g}"


def resolve_mapping(options: VolumeOptions, field: ScalarField) -> ScalarMapping:
    """The defaults: window = 1st..99th percentile; iso = the lower end of the first
    range, else the middle of the window. dvr without ranges ramps opacity from the window's
    middle (where the default iso surface lies) to its top, so it shows what iso shows, through
    itself, rather than fogging the whole volume with its commonest values."""
    if options.window is not None:
        window = options.window
    else:
        lo, hi = field.percentile(1.0), field.percentile(99.0)
        if not hi > lo:  # mostly one value (a mask, a sparse volume): use the full range
            lo, hi = field.value_lo, field.value_hi
        window = (lo, hi)
    ranges = tuple((lo, hi, options.opacity if a is None else a) for lo, hi, a in options.ranges)
    iso = options.iso
    if options.mode == "iso":
        if iso is not None and ranges and not any(lo <= iso <= hi for lo, hi, _ in ranges):
            raise UsageError(f"--iso {_fmt(iso)} lies outside every --range: it would draw "
                             "nothing")
        if iso is None and not ranges:
            iso = 0.5 * (window[0] + window[1])
        if iso is not None:
            ranges_used = ((iso, math.inf),)
        else:
            ranges_used = tuple((lo, hi) for lo, hi, _ in ranges)
        if iso is not None and not field.value_lo < iso <= field.value_hi:
            warnings.warn(f"{field.source or 'volume'}: --iso {_fmt(iso)} is outside the data's "
                          f"values {_fmt(field.value_lo)}..{_fmt(field.value_hi)}: the picture "
                          "is empty or one block", VolumeWarning, stacklevel=3)
    ramp = None
    if options.mode == "dvr":
        if not ranges:
            ramp = (0.5 * (window[0] + window[1]), window[1])
        ranges_used = tuple((lo, hi) for lo, hi, _ in ranges) or ((ramp[0], math.inf),)
    if not any(lo <= field.value_hi and hi >= field.value_lo for lo, hi in ranges_used):
        warnings.warn(f"{field.source or 'volume'}: no voxel value lies in the chosen ranges "
                      f"(the data spans {_fmt(field.value_lo)}..{_fmt(field.value_hi)}): the "
                      "picture is empty", VolumeWarning, stacklevel=3)
    return ScalarMapping(options.mode, window, iso, ranges, ramp)


def _touching(lo: np.ndarray, hi: np.ndarray, field: ScalarField,
              mapping: ScalarMapping) -> tuple[np.ndarray, np.ndarray]:
    """For cells with texel ranges [lo, hi]: (may hold something drawn, wholly inside)."""
    lo = lo.astype(np.float64) / TEXEL_MAX
    hi = hi.astype(np.float64) / TEXEL_MAX
    spans = mapping.texel_ranges(field)
    if spans is None:  # the dvr ramp: opacity above its lower end
        return hi > mapping.texel_ramp(field)[0], np.zeros(lo.shape, dtype=bool)
    touches = np.zeros(lo.shape, dtype=bool)
    inside = np.zeros(lo.shape, dtype=bool)
    for r_lo, r_hi, _ in spans:
        touches |= (hi >= r_lo) & (lo <= r_hi)
        inside |= (lo >= r_lo) & (hi <= r_hi)
    return touches, inside


def occupancy(field: ScalarField, mapping: ScalarMapping) -> np.ndarray:
    """Per brick [z, y, x]: whether rays must sample it.

    iso: where a brick may hold the entry into the ranges (neither wholly inside nor wholly
    outside them); a ray meeting a brick wholly inside stops at its first sample, which every
    brick gets. dvr: wherever opacity may be non-zero.
    """
    touches, inside = _touching(field.brick_min, field.brick_max, field, mapping)
    return touches & ~inside if mapping.mode == "iso" else touches


FRAMING_CELLS = 64  # cells per side, at most, of the grid that finds the drawn part's extent


def drawn_extent(field: ScalarField, mapping: ScalarMapping) -> tuple[np.ndarray, np.ndarray]:
    """The texture-space box around what may be drawn (the whole volume when nothing is), and
    the object-space points (cell corners) whose bounding sphere frames the view.

    Measured on a grid of at most 64 cells a side, so the default view fits the drawing nearly
    as tightly as a mesh's bounding sphere fits a mesh. Cells outside the box are wholly
    outside the ranges, one voxel of overlap included, so a ray never enters the box inside
    them and the box's faces never show as false cut surfaces."""
    dims = np.asarray(field.dims, dtype=np.float64)
    cell = max(1, -(-int(dims.max()) // FRAMING_CELLS))
    lo, hi = brick_min_max(field.texels, cell) if cell != BRICK_SIZE else (field.brick_min,
                                                                          field.brick_max)
    drawn, _ = _touching(lo, hi, field, mapping)
    if not drawn.any():
        box = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
        corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    else:
        zs, ys, xs = np.nonzero(drawn)
        first = np.stack([xs, ys, zs], axis=1).astype(np.float64) * cell
        cells = np.concatenate([first + cell * np.array(offset, dtype=np.float64)
                                for offset in np.ndindex(2, 2, 2)])
        corners = np.clip(cells / dims, 0.0, 1.0)
        box = np.array([corners.min(axis=0), corners.max(axis=0)])
    homogeneous = np.hstack([corners, np.ones((len(corners), 1))])
    points = (field.tex_to_object @ homogeneous.T).T[:, :3]
    return box, points


# -- the renderer ---------------------------------------------------------------------------

class VolumeRenderer(Renderer):
    """A scalar volume drawn by the volume pass; GPU objects made once, so re-drawing costs only
    the passes (the benchmark, an animation)."""

    def __init__(self, volume: Any, style: Style, camera: Camera,
                 options: VolumeOptions | None = None, dpi: float | None = None, *,
                 field: ScalarField | None = None, skip_empty: bool = True):
        """``field`` reuses a prepared ScalarField (several views or modes of one volume);
        ``skip_empty=False`` samples every brick (to measure what empty-space skipping saves:
        the picture is the same)."""
        self.options = options = options if options is not None else VolumeOptions()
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
            smoothed=self.field.smoothed(options.smooth) if options.smooth > 0 else None,
            ranges=self.mapping.texel_ranges(self.field),
            ramp=self.mapping.texel_ramp(self.field), opacity=options.opacity,
            step=options.step)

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
    ``skip_empty=False`` samples every brick (to measure what empty-space skipping saves)."""

    def __init__(self, field: ScalarField, options: VolumeOptions | None = None, *,
                 skip_empty: bool = True):
        self.field = field
        self.options = options if options is not None else VolumeOptions()
        self.skip_empty = skip_empty

    def default_camera(self) -> Camera:
        return Camera(up="z")

    def renderer(self, style: Style, camera: Camera, dpi: float | None = None) -> Renderer:
        return VolumeRenderer(None, style, camera, self.options, dpi, field=self.field,
                              skip_empty=self.skip_empty)


# -- the API --------------------------------------------------------------------------------

def as_volume(source: Any, *, shape=None, dtype=None, endian: str = "little", spacing=None,
              series: str | None = None):
    """A ``Volume`` from a path (any format ``load_volume`` reads), a [z, y, x] array, or a
    ``Volume``. ``spacing`` (x, y, z mm) applies to arrays and replaces a file's own."""
    from .io.volume import Volume, checked_spacing_option, from_array, load_volume

    if isinstance(source, Volume):
        if spacing is not None:
            source = dataclasses.replace(source, spacing=checked_spacing_option(spacing,
                                                                               source.source))
        return source
    if isinstance(source, (str, os.PathLike)):
        return load_volume(source, shape=shape, dtype=dtype, endian=endian, spacing=spacing,
                           series=series)
    if isinstance(source, np.ndarray) or hasattr(source, "__array__"):
        if shape is not None or dtype is not None or series is not None:
            raise UsageError("shape, dtype and series describe files; an array has its own")
        return from_array(np.asarray(source), spacing if spacing is not None else (1, 1, 1))
    raise InputError(f"cannot render {type(source).__name__} as a volume: give a volume file "
                     "path, a [z, y, x] array or a stipple Volume")


def stent_ct():
    """The built-in CT of an abdomen with an aortic stent graft (stipple/data/NOTICE.md)."""
    from importlib import resources

    from .io.volume import load_volume

    with resources.as_file(resources.files("stipple").joinpath("data", "stent.nrrd")) as path:
        volume = load_volume(path)
    volume.source = "built-in stent CT"
    return volume


# Views of the built-in stent CT that read well (the demo, docs/volumes.md). Values: about 0 fat,
# 125 soft tissue, 250-450 contrast-filled vessels and spongy bone, 600 and up cortical bone,
# calcifications and the stent's wires (see stipple/data/NOTICE.md).
STENT_VIEWS = {
    # the stent graft's wire frame and the calcified plaque beside it, outlined
    "stent-iso": dict(ranges=["600:"], silhouettes=True, zoom=1.3),
    # the contrast-filled aorta as a faint cloud, with the stent and bone opaque inside it
    "stent-dvr": dict(mode="dvr", ranges=["250:600=0.05", "600:=1.0"], zoom=1.3),
}


class _Progress:
    """Progress on stderr (rich), shown only when the render looks like taking a while."""

    def __init__(self):
        self.start = time.perf_counter()
        self.bar = None
        self.task = None

    def __call__(self, done: int, total: int) -> None:
        elapsed = time.perf_counter() - self.start
        if self.bar is None:
            if done >= total or elapsed / done * total < PROGRESS_AFTER_S:
                return
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TimeRemainingColumn

            self.bar = Progress("rendering", BarColumn(), TimeRemainingColumn(),
                                console=Console(file=sys.stderr), transient=True)
            self.bar.start()
            self.task = self.bar.add_task("volume", total=total)
        self.bar.update(self.task, completed=done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def split_overrides(overrides: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(VolumeOptions fields, the rest: Style and Camera fields)."""
    keys = set(volume_fields())
    return ({k: v for k, v in overrides.items() if k in keys},
            {k: v for k, v in overrides.items() if k not in keys})


def render_volume(source: Any, style: Style | str | None = None, camera: Camera | None = None,
                  *, dpi: float | None = None, options: VolumeOptions | None = None,
                  shape=None, dtype=None, endian: str = "little", spacing=None,
                  series: str | None = None, progress: bool | None = None,
                  **overrides: Any) -> StippleImage:
    """Render a scalar volume as a stipple drawing.

    ``source`` is a volume file (NRRD, NIfTI, DICOM file or folder, .npy/.npz, raw with
    ``shape``/``dtype``/``endian``), a [z, y, x] array, a ``Volume``, or a ``ScalarField``
    from ``prepare_field`` (to draw several views without preparing it again). Keyword
    overrides set single VolumeOptions, Style or Camera fields::

        render_volume("ct.nrrd", mode="dvr", ranges=["300:3000=0.8"], view=(30, 10))

    Volumes are placed in their LPS patient frame, and the camera's up axis defaults to z
    (superior), so the default view looks at a scan from the front. ``progress`` (default: when
    stderr is a terminal) shows a bar for renders that take more than a couple of seconds.
    """
    volume_changes, rest = split_overrides(overrides)
    options = (options or VolumeOptions()).replace(**volume_changes)
    if camera is None:
        camera = Camera(up="z")
    style, camera = resolve(style, camera, **rest)
    check_dpi(dpi)
    scene = VolumeScene(as_field(source, shape=shape, dtype=dtype, endian=endian,
                                 spacing=spacing, series=series), options)
    show = sys.stderr.isatty() if progress is None else progress
    bar = _Progress() if show else None
    try:
        return draw(scene, style, camera, dpi, progress=bar)
    finally:
        if bar is not None:
            bar.close()


def as_field(source: Any, *, shape=None, dtype=None, endian: str = "little", spacing=None,
             series: str | None = None) -> ScalarField:
    """A ``ScalarField`` from anything ``as_volume`` takes, or a ScalarField as it is."""
    if isinstance(source, ScalarField):
        if any(v is not None for v in (shape, dtype, spacing, series)):
            raise UsageError("shape, dtype, spacing and series describe a volume to load; a "
                             "prepared ScalarField has them already")
        return source
    return prepare_field(as_volume(source, shape=shape, dtype=dtype, endian=endian,
                                   spacing=spacing, series=series))
