"""Scalar mapping: the options' window, ranges and iso value resolved against one volume, and
what follows from them for the rays: which bricks they sample, and the box around what may be
drawn, which frames the view."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import UsageError, VolumeWarning
from .field import TEXEL_MAX, ScalarField
from .options import VolumeOptions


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


def drawn_bricks(field: ScalarField, mapping: ScalarMapping) -> np.ndarray:
    """Per brick [z, y, x]: whether it may hold something drawn (in iso also the bricks wholly
    inside the ranges, where rays stop): which texture bricks a bricked volume uploads."""
    return _touching(field.brick_min, field.brick_max, field, mapping)[0]


def drawn_extent(field: ScalarField, mapping: ScalarMapping) -> tuple[np.ndarray, np.ndarray]:
    """The texture-space box around what may be drawn (the whole volume when nothing is), and
    the object-space points (cell corners) whose bounding sphere frames the view.

    Measured on the field's framing grid (``field.framing``: at most 64 cells a side), so the
    default view fits the drawing nearly as tightly as a mesh's bounding sphere fits a mesh. Cells outside the box are wholly
    outside the ranges, one voxel of overlap included, so a ray never enters the box inside
    them and the box's faces never show as false cut surfaces."""
    dims = np.asarray(field.dims, dtype=np.float64)
    cell, lo, hi = field.framing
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
