"""Measures of a stipple drawing: tone, dot shape, spacing and spectrum; and in motion,
coherence and flicker. The tests assert them and docs/quality.md tabulates them, so every figure
in the docs comes from one implementation.

Pictures are arrays of paper brightness (0 ink, 1 paper; uint8 0..255 is accepted too), the
region measured a boolean mask.

``coherence`` reprojects every ink pixel of one frame into the next with the renderer's own depth
buffer and matrices: the pixel's depth gives its point on the object, the next frame's camera
says where that point lands. Dots fixed to the object (solid-texture stippling) land on ink;
a screen-space dither of the same shading (error diffusion, ordered dither) redraws its pattern
every frame and lands on ink about as often as chance. Only points visible in both frames
count: those that turn out of view, leave the picture or are hidden in the second frame (when
its depth is given) are left out.

``flicker`` is the mean absolute change between consecutive frames after a Gaussian blur (the
picture as seen from a distance), with no motion compensation: what the eye sees as shimmer.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Sequence

import numpy as np

INK_BELOW = 128           # grey levels below this are ink
VISIBLE_TOLERANCE = 0.01  # relative difference of view distance within which a point is seen


# -- dot quality ------------------------------------------------------------------------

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


# -- in motion ---------------------------------------------------------------------------

def _matrices(framing: Any) -> tuple[np.ndarray, np.ndarray]:
    return (np.asarray(framing.model_view, dtype=np.float64).reshape(4, 4),
            np.asarray(framing.projection, dtype=np.float64).reshape(4, 4))


def framing_from_record(record: dict[str, Any]) -> SimpleNamespace:
    """The matrices of one frame as ``frames.json`` (``stipple animate`` to a folder) keeps
    them, in the shape ``coherence`` takes (``model_view``, ``projection``)."""
    return SimpleNamespace(model_view=np.asarray(record["model_view"]).reshape(4, 4),
                           projection=np.asarray(record["projection_matrix"]).reshape(4, 4))


def _pixel_ndc(xs: np.ndarray, ys: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Pixel centres (column, row with row 0 at the top) to normalised device x, y."""
    width, height = size
    return np.stack([(xs + 0.5) / width * 2.0 - 1.0, 1.0 - (ys + 0.5) / height * 2.0], axis=1)


def _view_distance(projection: np.ndarray, ndc: np.ndarray) -> np.ndarray:
    """-z in camera space of points given in NDC (x, y, z)."""
    homogeneous = np.hstack([ndc, np.ones((len(ndc), 1))]) @ np.linalg.inv(projection).T
    return -homogeneous[:, 2] / homogeneous[:, 3]


def reproject(depth_a: np.ndarray, framing_a: Any, framing_b: Any,
              mask: np.ndarray | None = None):
    """Where the pixels of frame A (those in ``mask``, default every pixel on the object) land
    in frame B: (rows and columns in A, x and y in B in pixel units, B's view distance)."""
    height, width = depth_a.shape
    on_object = depth_a < 1.0
    mask = on_object if mask is None else (mask & on_object)
    ys, xs = np.nonzero(mask)
    ndc = np.column_stack([_pixel_ndc(xs, ys, (width, height)),
                           depth_a[ys, xs].astype(np.float64) * 2.0 - 1.0])
    model_view_a, projection_a = _matrices(framing_a)
    model_view_b, projection_b = _matrices(framing_b)
    to_object = np.linalg.inv(projection_a @ model_view_a)
    points = np.hstack([ndc, np.ones((len(ndc), 1))]) @ to_object.T
    points /= points[:, 3:4]
    eye_b = points @ model_view_b.T
    clip_b = eye_b @ projection_b.T
    ndc_b = clip_b[:, :2] / clip_b[:, 3:4]
    x_b = (ndc_b[:, 0] + 1.0) * 0.5 * width
    y_b = (1.0 - ndc_b[:, 1]) * 0.5 * height
    return ys, xs, x_b, y_b, -eye_b[:, 2]


def _landings(frame_a, frame_b, depth_a, framing_a, framing_b, depth_b):
    """B's grey picture and the B pixels (rows, columns) where A's ink pixels land, those
    hidden or out of the picture in B left out."""
    grey_a = _grey(frame_a)
    grey_b = _grey(frame_b)
    depth_a = np.asarray(depth_a)
    if grey_a.shape != depth_a.shape or grey_b.shape != grey_a.shape:
        raise ValueError(f"frames {grey_a.shape}, {grey_b.shape} and depth {depth_a.shape} "
                         "differ in size")
    height, width = grey_a.shape
    _ys, _xs, x_b, y_b, distance_b = reproject(depth_a, framing_a, framing_b,
                                               mask=grey_a < INK_BELOW)
    column, row = np.floor(x_b).astype(np.int64), np.floor(y_b).astype(np.int64)
    inside = (column >= 0) & (column < width) & (row >= 0) & (row < height) & (distance_b > 0)
    column, row, distance_b = column[inside], row[inside], distance_b[inside]
    if depth_b is not None:
        depth_b = np.asarray(depth_b)
        seen = depth_b[row, column]
        _model_view_b, projection_b = _matrices(framing_b)
        ndc = np.column_stack([_pixel_ndc(column, row, (width, height)),
                               seen.astype(np.float64) * 2.0 - 1.0])
        surface = _view_distance(projection_b, ndc)
        visible = (seen < 1.0) & (np.abs(surface - distance_b) <= VISIBLE_TOLERANCE
                                  * distance_b)
        column, row = column[visible], row[visible]
    return grey_b, row, column


def coherence(frame_a: np.ndarray, frame_b: np.ndarray, depth_a: np.ndarray, framing_a: Any,
              framing_b: Any, *, depth_b: np.ndarray | None = None) -> float:
    """The fraction of frame A's ink pixels that land on ink in frame B, moved as the object
    moved between them.

    ``frame_a``, ``frame_b``: grey pictures (H×W uint8, 0 ink; a StippleImage works);
    ``depth_a``: A's window depth (``Renderer.read_depth``, 1 on paper); ``framing_a``,
    ``framing_b``: the two views' matrices (``Renderer.framing``, or ``framing_from_record``);
    ``depth_b``: B's depth, to leave out points hidden in B. Returns NaN when no ink pixel of A
    is visible in B.
    """
    grey_b, row, column = _landings(frame_a, frame_b, depth_a, framing_a, framing_b, depth_b)
    if len(row) == 0:
        return float("nan")
    return float((grey_b[row, column] < INK_BELOW).mean())


def chance_coherence(frame_a: np.ndarray, frame_b: np.ndarray, depth_a: np.ndarray,
                     framing_a: Any, framing_b: Any, *, depth_b: np.ndarray | None = None,
                     sigma: float = 3.0) -> float:
    """What ``coherence`` would be if B's dots were drawn afresh with the same tone: B's local
    ink density (ink blurred by a Gaussian of ``sigma`` pixels) where A's ink lands. Dark
    regions stay dark, so this lies above the plain ink fraction; a pattern that does not
    follow the object scores about this much."""
    from scipy import ndimage

    grey_b, row, column = _landings(frame_a, frame_b, depth_a, framing_a, framing_b, depth_b)
    if len(row) == 0:
        return float("nan")
    density = ndimage.gaussian_filter((grey_b < INK_BELOW).astype(np.float64), sigma)
    return float(density[row, column].mean())


def flicker(frames: Sequence[np.ndarray], sigma: float = 1.5, *,
            depths: Sequence[np.ndarray] | None = None,
            framings: Sequence[Any] | None = None, margin: int = 4) -> float:
    """The mean per-pixel change (0..1 of full scale) of the frames blurred by a Gaussian of
    ``sigma`` pixels, between consecutive frames; 0 for fewer than two frames.

    With ``depths`` and ``framings`` (each frame's window depth and matrices, as ``coherence``
    takes them) the change follows the object: each pixel of the object in frame A, ``margin``
    pixels or more inside its outline, is compared with the blurred frame B where that point of
    the surface lands. Dots that move with the object then count nothing and only dots that
    appear, vanish or change count; without them, a pattern that merely moves across the
    pixels counts as flicker too.
    """
    from scipy import ndimage

    blurred = [ndimage.gaussian_filter(_grey(frame).astype(np.float64) / 255.0, sigma)
               for frame in frames]
    if len(blurred) < 2:
        return 0.0
    if depths is None or framings is None:
        return float(np.mean([np.abs(b - a).mean() for a, b in zip(blurred, blurred[1:])]))
    changes = []
    for index in range(len(blurred) - 1):
        depth_a, depth_b = np.asarray(depths[index]), np.asarray(depths[index + 1])
        inside = ndimage.binary_erosion(depth_a < 1.0, iterations=margin)
        ys, xs, x_b, y_b, _distance = reproject(depth_a, framings[index],
                                                framings[index + 1], mask=inside)
        height, width = depth_b.shape
        inside_b = ndimage.binary_erosion(depth_b < 1.0, iterations=margin)
        column = np.floor(x_b).astype(np.int64)
        row = np.floor(y_b).astype(np.int64)
        kept = (column >= 0) & (column < width) & (row >= 0) & (row < height)
        kept[kept] = inside_b[row[kept], column[kept]]
        if not kept.any():
            continue
        # B's blurred picture at the landing point, bilinear (pixel centres at +0.5)
        landed = ndimage.map_coordinates(blurred[index + 1],
                                         [y_b[kept] - 0.5, x_b[kept] - 0.5], order=1)
        changes.append(float(np.abs(landed - blurred[index][ys[kept], xs[kept]]).mean()))
    return float(np.mean(changes)) if changes else 0.0


def _rounded_mean(values: Sequence[float]) -> float | None:
    finite = [v for v in values if np.isfinite(v)]
    return round(float(np.mean(finite)), 4) if finite else None


def _grey(frame: Any) -> np.ndarray:
    pixels = np.asarray(frame)
    return pixels[..., 0] if pixels.ndim == 3 else pixels


def folder_metrics(folder) -> dict[str, Any]:
    """Coherence of every consecutive pair and the flicker of a frame folder written by
    ``stipple animate ... --depth``, as ``stipple metrics coherence`` prints them."""
    import json
    from pathlib import Path

    from PIL import Image

    from .errors import InputError

    folder = Path(folder)
    sidecar_path = folder / "frames.json"
    try:
        sidecar = json.loads(sidecar_path.read_text())
        records = sidecar["frames"]
    except FileNotFoundError:
        raise InputError(f"{folder}: no frames.json: give a folder written by stipple "
                         "animate") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{sidecar_path}: malformed ({exc})") from None
    if not sidecar.get("depth"):
        raise InputError(f"{folder}: no depth maps: write the frames with stipple animate "
                         "--depth")

    def load(path: Path) -> np.ndarray:
        try:
            with Image.open(path) as image:
                return np.asarray(image)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read {path}: {exc}") from None

    frames = [_grey(load(folder / r["file"])) for r in records]
    depths = [load(folder / sidecar["depth"] / r["file"]).astype(np.float64) / 65535.0
              for r in records]
    framings = [framing_from_record(r) for r in records]
    pairs = [coherence(frames[i], frames[i + 1], depths[i], framings[i], framings[i + 1],
                       depth_b=depths[i + 1]) for i in range(len(frames) - 1)]
    chance = [chance_coherence(frames[i], frames[i + 1], depths[i], framings[i],
                               framings[i + 1], depth_b=depths[i + 1])
              for i in range(len(frames) - 1)]
    finite = [p for p in pairs if np.isfinite(p)]
    return {
        "frames": len(frames),
        "coherence": {"mean": _rounded_mean(pairs),
                      "min": round(float(np.min(finite)), 4) if finite else None,
                      "pairs": [round(p, 4) if np.isfinite(p) else None for p in pairs],
                      "chance_mean": _rounded_mean(chance)},
        "flicker": round(flicker(frames), 5),
        "flicker_sigma": 1.5,
        "ink_fraction": round(float(np.mean([(f < INK_BELOW)[d < 1.0].mean()
                                             if (d < 1.0).any() else 0.0
                                             for f, d in zip(frames, depths)])), 4),
    }
