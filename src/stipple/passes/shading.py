"""What every pass that shades and stipples shares, surfaces and volumes alike: the compile-time
switches of a style, the lighting uniforms, the binding of the noise textures, and for round
dots the point set, the tone calibration and the view they are placed in."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..gpu import units
from ..gpu.programs import column_major, set_uniforms
from .. import calibration, pointset
from ..noise import noise_sampler, noise_textures
from ..style import Style, aa_mode


# Round dots: the finest spacing of points the search draws, in pixels of the page (denser tones
# take a thicker slab instead: a pixel holds one record); and the spacing of the densest tone
# stippled, in dot diameters (calibration.LAMBDAS reaches 6 dots per disc area).
FINEST_CELL_PIXELS = 1.8
DENSEST_SPACING = 0.4
# Close-ups: level-0 cells this many times the densest spacing drawn (FINEST_CELL_PIXELS or
# DENSEST_SPACING of a diameter) start to blend in a copy of the set at half its scale
# (shaders/lib/dots.glsl). Above the largest the calibration's quads reach (0.81), so what it
# measured is drawn unchanged.
FINER_COPIES_FROM = 0.85


def round_dots(style: Style) -> bool:
    """Whether the round-dot passes (passes/dots.py) draw the dots, from the G-buffer."""
    return style.dots == "round" and style.tone != "plain"


def noise_hashed(style: Style) -> bool:
    """Whether texel dots read white noise unfiltered, which the shader computes from a hash
    instead of fetching it (lib/noise.glsl NOISE_HASHED)."""
    return style.dots == "texel" and style.noise == "white" and style.noise_filter != "linear"


# The defines of style_defines that lib/dot_tone.glsl reads: the dot passes get them too.
TONE_DEFINES = ("DOT_FINEST_PIXELS", "DOT_DENSEST_SPACING", "DOT_FINER_FROM", "DOT_TONE_PHASES",
                "DOT_CLOSE_PHASES")


def style_defines(style: Style) -> dict[str, object]:
    """Compile-time switches for a style, shared by every pass that shades and stipples."""
    aa, count = aa_mode(style.aa)
    dots = round_dots(style)
    return {
        "DOTS_ROUND": dots,
        "DOTS_UNTHINNED": dots and style.noise == "white",
        # the point set's shape (stipple/pointset.py) and the finest spacing searched
        "DOT_CELLS": pointset.CELLS if dots else None,
        "DOT_LEVELS": pointset.LEVELS if dots else None,
        "DOT_FINEST_PIXELS": FINEST_CELL_PIXELS if dots else None,
        "DOT_DENSEST_SPACING": DENSEST_SPACING if dots else None,
        "DOT_FINER_FROM": FINER_COPIES_FROM if dots else None,
        "DOT_TONE_PHASES": calibration.PHASES if dots else None,
        "DOT_CLOSE_PHASES": calibration.CLOSE_PHASES if dots else None,
        # texel dots that keep their size on the page (lib/noise.glsl)
        "NOISE_SCREEN": (style.dots == "texel" and style.dot_scaling == "screen"
                         and style.noise_scale is None and style.tone != "plain"),
        "GAMMA_LIGHTING": style.lighting == "gamma",
        "NOISE_LINEAR": style.noise_filter == "linear",
        "NOISE_HASHED": noise_hashed(style),
        "TONE_PLAIN": style.tone == "plain",
        "TONE_THREE": style.tone == "three-tone",
        "VERTEX_SHADING": style.shading == "vertex",
        # anti-aliasing inside stippled_paper (lib/stipple.glsl); ssaa and msaa need no define
        "AA_TANGENT": aa == "tangent",
        "AA_SAMPLES": count if aa == "tangent" else None,
        "AA_ANALYTIC": aa == "analytic",
    }


def lighting_uniforms(style: Style, light=None) -> dict[str, object]:
    """The lighting model's uniforms; ``light`` (camera space) replaces the style's direction
    for one frame of an animation."""
    light = np.asarray(style.light if light is None else light, dtype=np.float64)
    norm = np.linalg.norm(light)
    light = light / norm if norm > 0 else np.array([0.0, 0.0, 1.0])
    return {"u_light_dir": tuple(light), "u_ambient": style.ambient,
            "u_diffuse": style.diffuse, "u_gamma": style.gamma}


def bind_noise(ctx, prog, style: Style, noise_scale: float) -> None:
    """Bind the style's noise texture (and the CDF table for linear filtering) to ``prog``, or
    where the shader hashes white noise, its seed."""
    values = {"u_noise_scale": noise_scale, "u_noise_seed": style.seed,
              # anti-aliasing (lib/stipple.glsl): texels per period, disc radius in periods
              "u_noise_res": float(style.noise_res),
              "u_aa_radius": style.aa_radius / style.noise_res}
    if noise_hashed(style):  # no texture to bind
        set_uniforms(prog, values)
        return
    linear = style.noise_filter == "linear"
    noise, cdf = noise_textures(ctx, style.noise_res, style.seed, linear, style.noise)
    noise.use(units.NOISE)
    noise_sampler(ctx, linear).use(units.NOISE)
    values["t_noise"] = units.NOISE
    if cdf is not None:
        cdf.use(units.NOISE_CDF)
        values.update(t_noise_cdf=units.NOISE_CDF, u_noise_cdf_size=float(cdf.width))
    set_uniforms(prog, values)


def screen_texel_uniforms(framing, size: tuple[int, int], texel_pixels: float) -> dict:
    """What texel dots of one size on the page need for one view (lib/noise.glsl,
    NOISE_SCREEN): texels ``texel_pixels`` across on a ``size`` target."""
    return {"u_noise_depth": tuple(float(v) for v in -framing.model_view[2]),
            "u_noise_pixel_world": pixel_world(framing.projection, size[1]),
            "u_texel_pixels": float(texel_pixels)}


# The point set's axes in object space: a generic rotation, so that faces along the object's axes
# never meet the set's period along one of its own axes.
_LATTICE_AXIS = np.array([0.31, 0.52, 0.79]) / np.linalg.norm([0.31, 0.52, 0.79])
_LATTICE_ANGLE = 0.93


def lattice_rotation() -> np.ndarray:
    """Object axes -> point-set axes (Rodrigues' formula for the fixed axis and angle)."""
    k = np.array([[0.0, -_LATTICE_AXIS[2], _LATTICE_AXIS[1]],
                  [_LATTICE_AXIS[2], 0.0, -_LATTICE_AXIS[0]],
                  [-_LATTICE_AXIS[1], _LATTICE_AXIS[0], 0.0]])
    return np.eye(3) + np.sin(_LATTICE_ANGLE) * k + (1 - np.cos(_LATTICE_ANGLE)) * (k @ k)


def pixel_world(projection: np.ndarray, height: int) -> tuple[float, float]:
    """Object units one pixel spans at view depth z, as (x, y) in x + y z: the camera is rigid,
    so camera units are object units."""
    if projection[3, 2] != 0:  # perspective: 2 tan(fov/2) z / height
        return 0.0, float(2.0 / (projection[1, 1] * height))
    return float(2.0 / (projection[1, 1] * height)), 0.0


class DotScale(NamedTuple):
    """What the round-dot search needs of a renderer beside the view: the dots' diameter in
    G-buffer pixels and the object units of the point set's finest cells."""

    pixels: float
    cell: float


def bind_dots(ctx, prog, style: Style, framing, size: tuple[int, int], scale: DotScale,
              capacity: float, density) -> None:
    """Bind what the round-dot search (lib/dots.glsl) reads for one view on a ``size`` target;
    ``capacity``: the dots per pixel the dot passes hold; ``density``: the tone calibration's
    texture. (The object units a pixel spans come with the dot passes' own uniforms,
    passes/dots.py ``_pixel_values``: the compaction reads them too.)"""
    from ..pointset import point_texture

    point_texture(ctx, style.noise, style.seed).use(units.POINTS)
    density.use(units.DOT_DENSITY)
    set_uniforms(prog, {"t_dot_density": units.DOT_DENSITY})
    model_view = framing.model_view
    lattice_to_object = np.eye(4)
    lattice_to_object[:3, :3] = lattice_rotation().T
    inverse = np.linalg.inv(model_view)
    if framing.projection[3, 2] != 0:
        eye = (*inverse[:3, 3], 1.0)
    else:
        forward = inverse[:3, :3] @ np.array([0.0, 0.0, -1.0])
        eye = (*(forward / np.linalg.norm(forward)), 0.0)
    set_uniforms(prog, {
        "t_points": units.POINTS, "t_dot_density": units.DOT_DENSITY,
        # clip space of points given along the point set's axes: P MV R^T
        "u_lattice_to_clip": column_major(framing.projection @ model_view @ lattice_to_object),
        "u_screen_size": (float(size[0]), float(size[1])),
        "u_eye": tuple(float(v) for v in eye),
        "u_lattice": column_major(lattice_rotation()),
        "u_dot_diameter": float(scale.pixels),
        "u_dot_capacity": float(capacity),
        "u_cell": float(scale.cell),
    })
