"""What every pass that shades and stipples shares, surfaces and volumes alike: the compile-time
switches of a style, the lighting uniforms, and the binding of the noise textures."""

from __future__ import annotations

import numpy as np

from ..gpu import units
from ..gpu.programs import set_uniforms
from ..noise import noise_textures
from ..style import Style, aa_mode


def style_defines(style: Style) -> dict[str, object]:
    """Compile-time switches for a style, shared by every pass that shades and stipples."""
    aa, count = aa_mode(style.aa)
    return {
        "GAMMA_LIGHTING": style.lighting == "gamma",
        "NOISE_LINEAR": style.noise_filter == "linear",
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
    """Bind the style's noise texture (and the CDF table for linear filtering) to ``prog``."""
    noise, cdf = noise_textures(ctx, style.noise_res, style.seed,
                                style.noise_filter == "linear")
    noise.use(units.NOISE)
    values = {"t_noise": units.NOISE, "u_noise_scale": noise_scale,
              # anti-aliasing (lib/stipple.glsl): texels per period, disc radius in periods
              "u_noise_res": float(style.noise_res),
              "u_aa_radius": style.aa_radius / style.noise_res}
    if cdf is not None:
        cdf.use(units.NOISE_CDF)
        values.update(t_noise_cdf=units.NOISE_CDF, u_noise_cdf_size=float(cdf.width))
    set_uniforms(prog, values)
