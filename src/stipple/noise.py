"""Solid noise textures (paper section 3.1-3.2): seeded, cached, uploaded once per context.

The texture holds independent uniform values in (0, 1), quantised to 256 levels (k + 0.5) / 256
and stored as 8-bit texels: the stipple test's ink fraction stays within 1/512 of exact, and
an 8-bit fetch is the cheapest a software rasteriser does. The shader maps the fetched k / 255
back to (k + 0.5) / 256 (``lib/noise.glsl``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

LEVELS = 256
NOISE_RES_RANGE = (8, 256)
CDF_SIZE = 1024


@lru_cache(maxsize=4)
def noise_levels(res: int, seed: int) -> np.ndarray:
    """An ``res``³ uint8 array of independent uniform levels 0..255, indexed [z, y, x]."""
    rng = np.random.default_rng([seed, res])
    return rng.integers(0, LEVELS, size=(res, res, res), dtype=np.uint8)


@lru_cache(maxsize=4)
def white_noise(res: int, seed: int) -> np.ndarray:
    """The noise values the shader sees, (k + 0.5) / 256, as float32 [z, y, x]: strictly inside
    (0, 1), so a shade of exactly 1 is all paper and exactly 0 all ink."""
    return ((noise_levels(res, seed).astype(np.float32) + 0.5) / LEVELS).astype(np.float32)


def trilinear_sample(volume: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """Sample a periodic [z, y, x] volume at texture coordinates (x, y, z) in texel-centre units
    as OpenGL's LINEAR filter with REPEAT does."""
    res = np.array(volume.shape[::-1], dtype=np.float64)
    texel = coords * res - 0.5
    base = np.floor(texel)
    frac = texel - base
    base = base.astype(np.int64)
    out = np.zeros(len(coords), dtype=np.float64)
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                ix = (base[:, 0] + dx) % volume.shape[2]
                iy = (base[:, 1] + dy) % volume.shape[1]
                iz = (base[:, 2] + dz) % volume.shape[0]
                w = ((frac[:, 0] if dx else 1 - frac[:, 0])
                     * (frac[:, 1] if dy else 1 - frac[:, 1])
                     * (frac[:, 2] if dz else 1 - frac[:, 2]))
                out += w * volume[iz, iy, ix]
    return out


@lru_cache(maxsize=4)
def linear_filter_cdf(res: int, seed: int, size: int = CDF_SIZE) -> np.ndarray:
    """CDF of the trilinearly filtered noise at uniformly random positions, on ``size`` points
    spanning [0, 1].

    Mapping a filtered value through it makes the values uniform over a surface again. The CDF is
    estimated from the very texture it corrects, so it also holds for small N.
    """
    rng = np.random.default_rng([seed, res, 1])
    samples = trilinear_sample(white_noise(res, seed), rng.random((1 << 19, 3)))
    samples.sort()
    grid = np.linspace(0.0, 1.0, size)
    return (np.searchsorted(samples, grid, side="right") / len(samples)).astype(np.float32)


_textures: dict = {}


def noise_textures(ctx, res: int, seed: int, linear: bool):
    """The 3D noise texture (and the CDF table when ``linear``), uploaded once per context.

    Returns ``(noise_texture, cdf_texture_or_None)``.
    """
    import moderngl

    key = (id(ctx), res, seed)
    tex = _textures.get(key)
    if tex is None:
        tex = ctx.texture3d((res, res, res), 1, noise_levels(res, seed).tobytes(), dtype="f1")
        tex.repeat_x = tex.repeat_y = tex.repeat_z = True
        _textures[key] = tex
    tex.filter = (moderngl.LINEAR, moderngl.LINEAR) if linear else (moderngl.NEAREST, moderngl.NEAREST)
    cdf_tex = None
    if linear:
        cdf_key = (id(ctx), res, seed, "cdf")
        cdf_tex = _textures.get(cdf_key)
        if cdf_tex is None:
            table = linear_filter_cdf(res, seed)
            cdf_tex = ctx.texture((len(table), 1), 1, table.tobytes(), dtype="f4")
            cdf_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            cdf_tex.repeat_x = cdf_tex.repeat_y = False
            _textures[cdf_key] = cdf_tex
    return tex, cdf_tex
