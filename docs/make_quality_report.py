"""Render, measure and write docs/quality.md: the dot quality of the stipple modes beside the
screen-space halftones of the same shading.

    make quality            (or: python docs/make_quality_report.py)
    python docs/make_quality_report.py --replot   (the text and plots again from quality.json)

Every figure in the report comes from stipple.metrics on renders made here: small spheres and
flat quads at constant shade (ambient = shade, no diffuse term), the bunny across a zoom
range, an orthographic sphere turned by one degree, a sphere zoomed out over an octave, and
the bunny at 600 dpi for the print crops. The measurements go to docs/quality.json, the plots
and crops to docs/images/quality/, and the report's text is written from the numbers, so a
rerun after any change to the dots gives a report that is true of that change. Same code,
same driver: same files, byte for byte.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

DOCS = Path(__file__).resolve().parent
IMAGES = DOCS / "images" / "quality"
REPORT = DOCS / "quality.md"
MEASURES = DOCS / "quality.json"
COMMAND = "make quality"

# -- what is measured, and on what ----------------------------------------------------------

SHADES = tuple(round(0.1 * k, 1) for k in range(1, 10))  # the tone curve, I = 0.1 .. 0.9
SMALL_DOT = 4.0    # px: spacing, spectrum, tone, zoom and motion
LARGE_DOT = 12.0   # px: dot shape
LIGHT = 0.8        # the shade of the spacing and shape measures: 20% ink
MOTION_SHADE = 0.7
TONE_SIGMA = 1.5   # px, the Gaussian of the low-passed tone error and of flicker
ZOOMS = (1.0, 0.5, 0.25, 0.125)
CLOSE_UPS = (3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 24.0)  # orthographic zooms past
# the point set's finest cells: three octaves, at several phases of the blend of copies in each
TURN = 1.0         # degrees of azimuth between the two frames of the coherence measure
TURN_VIEW = (20.0, 10.0)
FLICKER_ZOOMS = tuple(0.9 * 2.0 ** (-k / 12) for k in range(13))  # an octave in 12 steps
SIZES = {  # render sizes (square, px) and the margin kept off each object's outline
    "tone": (320, 6), "tone_large": (480, 16), "spacing": (400, 8), "shape": (480, 14),
    "spectrum": (400, 8), "zoom": (800, 6), "close_up": (400, 8), "turn": (320, 4),
    "flicker": (320, 4),
}
PRINT_DPI = 600
PRINT_DOT = "0.3mm"
PRINT_SIZE = (1200, 900)   # 2 x 1.5 inches at 600 dpi
CROP = 256                 # px, shown at 1:1
CROP_AT = (0.62, 0.5)      # the crop's centre in the bunny's bounding box: its back and flank
# The targets for the default drawing (issue 7, "What it must show").
TARGETS = {
    "roundness": ("median roundness, 12 px dots", "<=", 1.10),
    "area_cv": ("dot area CV, 12 px dots", "<=", 0.20),
    "area_error": ("median dot area off the disc's, 12 px dots", "<=", 0.20),
    "single_ink": ("share of ink in single dots, 4 px dots at 20% ink", ">=", 0.90),
    "nn_cv": ("nearest-neighbour distance CV, 4 px dots at 20% ink", "<=", 0.30),
    "tone_error": ("largest ink error over I = 0.1..0.9 (4 and 12 px)", "<=", 0.02),
    "lowpass_vs_white": ("low-passed tone error over round + white's", "<=", 0.70),
    "zoom_area": ("median dot area, largest over smallest across zoom 1..0.125", "<=", 1.15),
    "zoom_ink": ("ink fraction range across zoom 1..0.125", "<=", 0.03),
    "close_up_error": ("largest ink error in close-ups, zoom 3..24 (4 px)", "<=", 0.02),
    "coherence": ("coherence under a 1 degree turn", ">=", 0.85),
    "flicker_vs_paper": ("flicker over the zoom sequence over the paper's (plain change)",
                         "<=", 0.50),
}


@dataclass(frozen=True)
class Method:
    """One way to draw the shading: a stipple style (preset and overrides), or a screen-space
    halftone of the plain shade image."""

    key: str
    name: str      # in sentences
    flags: str
    preset: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    halftone: str | None = None   # "bayer" or "floyd_steinberg"
    note: str = ""                # in tables and legends, after the name

    @property
    def label(self) -> str:
        """The name in tables and legends."""
        return f"{self.name} ({self.note})" if self.note else self.name

    @property
    def stippled(self) -> bool:
        return self.halftone is None

    def style_overrides(self) -> dict[str, Any]:
        return dict(tone="plain") if self.halftone else dict(self.overrides)


METHODS = (
    Method("round-blue", "round + blue", "--dots round --noise blue",
           overrides=dict(dots="round", noise="blue"), note="default"),
    Method("round-white", "round + white", "--dots round --noise white",
           overrides=dict(dots="round", noise="white")),
    Method("texel-blue", "texel + blue", "--dots texel --noise blue",
           overrides=dict(dots="texel", noise="blue")),
    Method("paper", "texel + white", "--style paper", preset="paper", note="paper"),
    Method("bayer", "Bayer 8×8", "--tone plain, then halftone.bayer()", halftone="bayer"),
    Method("floyd-steinberg", "Floyd–Steinberg", "--tone plain, then "
           "halftone.floyd_steinberg()", halftone="floyd_steinberg"),
)
REFERENCE = "round-blue"


# -- meshes ------------------------------------------------------------------------------

def sphere_mesh():
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=5)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces)


def quad_mesh():
    """A unit square facing the default camera."""
    vertices = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]])
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])


# -- drawing -----------------------------------------------------------------------------

def dither(method: Method, shade: np.ndarray) -> np.ndarray:
    """The method's halftone of a shade picture (uint8 or 0..1), uint8 0 ink."""
    from stipple import halftone

    values = shade.astype(np.float64) / 255.0 if shade.dtype == np.uint8 else shade
    return getattr(halftone, method.halftone)(values)


def constant(shade: float) -> dict[str, Any]:
    return dict(ambient=shade, diffuse=0.0)


def picture(method: Method, mesh, size: int, dot_size: float, shade: float,
            **camera) -> tuple[np.ndarray, np.ndarray]:
    """(paper brightness 0..1, the object's mask) of a transparent render at constant shade;
    a halftone dithers the plain shade and leaves paper outside the object."""
    import stipple

    pixels = np.asarray(stipple.render(mesh, method.preset, size=(size, size),
                                       transparent=True, dot_size=dot_size,
                                       **constant(shade), **method.style_overrides(),
                                       **camera))
    grey, mask = pixels[..., 0], pixels[..., 1] > 0
    if method.halftone:
        grey = np.where(mask, dither(method, grey), 255).astype(np.uint8)
    return grey.astype(np.float64) / 255.0, mask


def frames(method: Method, mesh, cameras, dot_size: float, shade: float):
    """(pictures, depths, framings) of one renderer moved through ``cameras``."""
    from stipple.io.mesh import load_mesh
    from stipple.render import MeshScene, resolve

    style, first = resolve(method.preset, cameras[0], dot_size=dot_size, **constant(shade),
                           **method.style_overrides())
    pictures, depths, framings = [], [], []
    with MeshScene(load_mesh(mesh)).renderer(style, first) as renderer:
        for camera in cameras:
            renderer.set_camera(camera)
            renderer.draw()
            grey = np.asarray(renderer.read())
            depth = renderer.read_depth()
            if method.halftone:
                grey = np.where(depth < 1.0, dither(method, grey), 255).astype(np.uint8)
            pictures.append(np.array(grey))
            depths.append(depth)
            framings.append(renderer.framing)
    return pictures, depths, framings


def interior(mask: np.ndarray, margin: int) -> np.ndarray:
    from scipy import ndimage
    return ndimage.binary_erosion(mask, iterations=margin)


def disc_area(diameter: float) -> float:
    return math.pi * diameter * diameter / 4.0


def dot_area(method: Method, dot_size: float) -> float:
    """The area a single dot of the method has: the disc ``--dot-size`` names, or one pixel
    for the halftones, whose dots are pixels."""
    return disc_area(dot_size) if method.stippled else 1.0


def finite(value: float) -> float | None:
    return None if value is None or not np.isfinite(value) else float(value)


# -- measuring ---------------------------------------------------------------------------

def measure_tone(method: Method, sphere) -> dict[str, Any]:
    """Ink fraction against 1 - I on the sphere, at both dot sizes; the low-passed tone error
    at the small size."""
    from stipple import metrics

    curves, lowpass = {}, []
    for name, dot_size, key in (("small", SMALL_DOT, "tone"), ("large", LARGE_DOT,
                                                                "tone_large")):
        size, margin = SIZES[key]
        inks = []
        for shade in SHADES:
            brightness, mask = picture(method, sphere, size, dot_size, shade)
            region = interior(mask, margin)
            inks.append(metrics.ink_fraction(brightness, region))
            if name == "small":
                lowpass.append(metrics.lowpass_tone_error(brightness, shade, region,
                                                          sigma=TONE_SIGMA))
        curves[name] = inks
    errors = [abs(ink - (1.0 - shade)) for curve in curves.values()
              for ink, shade in zip(curve, SHADES)]
    return {"ink": curves, "tone_error": max(errors),
            "tone_error_small": max(abs(i - (1 - s)) for i, s in zip(curves["small"], SHADES)),
            "tone_error_large": max(abs(i - (1 - s)) for i, s in zip(curves["large"], SHADES)),
            "lowpass": float(np.mean(lowpass))}


def measure_spacing(method: Method, sphere) -> dict[str, Any]:
    """Single dots and nearest-neighbour spacing of small dots at 20% ink on the sphere."""
    from stipple import metrics

    size, margin = SIZES["spacing"]
    brightness, mask = picture(method, sphere, size, SMALL_DOT, LIGHT)
    dots = metrics.dot_components(brightness, interior(mask, margin))
    area = dot_area(method, SMALL_DOT)
    single = dots.single(area)
    return {"single_ink": dots.single_ink_fraction(area),
            "nn_cv": finite(metrics.nearest_neighbour_cv(dots.centres[single])),
            "dots": int(single.sum())}


def measure_shape(method: Method, sphere) -> dict[str, Any]:
    """Roundness and area of large single dots on the sphere (stipple methods only: the
    halftones' dots are pixels)."""
    from stipple import metrics

    if not method.stippled:
        return {"roundness": None, "area_cv": None, "area_error": None, "dots": 0}
    size, margin = SIZES["shape"]
    brightness, mask = picture(method, sphere, size, LARGE_DOT, LIGHT)
    dots = metrics.dot_components(brightness, interior(mask, margin))
    single = dots.single(disc_area(LARGE_DOT))
    if single.sum() < 3:
        return {"roundness": None, "area_cv": None, "area_error": None,
                "dots": int(single.sum())}
    areas = dots.areas[single]
    return {"roundness": float(np.median(dots.roundness[single])),
            "area_cv": float(areas.std() / areas.mean()),
            "area_error": float(abs(np.median(areas) / disc_area(LARGE_DOT) - 1.0)),
            "dots": int(single.sum())}


def low_band(shade: float) -> float:
    """The upper end (cycles per pixel) of the low-frequency band: half the frequency of a
    square lattice of small dots with the ink 1 - shade."""
    return 0.5 * math.sqrt((1.0 - shade) / disc_area(SMALL_DOT))


def measure_spectrum(method: Method, quad) -> dict[str, Any]:
    """The radial power spectrum of small dots at 20% ink on a flat quad filling the view."""
    from stipple import metrics

    size, margin = SIZES["spectrum"]
    brightness, mask = picture(method, quad, size, SMALL_DOT, LIGHT, zoom=1.4)
    region = interior(mask, margin)
    frequency, power = metrics.radial_power_spectrum(brightness, region)
    return {"frequency": frequency.tolist(), "power": power.tolist(),
            "low_power": metrics.low_frequency_power(brightness, region, below=low_band(LIGHT))}


def measure_zoom(method: Method, bunny) -> dict[str, Any]:
    """Median dot area and ink fraction of small dots at 20% ink on the bunny across zooms.
    The median runs over every component inside the object, so it needs no guess of the
    size a dot should have at each zoom."""
    from stipple import metrics

    size, margin = SIZES["zoom"]
    areas, inks = [], []
    for zoom in ZOOMS:
        brightness, mask = picture(method, bunny, size, SMALL_DOT, LIGHT, zoom=zoom)
        region = interior(mask, margin)
        dots = metrics.dot_components(brightness, region)
        areas.append(float(np.median(dots.areas)) if len(dots.areas) else None)
        inks.append(metrics.ink_fraction(brightness, region))
    known = [a for a in areas if a]
    return {"area": areas, "ink": inks,
            "area_ratio": max(known) / min(known) if known else None,
            "ink_range": max(inks) - min(inks)}


def measure_close_up(method: Method, sphere) -> dict[str, Any]:
    """The ink of small dots at each of the nine shades on the orthographic sphere magnified
    CLOSE_UPS times, past the finest cells of the point set; and the largest error."""
    from stipple import metrics

    size, margin = SIZES["close_up"]
    inks = []
    for zoom in CLOSE_UPS:
        row = []
        for shade in SHADES:
            brightness, mask = picture(method, sphere, size, SMALL_DOT, shade, zoom=zoom,
                                       projection="ortho")
            row.append(metrics.ink_fraction(brightness, interior(mask, margin)))
        inks.append(row)
    errors = np.array(inks) - (1.0 - np.array(SHADES))
    return {"ink": inks, "tone_error": float(np.abs(errors).max())}


def measure_turn(method: Method, sphere) -> dict[str, Any]:
    """Coherence of an orthographic sphere turned by TURN degrees, and its chance level."""
    from stipple import metrics
    from stipple.camera import Camera

    size, _margin = SIZES["turn"]
    base = Camera(size=(size, size), projection="ortho", zoom=0.9)
    cameras = [base.replace(view=TURN_VIEW),
               base.replace(view=(TURN_VIEW[0] + TURN, TURN_VIEW[1]))]
    (a, b), (depth_a, depth_b), (framing_a, framing_b) = frames(method, sphere, cameras,
                                                                SMALL_DOT, MOTION_SHADE)
    return {"coherence": finite(metrics.coherence(a, b, depth_a, framing_a, framing_b,
                                                  depth_b=depth_b)),
            "chance": finite(metrics.chance_coherence(a, b, depth_a, framing_a, framing_b,
                                                      depth_b=depth_b))}


def measure_flicker(method: Method, sphere) -> dict[str, Any]:
    """Flicker of the sphere zoomed out over an octave: the plain per-pixel change, and the
    change that follows the object's motion."""
    from stipple import metrics
    from stipple.camera import Camera

    size, margin = SIZES["flicker"]
    cameras = [Camera(size=(size, size), zoom=zoom) for zoom in FLICKER_ZOOMS]
    pictures, depths, framings = frames(method, sphere, cameras, SMALL_DOT, MOTION_SHADE)
    return {"plain": metrics.flicker(pictures, TONE_SIGMA),
            "following": metrics.flicker(pictures, TONE_SIGMA, depths=depths,
                                         framings=framings, margin=margin)}


def print_picture(method: Method, bunny) -> np.ndarray:
    """The bunny with its default lighting at 600 dpi and 0.3 mm dots (uint8, 0 ink)."""
    import stipple

    pixels = np.asarray(stipple.render(bunny, method.preset, size=PRINT_SIZE, dpi=PRINT_DPI,
                                       dot_size=PRINT_DOT, **method.style_overrides()))
    if method.halftone:
        pixels = np.where(pixels < 255, dither(method, pixels), 255).astype(np.uint8)
    return pixels


def crop_box(reference: np.ndarray) -> tuple[int, int]:
    """The top-left corner of the crop: on the bunny's body, where the shading runs from light
    to dark (a fixed place in its bounding box, so every method shows the same pixels)."""
    ys, xs = np.nonzero(reference < 255)
    x = int(xs.min() + CROP_AT[0] * (xs.max() - xs.min())) - CROP // 2
    y = int(ys.min() + CROP_AT[1] * (ys.max() - ys.min())) - CROP // 2
    height, width = reference.shape
    return min(max(y, 0), height - CROP), min(max(x, 0), width - CROP)


def driver() -> dict[str, Any]:
    from stipple.gpu.context import get_context

    info = get_context().info
    return {"renderer": info.get("GL_RENDERER", "unknown"),
            "version": info.get("GL_VERSION", "unknown"),
            "cores": os.cpu_count(),
            "lp_num_threads": os.environ.get("LP_NUM_THREADS")}


# -- what ideal patterns score ---------------------------------------------------------------
# Two of the targets are set against measures that depend on the dots' size and motion as much
# as on how well they are placed. What patterns drawn in numpy with ideal placement score there
# (no renderer: discs of SMALL_DOT drawn by their pixel centres, as the fill pass draws them)
# says what any drawing of such dots can reach.

def disc_ink(centres: np.ndarray, diameter: float, size: int) -> np.ndarray:
    """(size, size) bool: the pixels whose centres lie within ``diameter / 2`` of a centre."""
    ink = np.zeros((size, size), bool)
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    radius = diameter / 2.0
    base = np.floor(centres).astype(np.int64)
    reach = int(np.ceil(radius)) + 1
    for dy in range(-reach, reach + 1):  # every pixel of a disc's box, for all discs at once
        for dx in range(-reach, reach + 1):
            x, y = base[:, 0] + dx, base[:, 1] + dy
            near = ((x + 0.5 - centres[:, 0]) ** 2 + (y + 0.5 - centres[:, 1]) ** 2
                    < radius * radius) & (x >= 0) & (x < size) & (y >= 0) & (y < size)
            ink[y[near], x[near]] = True
    return ink


def paper(ink: np.ndarray) -> np.ndarray:
    """An ink mask as a uint8 picture (0 ink, 255 paper), as stipple.metrics takes pictures."""
    return np.where(ink, 0, 255).astype(np.uint8)


def ideal_lowpass(size: int = 400, margin: int = 20, draws: int = 3) -> dict[str, Any]:
    """The low-passed tone error of SMALL_DOT discs on a hexagonal lattice (the most even
    placement there is) and at random (Poisson) points, each spaced for ink 1 - I, over the
    nine shades (the mean of ``draws`` lattices turned and shifted at random, each spaced for
    the ink on its own, and of as many random patterns); and their ratio."""
    from stipple import metrics

    rng = np.random.default_rng(7)
    inside = (slice(margin, -margin), slice(margin, -margin))

    def lattice(spacing: float, angle: float, shift: np.ndarray) -> np.ndarray:
        rows = np.arange(-2, size / (spacing * 0.866) + 3)
        points = np.array([(k * spacing + (j % 2) * spacing / 2, j * spacing * 0.866)
                           for j in rows for k in np.arange(-2, size / spacing + 3)])
        turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        return (points - size / 2) @ turn.T + size / 2 + shift * spacing

    def poisson(density: float, seed: int) -> np.ndarray:
        draw = np.random.default_rng(seed)
        return draw.uniform(0, size, (draw.poisson(density * size * size), 2))

    def solve(make, lo: float, hi: float, ink: float, denser_up: bool) -> float:
        for _ in range(24):  # bisection on the spacing or the density, for the ink
            mid = 0.5 * (lo + hi)
            more = disc_ink(make(mid), SMALL_DOT, size)[inside].mean() < ink
            lo, hi = (mid, hi) if more == denser_up else (lo, mid)
        return 0.5 * (lo + hi)

    region = np.zeros((size, size), bool)
    region[inside] = True

    def error(points: np.ndarray, shade: float) -> float:
        return metrics.lowpass_tone_error(paper(disc_ink(points, SMALL_DOT, size)), shade,
                                          region, sigma=TONE_SIGMA)

    errors = {"lattice": [], "poisson": []}
    for shade in SHADES:
        on_lattice, at_random = [], []
        for _ in range(draws):
            angle, shift, seed = rng.uniform(0, np.pi), rng.uniform(0, 1, 2), int(rng.integers(1 << 30))
            make = lambda s: lattice(s, angle, shift)  # noqa: E731
            on_lattice.append(error(make(solve(make, 1.0, 40.0, 1.0 - shade, False)), shade))
            make = lambda d: poisson(d, seed)  # noqa: E731
            at_random.append(error(make(solve(make, 0.0, 1.0, 1.0 - shade, True)), shade))
        errors["lattice"].append(float(np.mean(on_lattice)))
        errors["poisson"].append(float(np.mean(at_random)))
    return {**errors, "ratio": float(np.mean(errors["lattice"]) / np.mean(errors["poisson"]))}


def ideal_flicker(size: int = SIZES["flicker"][0], count: int = 6000) -> dict[str, Any]:
    """Plain flicker over the FLICKER_ZOOMS of a flat disc as large as the flicker measure's
    sphere, at ink 1 - MOTION_SHADE: SMALL_DOT discs fixed to it, at progressively ranked
    points (farthest-point order: every prefix is evenly spaced), a prefix of them in each frame
    so that the ink stays (dots of one size, fixed to the object, none moving but with it); and
    the first frame's dots scaled with the disc, as the paper's dots are."""
    from stipple import metrics

    rng = np.random.default_rng(3)
    candidates = rng.uniform(-1, 1, (count * 2, 2))
    candidates = candidates[(candidates ** 2).sum(axis=1) < 1][:count]
    order, nearest = [0], ((candidates - candidates[0]) ** 2).sum(axis=1)
    for _ in range(count - 1):
        index = int(np.argmax(nearest))
        order.append(index)
        nearest = np.minimum(nearest, ((candidates - candidates[index]) ** 2).sum(axis=1))
    points = candidates[order]
    centre = size / 2.0
    radii = [0.9 * 150.0 * zoom / FLICKER_ZOOMS[0] for zoom in FLICKER_ZOOMS]
    yy, xx = np.mgrid[0:size, 0:size] + 0.5
    disc = ((xx - centre) ** 2 + (yy - centre) ** 2) < (radii[0] - SMALL_DOT) ** 2
    lo, hi = 10, count
    while hi - lo > 1:  # the first frame's dots for the ink
        middle = (lo + hi) // 2
        ink = disc_ink(centre + points[:middle] * radii[0], SMALL_DOT, size)[disc].mean()
        lo, hi = (middle, hi) if ink < 1.0 - MOTION_SHADE else (lo, middle)

    def flicker(inks) -> float:
        return metrics.flicker([paper(ink) for ink in inks], TONE_SIGMA)

    one_size = flicker([disc_ink(centre + points[:int(round(hi * (r / radii[0]) ** 2))] * r,
                                 SMALL_DOT, size) for r in radii])
    scaled = flicker([disc_ink(centre + points[:hi] * r, SMALL_DOT * r / radii[0], size)
                      for r in radii])
    return {"one_size": one_size, "scaled": scaled, "ratio": one_size / scaled}


def measure_all() -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    from stipple.io.mesh import bunny

    sphere, quad, rabbit = sphere_mesh(), quad_mesh(), bunny()
    results: dict[str, Any] = {"driver": driver(), "methods": {}}
    prints = {}
    for method in METHODS:
        print(f"measuring {method.label}", flush=True)
        results["methods"][method.key] = {
            "tone": measure_tone(method, sphere),
            "spacing": measure_spacing(method, sphere),
            "shape": measure_shape(method, sphere),
            "spectrum": measure_spectrum(method, quad),
            "zoom": measure_zoom(method, rabbit),
            "close_up": measure_close_up(method, sphere),
            "turn": measure_turn(method, sphere),
            "flicker": measure_flicker(method, sphere),
        }
        prints[method.key] = print_picture(method, rabbit)
    print("measuring ideal patterns", flush=True)
    results["ideal"] = {"lowpass": ideal_lowpass(), "flicker": ideal_flicker()}
    return results, prints


def rounded(value: Any, digits: int = 5) -> Any:
    """Floats rounded for the JSON file, so it reads well and diffs small."""
    if isinstance(value, float):
        return round(value, digits) if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: rounded(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [rounded(v, digits) for v in value]
    return value


# -- plots and crops ---------------------------------------------------------------------

SPECTRUM_FLOOR = 1e-4  # the spectra's plots start here: a lattice has no power between peaks
COLOURS = {"round-blue": "#1f4e9c", "round-white": "#6fa8dc", "texel-blue": "#b45f06",
           "paper": "#e69138", "bayer": "#6aa84f", "floyd-steinberg": "#a64d79"}
LINES = {"round-blue": "-", "round-white": "--", "texel-blue": "-", "paper": "--",
         "bayer": ":", "floyd-steinberg": "-."}


def save_figure(figure, name: str) -> str:
    path = IMAGES / name
    # no Software or date in the file: the same figure gives the same bytes
    figure.savefig(path, dpi=100, metadata={"Software": None})
    import matplotlib.pyplot as plt
    plt.close(figure)
    return path.relative_to(DOCS).as_posix()


def plot_tone(results) -> str:
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True, layout="constrained")
    target = 1.0 - np.array(SHADES)
    for axis, (name, size) in zip(axes, (("small", SMALL_DOT), ("large", LARGE_DOT))):
        axis.axhspan(-0.02, 0.02, color="0.9", label="±0.02")
        axis.axhline(0.0, color="0.6", lw=0.8)
        for method in METHODS:
            ink = np.array(results["methods"][method.key]["tone"]["ink"][name])
            axis.plot(SHADES, ink - target, LINES[method.key], marker="o", ms=3,
                      color=COLOURS[method.key], label=method.label)
        axis.set_title(f"{size:g} px dots" + ("" if name == "small" else
                                                " (halftones: per pixel)"))
        axis.set_xlabel("shade I")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("ink fraction − (1 − I)")
    axes[1].legend(fontsize=8, loc="best")
    return save_figure(figure, "tone.png")


def plot_spectra(results) -> str:
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    groups = (("stipple methods", [m for m in METHODS if m.stippled]),
              ("round + blue and the halftones",
               [m for m in METHODS if m.key == REFERENCE or not m.stippled]))
    for axis, (title, methods) in zip(axes, groups):
        axis.axhline(1.0, color="0.5", lw=0.8, label="white noise")
        axis.axvspan(0.0, low_band(LIGHT), color="0.92", label="low-frequency band")
        lowest = 1.0
        for method in methods:
            spectrum = results["methods"][method.key]["spectrum"]
            power = spectrum["power"]
            axis.plot(spectrum["frequency"], power, LINES[method.key],
                      color=COLOURS[method.key], label=method.label)
            lowest = min([lowest] + [p for p in power if p and p > 0])
        axis.set_yscale("log")
        axis.set_ylim(bottom=max(SPECTRUM_FLOOR, lowest / 2))
        axis.set_xlim(0.0, 0.5)
        axis.set_xlabel("frequency (cycles per pixel)")
        axis.set_title(title)
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=8)
    axes[0].set_ylabel("radial power (white noise = 1)")
    return save_figure(figure, "spectra.png")


def plot_zoom(results) -> str:
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(10, 4.6), layout="constrained")
    for method in METHODS:
        zoom = results["methods"][method.key]["zoom"]
        areas = [np.nan if a is None else a for a in zoom["area"]]
        axes[0].plot(ZOOMS, areas, LINES[method.key], marker="o", ms=3,
                     color=COLOURS[method.key], label=method.label)
        axes[1].plot(ZOOMS, zoom["ink"], LINES[method.key], marker="o", ms=3,
                     color=COLOURS[method.key], label=method.label)
    axes[0].axhline(disc_area(SMALL_DOT), color="0.5", lw=0.8,
                    label=f"disc of {SMALL_DOT:g} px")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("median dot area (px)")
    axes[1].axhline(1.0 - LIGHT, color="0.5", lw=0.8, label="1 − I")
    axes[1].set_ylabel("ink fraction")
    for axis in axes:
        axis.set_xscale("log", base=2)
        axis.set_xticks(ZOOMS, [f"{z:g}" for z in ZOOMS])
        axis.set_xlabel("--zoom")
        axis.grid(alpha=0.3, which="both")
    axes[0].set_title("dot area")
    axes[1].set_title("tone")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8)
    return save_figure(figure, "zoom.png")


def crop_sheet(prints: dict[str, np.ndarray]) -> str:
    """The crops in a grid of three, each at 1:1 with its label under it."""
    from matplotlib import font_manager
    from PIL import Image, ImageDraw, ImageFont

    y, x = crop_box(prints[REFERENCE])
    columns, gap, caption = 3, 8, 20
    rows = -(-len(METHODS) // columns)
    sheet = Image.new("L", (columns * CROP + (columns - 1) * gap,
                            rows * (CROP + caption) + (rows - 1) * gap), 255)
    draw = ImageDraw.Draw(sheet)
    # DejaVu Sans, which matplotlib ships: Pillow's built-in font lacks × and –
    font = ImageFont.truetype(font_manager.findfont("DejaVu Sans", fallback_to_default=False),
                              13)
    for index, method in enumerate(METHODS):
        left = (index % columns) * (CROP + gap)
        top = (index // columns) * (CROP + caption + gap)
        sheet.paste(Image.fromarray(prints[method.key][y:y + CROP, x:x + CROP]), (left, top))
        draw.rectangle([left, top, left + CROP - 1, top + CROP - 1], outline=160)
        draw.text((left + 2, top + CROP + 3), method.label, fill=0, font=font)
    path = IMAGES / "print-crops.png"
    sheet.save(path, optimize=True)
    return path.relative_to(DOCS).as_posix()


# -- the report --------------------------------------------------------------------------

def number(value: Any, digits: int = 3, percent: bool = False) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "—"
    if percent:
        return f"{100 * value:.1f}%"
    return f"{value:.{digits}f}"


def derived(results) -> dict[str, dict[str, Any]]:
    """The numbers of the tables, flat, per method."""
    rows = {}
    white = results["methods"]["round-white"]["tone"]["lowpass"]
    paper = results["methods"]["paper"]["flicker"]["plain"]
    for method in METHODS:
        m = results["methods"][method.key]
        rows[method.key] = {
            "tone_error_small": m["tone"]["tone_error_small"],
            "tone_error_large": m["tone"]["tone_error_large"],
            "tone_error": m["tone"]["tone_error"],
            "lowpass": m["tone"]["lowpass"],
            "lowpass_vs_white": m["tone"]["lowpass"] / white if white else None,
            "single_ink": m["spacing"]["single_ink"],
            "nn_cv": m["spacing"]["nn_cv"],
            "low_power": m["spectrum"]["low_power"],
            "roundness": m["shape"]["roundness"],
            "area_cv": m["shape"]["area_cv"],
            "area_error": m["shape"]["area_error"],
            "zoom_area": m["zoom"]["area_ratio"],
            "zoom_ink": m["zoom"]["ink_range"],
            "close_up_error": m["close_up"]["tone_error"],
            "coherence": m["turn"]["coherence"],
            "chance": m["turn"]["chance"],
            "flicker_plain": m["flicker"]["plain"],
            "flicker_following": m["flicker"]["following"],
            "flicker_vs_paper": m["flicker"]["plain"] / paper if paper else None,
        }
    return rows


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |",
             "| " + " | ".join(["---"] + ["---:"] * (len(header) - 1)) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def still_table(rows) -> str:
    header = ["method", "ink error, 4 px", "ink error, 12 px", "low-passed error",
              "ink in single dots", "NN distance CV", "low-freq. power", "roundness, 12 px",
              "area CV, 12 px", "area off disc, 12 px"]
    body = []
    for method in METHODS:
        r = rows[method.key]
        body.append([method.label, number(r["tone_error_small"]),
                     number(r["tone_error_large"]), number(r["lowpass"]),
                     number(r["single_ink"], percent=True), number(r["nn_cv"], 2),
                     number(r["low_power"], 3), number(r["roundness"], 2),
                     number(r["area_cv"], 2), number(r["area_error"], percent=True)])
    return table(header, body)


def motion_table(rows) -> str:
    header = ["method", "dot area, max/min over zoom", "ink range over zoom",
              "ink error in close-ups", "coherence, 1° turn", "chance coherence",
              "flicker, plain", "flicker, following the object"]
    body = []
    for method in METHODS:
        r = rows[method.key]
        body.append([method.label, number(r["zoom_area"], 2), number(r["zoom_ink"], 3),
                     number(r["close_up_error"], 3),
                     number(r["coherence"], 3), number(r["chance"], 3),
                     number(r["flicker_plain"], 4), number(r["flicker_following"], 4)])
    return table(header, body)


def methods_table() -> str:
    rows = []
    for method in METHODS:
        if method.stippled:
            how = f"`stipple render … {method.flags}`"
        else:
            how = f"the shade image of `stipple render … --tone plain`, then " \
                  f"`stipple.halftone.{method.halftone}()`"
        rows.append([method.label, how])
    return "| method | drawn with |\n| --- | --- |\n" + "\n".join(
        f"| {a} | {b} |" for a, b in rows)


def ideal_section(results, rows) -> str:
    """What patterns with ideal placement score on the two measures set against other methods
    (``ideal_lowpass``, ``ideal_flicker``)."""
    ideal = results.get("ideal")
    if not ideal:
        return ""
    lowpass, flicker = ideal["lowpass"], ideal["flicker"]
    per_shade = [a / b for a, b in zip(lowpass["lattice"], lowpass["poisson"])]
    reference = rows[REFERENCE]
    return f"""## What ideal patterns score

Two of the targets set a measure of the default against another method's, and both measures
depend on the dots' size and on how they move as much as on how well they are placed. Patterns
drawn in numpy with ideal placement (`ideal_lowpass` and `ideal_flicker` in the script: discs
of {SMALL_DOT:g} px drawn by their pixel centres, as the fill pass draws them) show what any
drawing of such dots can score there:

- **Low-passed tone error.** Discs on a hexagonal lattice, the most even placement there is,
  spaced for each of the nine shades, have {lowpass["ratio"]:.2f}× the error of discs at random
  points (σ = {TONE_SIGMA:g} px, averaged as above). Shade by shade it runs from
  {min(per_shade):.2f}× to {max(per_shade):.2f}×: at I = {SHADES[0]:g} the lattice scores
  {per_shade[0]:.2f}× and at I = {SHADES[-1]:g} {per_shade[-1]:.2f}×, where lone holes or lone
  dots blur to the same blobs however they are placed. Round + blue scores
  {number(reference["lowpass_vs_white"], 2)}× round + white's.
- **Flicker.** A flat disc as large as the flicker measure's sphere, shrunk over the same
  octave in the same steps, with {SMALL_DOT:g} px dots fixed to it at evenly spaced points (a
  prefix of a farthest-point order, shorter in each frame so that the ink stays
  {1 - MOTION_SHADE:g}): plain flicker {flicker["one_size"]:.4f}, {flicker["ratio"]:.2f}× that of
  the same dots scaled with the disc as the paper's are ({flicker["scaled"]:.4f}). Dots that keep
  their size and stay on the object move across the pixels as the paper's do, and stay too
  large for the blur to hide while the paper's shrink; so no drawing with dots of one size
  fixed to the object reaches {TARGETS["flicker_vs_paper"][2]:g}× the paper's plain flicker
  here, and the screen-fixed halftones, which flicker less, do not stay on the object
  (coherence {number(rows["bayer"]["coherence"], 2)} for Bayer). Round + blue scores
  {number(reference["flicker_vs_paper"], 2)}×."""


def targets_table(rows) -> str:
    reference = rows[REFERENCE]
    body = []
    for key, (what, sense, bound) in TARGETS.items():
        value = reference[key]
        if value is None:
            verdict = "not measured"
        else:
            met = value <= bound if sense == "<=" else value >= bound
            verdict = "met" if met else "**not met**"
        sign = "≤" if sense == "<=" else "≥"
        body.append([what, f"{sign} {bound:g}", number(value, 3), verdict])
    lines = ["| measure | target | round + blue | |", "| --- | ---: | ---: | --- |"]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


# What each measure is called in sentences.
MEASURE_WORDS = {
    "low_power": "low-frequency power",
    "lowpass": "low-passed tone error",
    "nn_cv": "nearest-neighbour distance CV",
    "single_ink": "share of ink in single dots",
    "roundness": "median roundness of 12 px dots",
    "tone_error": "largest ink error",
    "flicker_plain": "plain flicker over the zoom sequence",
    "flicker_following": "flicker following the object over the zoom sequence",
}
# (method, method it is set against, measures): blue against white noise for each dot kind,
# and the default against the paper's method.
PAIRS = (
    ("round-blue", "round-white", ("low_power", "lowpass", "nn_cv", "single_ink")),
    ("texel-blue", "paper", ("low_power", "lowpass", "nn_cv", "single_ink")),
    ("round-blue", "paper", ("roundness", "flicker_plain", "flicker_following")),
)


def ratio_phrase(rows, a: Method, b: Method, key: str) -> str | None:
    """'A has 0.31× the WHAT of B (x against y).' from the two numbers, or None."""
    x, y = rows[a.key][key], rows[b.key][key]
    if x is None or y is None or not y:
        return None
    return (f"{a.name} has {x / y:.2f}× the {MEASURE_WORDS[key]} of {b.name} "
            f"({number(x)} against {number(y)}).")


def extremes(rows, key: str, methods) -> str | None:
    """Which of ``methods`` has the least and the most of a measure."""
    values = sorted((rows[m.key][key], m.name) for m in methods if rows[m.key][key] is not None)
    if len(values) < 2:
        return None
    (low, low_name), (high, high_name) = values[0], values[-1]
    return (f"Among the stipple methods, the {MEASURE_WORDS[key]} runs from "
            f"{number(low)} ({low_name}) to {number(high)} ({high_name}).")


def comparisons(rows) -> list[str]:
    """Sentences written from the numbers, so that they stay true on a rerun."""
    by_key = {m.key: m for m in METHODS}
    sentences = [ratio_phrase(rows, by_key[a], by_key[b], key)
                 for a, b, keys in PAIRS for key in keys]
    stipples = [m for m in METHODS if m.stippled]
    sentences += [extremes(rows, key, stipples)
                  for key in ("tone_error", "roundness", "single_ink", "nn_cv")]
    for method in METHODS:
        coherence, chance = rows[method.key]["coherence"], rows[method.key]["chance"]
        if coherence is None or chance is None:
            continue
        excess = coherence - chance
        relation = (f"{excess:.3f} above" if excess > 0.0005 else
                    f"{-excess:.3f} below" if excess < -0.0005 else "at")
        sentences.append(f"{method.name}: coherence {number(coherence)}, {relation} its "
                         f"chance level ({number(chance)}).")
    return [s for s in sentences if s]


def write_report(results, figures: dict[str, str]) -> None:
    rows = derived(results)
    d = results["driver"]
    threads = (f", LP_NUM_THREADS={d['lp_num_threads']}" if d["lp_num_threads"] else "")
    size = lambda key: f"{SIZES[key][0]}×{SIZES[key][0]}"  # noqa: E731
    margin = lambda key: SIZES[key][1]  # noqa: E731
    zooms = ", ".join(f"{z:g}" for z in ZOOMS)
    close_ups = ", ".join(f"{z:g}" for z in CLOSE_UPS)
    shades = f"{SHADES[0]:g}, {SHADES[1]:g}, …, {SHADES[-1]:g}"
    text = f"""# Dot quality: round and texel dots, blue and white noise, and screen-space halftones

This report measures how well each way of drawing the shading gives the tone, how round, even
and well spaced its dots are, whether the dots keep their size as the object shrinks, and
whether they stay on the object as it moves. It compares the stipple modes of `--dots` and
`--noise` with the screen-space halftones a user might reach for instead: ordered (Bayer)
dithering and Floyd–Steinberg error diffusion of the same shade image. Every number, plot and
crop here is written by `docs/make_quality_report.py`; regenerate them all with

    {COMMAND}

(which installs the `docs` extra, matplotlib, into `.venv` and runs the script). The
measurements are kept in `docs/quality.json`; the measures themselves are those of
`stipple.metrics`, which the tests assert. Rendered on {d['renderer']}, OpenGL {d['version']},
{d['cores']} cores{threads}. The same code on the same driver writes the same files.

## Methods

{methods_table()}

For example, the sphere of the tone curve at I = 0.3 with the default dots is
`stipple render sphere.ply --ambient 0.3 --diffuse 0 --dot-size {SMALL_DOT:g} --size
{SIZES['tone'][0]}x{SIZES['tone'][0]} --transparent`, with the sphere a subdivision-5 icosphere
(`trimesh.creation.icosphere(5)`). Every stipple row takes the defaults of `Style` except the
flags named, so `texel + blue` keeps
`--dot-scaling screen`; `--style paper` is the paper's method (texel dots, white noise, dots
scaling with the object). The halftones dither the plain shade of the same render (`--tone
plain`: the continuous shade, unstippled) pixel by pixel; they have no dot size, so for them a
dot is one pixel, and the measures of dot shape do not apply (—).

## Still pictures

{still_table(rows)}

- **Ink error**: the largest |ink fraction − (1 − I)| over a sphere at constant shade
  I = {shades} (ambient = I, no diffuse term), inside the outline shrunk by a margin; 4 px
  dots on {size('tone')} renders (margin {margin('tone')} px), 12 px dots on
  {size('tone_large')} renders (margin {margin('tone_large')} px). The ink fraction is the mean
  of 1 − brightness.
- **Low-passed error**: the mean |blurred picture − I| after a Gaussian of σ = {TONE_SIGMA:g} px
  (`lowpass_tone_error`), averaged over the nine shades, 4 px dots: how evenly the tone reads
  from a little way off.
- **Ink in single dots**: the share of the ink lying in connected components (8-connected) of
  at most 1.5 dot areas (the disc of `--dot-size`; one pixel for the halftones), 4 px dots at
  I = {LIGHT:g} (20% ink) on a {size('spacing')} sphere, margin {margin('spacing')} px.
- **NN distance CV**: the coefficient of variation of each single dot's distance to its nearest
  neighbour, same render: about 0.52 for random points, under 0.25 for good blue noise, 0 for a
  lattice.
- **Low-frequency power**: the radial power spectrum's mean below
  {low_band(LIGHT):.3f} cycles per pixel (half the frequency of a square lattice of 4 px dots at
  20% ink), relative to white noise of single pixels with the same ink fraction (1 at every
  frequency): 4 px dots at I = {LIGHT:g} on a flat quad filling a {size('spectrum')} render
  (`--zoom 1.4`, margin {margin('spectrum')} px), the same band for every method. Dots larger
  than a pixel put more power at low frequencies than pixel noise does, so the figure compares
  methods of the same dot size with each other; the halftones' dots are pixels.
- **Roundness**: the median, over single dots, of the largest distance from a dot's centroid
  (plus half a pixel) over the radius of the disc of equal area (about 1.05–1.10 for a
  rasterised disc, 1.2 and more for squares and merged dots); 12 px dots at I = {LIGHT:g} on a
  {size('shape')} sphere, margin {margin('shape')} px. **Area CV** is the coefficient of
  variation of the single dots' areas, **area off disc** |median area / disc area − 1|.

## Across zoom and in motion

{motion_table(rows)}

- **Dot area over zoom**: the median area of all dots inside the bunny at constant shade
  I = {LIGHT:g}, 4 px dots, {size('zoom')} renders at `--zoom` {zooms} (margin
  {margin('zoom')} px); the column is the largest median over the smallest. **Ink range** is
  the largest minus the smallest ink fraction over the same renders.
- **Ink error in close-ups**: the largest |ink fraction − (1 − I)| over the nine shades on the
  sphere magnified past the finest cells of the point set, {size('close_up')} renders at
  `--projection ortho --zoom` {close_ups}, 4 px dots (margin {margin('close_up')} px). Round
  dots draw from copies of the point set at finer scales there; the paper's texels, which
  scale with the object, grow until few of them cover the view.
- **Coherence**: the share of the ink pixels of one frame that land on ink in the next, moved
  as the object moved (`coherence`: each pixel's depth gives its point on the object, the
  second camera's matrices say where it lands; points hidden in the second frame are left
  out). The object is an orthographic sphere ({size('turn')}, `--projection ortho --zoom 0.9`)
  at constant shade I = {MOTION_SHADE:g}, 4 px dots, turned from azimuth
  {TURN_VIEW[0]:g}° to {TURN_VIEW[0] + TURN:g}° at elevation {TURN_VIEW[1]:g}°.
  **Chance coherence** (`chance_coherence`) is what a pattern of the same local density drawn
  afresh would score there. A pattern fixed to the object lands on its own ink, up to 1
  where no dot appears or vanishes between the frames. One fixed to the screen scores about as much where the surface moves by a pixel or more, but lands on its
  own ink where the surface moves less (near the outline of a turning sphere), and a periodic
  one (Bayer) again after each whole period; its shade image is the same in both frames here,
  as an orthographic sphere turning under a light fixed to the camera looks the same.
- **Flicker**: the mean per-pixel change (0..1) between consecutive frames after a Gaussian
  blur of σ = {TONE_SIGMA:g} px, over a sphere at constant shade I = {MOTION_SHADE:g}, 4 px
  dots, {size('flicker')}, zoomed out from `--zoom` {FLICKER_ZOOMS[0]:g} to
  {FLICKER_ZOOMS[-1]:g} in {len(FLICKER_ZOOMS) - 1} equal steps of scale (an octave).
  **Plain** (`flicker(frames, sigma)`) compares each pixel with the same pixel of the next
  frame, as the eye sees shimmer: the outline moving inward counts too, for every
  method. **Following the object** (`flicker(frames, sigma, depths=..., framings=...)`)
  compares each point of the surface, {margin('flicker')} px or more inside the outline, with
  the next frame where that point lands: dots that move with the object count nothing, only
  dots that appear, vanish, grow or shrink count.

## Comparisons

Written by the script from the measurements:

{chr(10).join('- ' + s for s in comparisons(rows))}

## The default against the issue's targets

{targets_table(rows)}

"Met" and "not met" are worked out from the numbers above on each run. The ratios are to
round + white's low-passed error and to the paper's plain flicker. The measures are taken as
this report takes them (the scenes, sizes and shades above), which are close to but not always
those of the tests in `tests/test_round_dots.py`: the tests decide.

{ideal_section(results, rows)}

## Tone

![ink fraction minus 1 - I against the shade, for 4 px and 12 px dots]({figures['tone']})

The ink fraction less the tone asked for, 1 − I, on the sphere at constant shade; the band is
±0.02. The halftones do not depend on the dot size, so the right panel shows them again at the
larger render size.

## Spectra

![radial power spectra]({figures['spectra']})

Radial power spectra of {SMALL_DOT:g} px dots at 20% ink on the flat quad, relative to white
noise of single pixels with the same ink fraction (1 at every frequency); the shaded band is the
low-frequency band of the table. Randomly placed dots larger than a pixel put more than 1 at
the frequencies below their size; evenly spaced dots put little power below the frequency of
their spacing and a peak at it; a periodic pattern puts its power in peaks at its periods.
Power under {SPECTRUM_FLOOR:g} lies below the plots' lower edge.

## Dot size against zoom

![median dot area and ink fraction against zoom]({figures['zoom']})

The bunny at constant shade I = {LIGHT:g} with {SMALL_DOT:g} px dots, zoomed out from
{ZOOMS[0]:g} to {ZOOMS[-1]:g}: the median area of the dots inside it (left) and its ink
fraction (right). `--dot-scaling screen` (every stipple row but the paper's) asks for dots of
one size on the page at every zoom, the {SMALL_DOT:g} px disc; `--dot-scaling object`, the
paper's, for dots that scale with the object, a quarter of the area at each halving of the
zoom. The grey lines are the disc's area and the ink 1 − I asked for. A point is missing where
no dot lies wholly inside the object.

## Print crops at 600 dpi

![1:1 crops of the bunny at 600 dpi]({figures['crops']})

{CROP}×{CROP} px crops (1:1: one image pixel per rendered pixel; {CROP / PRINT_DPI * 25.4:.1f} mm
square on paper at {PRINT_DPI} dpi) of the bunny rendered at {PRINT_SIZE[0]}×{PRINT_SIZE[1]}
with its default lighting, `--dpi {PRINT_DPI} --dot-size {PRINT_DOT}` and each method's flags
(`--style paper --dpi {PRINT_DPI} --dot-size {PRINT_DOT}` for the paper's method: there the
texel is {PRINT_DOT} at the default framing). The halftones dither the plain shade of the same
render at the print's pixel size. Every crop shows the same pixels.
"""
    REPORT.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replot", action="store_true",
                        help="rewrite the text and the plots from docs/quality.json without "
                             "rendering (the print crops are kept as they are)")
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")

    IMAGES.mkdir(parents=True, exist_ok=True)
    figures = {"crops": (IMAGES / "print-crops.png").relative_to(DOCS).as_posix()}
    if args.replot:
        results = json.loads(MEASURES.read_text(encoding="utf-8"))
    else:
        measured, prints = measure_all()
        results = rounded(measured)
        MEASURES.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
        figures["crops"] = crop_sheet(prints)
    figures.update(tone=plot_tone(results), spectra=plot_spectra(results),
                   zoom=plot_zoom(results))
    write_report(results, figures)
    for path in (REPORT, MEASURES, *sorted(IMAGES.iterdir())):
        print(path.relative_to(DOCS.parent))


if __name__ == "__main__":
    main()
