"""Measures of a stipple drawing: tone, dot shape, spacing, spectrum, coherence and flicker.

Pictures are arrays of paper brightness (0 ink, 1 paper; uint8 0..255 is accepted too), the
region measured a boolean mask. These are what the tests assert and what docs/quality.md
tabulates, so every figure in the docs comes from one implementation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def brightness(picture) -> np.ndarray:
    """A picture as float paper brightness 0..1 (uint8 pictures are divided by 255)."""
    a = np.asarray(picture)
    if a.ndim == 3:
        a = a[..., 0]
    return a.astype(np.float64) / 255.0 if a.dtype == np.uint8 else a.astype(np.float64)


def ink(picture, threshold: float = 0.5) -> np.ndarray:
    """Where the picture is ink: brightness below ``threshold``."""
    return brightness(picture) < threshold


def ink_fraction(picture, mask=None) -> float:
    """The mean ink (1 - brightness) over ``mask`` (everything when None)."""
    b = brightness(picture)
    region = np.ones(b.shape, bool) if mask is None else np.asarray(mask, bool)
    return float(1.0 - b[region].mean())


def lowpass_tone_error(picture, target, mask, sigma: float = 1.5) -> float:
    """Mean absolute difference over ``mask`` between the picture and ``target`` (a picture or a
    constant brightness) after a Gaussian blur of ``sigma`` pixels: how well the dots give the
    tone when seen from a distance."""
    from scipy import ndimage

    b = ndimage.gaussian_filter(brightness(picture), sigma)
    t = target if np.isscalar(target) else ndimage.gaussian_filter(brightness(target), sigma)
    return float(np.abs(b - t)[np.asarray(mask, bool)].mean())


@dataclass(frozen=True)
class Dots:
    """Connected ink components (8-connected) lying wholly inside the mask."""

    areas: np.ndarray       # pixels
    centres: np.ndarray     # (n, 2) x, y of the centroid
    roundness: np.ndarray   # largest distance from the centroid over the equal-area radius
    ink_pixels: int         # all ink pixels inside the mask

    def single(self, dot_area: float, tolerance: float = 1.5) -> np.ndarray:
        """Which components are single dots: no larger than ``tolerance`` disc areas."""
        return self.areas <= tolerance * dot_area

    def single_ink_fraction(self, dot_area: float) -> float:
        """The share of the ink that lies in single dots."""
        if self.ink_pixels == 0:
            return 0.0
        return float(self.areas[self.single(dot_area)].sum() / self.ink_pixels)


def dot_components(picture, mask) -> Dots:
    """The dots of a picture: components of ink that do not touch the mask's edge.

    Roundness is (the largest distance from the centroid to a pixel centre of the component,
    plus half a pixel) over sqrt(area / pi): about 1.05 to 1.1 for a rasterised disc, more for
    squares, bars and merged dots.
    """
    from scipy import ndimage

    inked = ink(picture)
    region = np.asarray(mask, bool)
    labels, count = ndimage.label(inked, structure=np.ones((3, 3)))
    if count == 0:
        return Dots(np.zeros(0), np.zeros((0, 2)), np.zeros(0), 0)
    outside = np.unique(labels[inked & ~region])
    index = np.arange(1, count + 1)
    areas = ndimage.sum_labels(np.ones_like(labels), labels, index)
    cy, cx = np.asarray(ndimage.center_of_mass(inked, labels, index)).T
    ys, xs = np.nonzero(labels)
    which = labels[ys, xs] - 1
    distance = np.hypot(xs - cx[which], ys - cy[which])
    largest = np.zeros(count)
    np.maximum.at(largest, which, distance)
    keep = ~np.isin(index, outside)
    roundness = (largest + 0.5) / np.sqrt(areas / np.pi)
    return Dots(areas[keep], np.stack([cx, cy], 1)[keep], roundness[keep],
                int((inked & region).sum()))


def nearest_neighbour_cv(centres: np.ndarray) -> float:
    """The coefficient of variation of the distances from each point to its nearest neighbour:
    about 0.52 for random points, under 0.25 for good blue noise, 0 for a lattice."""
    from scipy.spatial import cKDTree

    centres = np.asarray(centres, dtype=np.float64)
    if len(centres) < 3:
        return float("nan")
    distance, _ = cKDTree(centres).query(centres, k=2)
    nearest = distance[:, 1]
    return float(nearest.std() / nearest.mean())


def radial_power_spectrum(picture, mask, bins: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies in cycles per pixel, power) of the ink pattern in the largest square inside
    ``mask``'s bounding box that the mask fills, mean removed, normalised so white noise of the
    same ink fraction has power 1 at every frequency."""
    b = brightness(picture)
    region = np.asarray(mask, bool)
    ys, xs = np.nonzero(region)
    side = min(ys.max() - ys.min(), xs.max() - xs.min())
    y0, x0 = (ys.min() + ys.max() - side) // 2, (xs.min() + xs.max() - side) // 2
    patch = 1.0 - b[y0:y0 + side, x0:x0 + side]
    patch_mask = region[y0:y0 + side, x0:x0 + side]
    values = patch[patch_mask]
    p = values.mean()
    centred = np.where(patch_mask, patch - p, 0.0) * np.hanning(side)[:, None] * np.hanning(side)
    power = np.abs(np.fft.fftshift(np.fft.fft2(centred))) ** 2
    window_energy = (np.hanning(side)[:, None] * np.hanning(side))[patch_mask] ** 2
    white = max(p * (1 - p), 1e-12) * window_energy.sum()
    fy, fx = np.meshgrid(np.fft.fftshift(np.fft.fftfreq(side)),
                         np.fft.fftshift(np.fft.fftfreq(side)), indexing="ij")
    radius = np.hypot(fx, fy)
    edges = np.linspace(0.0, 0.5, bins + 1)
    which = np.digitize(radius.ravel(), edges) - 1
    valid = (which >= 0) & (which < bins)
    sums = np.bincount(which[valid], weights=power.ravel()[valid], minlength=bins)
    counts = np.bincount(which[valid], minlength=bins)
    return 0.5 * (edges[:-1] + edges[1:]), sums / np.maximum(counts, 1) / white


def low_frequency_power(picture, mask, below: float) -> float:
    """The mean radial power at frequencies under ``below`` cycles per pixel, relative to white
    noise (1): blue noise puts little power there."""
    frequency, power = radial_power_spectrum(picture, mask)
    chosen = (frequency > 0.0) & (frequency < below)
    return float(power[chosen].mean())


def coherence(before, after, to_before) -> float:
    """The share of the ink pixels of ``after`` that land on ink of ``before`` when carried back
    by ``to_before``: a function from pixel centres (x, y arrays) of ``after`` to positions in
    ``before`` (NaN where the point was not visible before). Dots fixed to the surface give
    nearly 1; a dither fixed to the screen gives about the ink fraction."""
    a, b = ink(before), ink(after)
    ys, xs = np.nonzero(b)
    bx, by = to_before(xs + 0.5, ys + 0.5)
    valid = np.isfinite(bx) & np.isfinite(by)
    ix = np.floor(bx[valid]).astype(int)
    iy = np.floor(by[valid]).astype(int)
    inside = (ix >= 0) & (iy >= 0) & (ix < a.shape[1]) & (iy < a.shape[0])
    if not inside.any():
        return float("nan")
    return float(a[iy[inside], ix[inside]].mean())


def flicker(frames, sigma: float = 1.5, mask=None) -> float:
    """The mean per-pixel change of the low-passed picture between consecutive frames (over
    ``mask`` when given): what the eye sees as shimmer."""
    from scipy import ndimage

    blurred = [ndimage.gaussian_filter(brightness(f), sigma) for f in frames]
    region = None if mask is None else np.asarray(mask, bool)
    changes = []
    for a, b in zip(blurred, blurred[1:]):
        difference = np.abs(b - a)
        changes.append(difference[region].mean() if region is not None else difference.mean())
    return float(np.mean(changes)) if changes else 0.0
