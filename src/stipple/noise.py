"""Solid noise textures (paper section 3.1-3.2) for texel dots: seeded, cached, uploaded once
per context.

``white``: independent uniform values in (0, 1), as in the paper: a hash of each texel's index
and the seed (``white_levels``), which the shader computes in place of a fetch where the noise
is not filtered (lib/noise.glsl NOISE_HASHED); the texture holds the same levels for linear
filtering. ``blue``: the same levels, arranged so that neighbouring texels differ (spectrally
shaped: repeatedly high-pass filtered and re-ranked into uniform levels), which spreads the
texels a tone inks evenly. Either way the values are quantised to 256 levels (k + 0.5) / 256
and stored as 8-bit texels: the stipple test's ink fraction stays within 1/512 of exact, and
an 8-bit fetch is the cheapest fetch a software rasteriser does. The shader maps the fetched
k / 255 back to (k + 0.5) / 256 (``lib/noise.glsl``). Blue textures take seconds to make at
the larger sizes, so they are cached on disk.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

LEVELS = 256
NOISE_RES_RANGE = (8, 256)
CDF_SIZE = 1024
KINDS = ("white", "blue")
BLUE_VERSION = 1
BLUE_ROUNDS = 4          # high-pass and re-rank rounds
BLUE_CUTOFF = 0.22       # cycles per texel where the high-pass reaches 1 - 1/e


def _uniform_levels(values: np.ndarray) -> np.ndarray:
    """``values`` re-ranked into equally many of each of the 256 levels, as uint8."""
    order = np.argsort(values, axis=None, kind="stable")
    levels = np.empty(values.size, dtype=np.uint8)
    levels[order] = (np.arange(values.size) * LEVELS // values.size).astype(np.uint8)
    return levels.reshape(values.shape)


def _blue_levels(res: int, rng: np.random.Generator) -> np.ndarray:
    """Periodic 3D blue noise: white noise high-pass filtered in the frequency domain and
    re-ranked into uniform levels, a few times over (the re-ranking puts back the low
    frequencies it loses, less each round)."""
    values = rng.random((res, res, res))
    fz = np.fft.fftfreq(res)[:, None, None]
    fy = np.fft.fftfreq(res)[None, :, None]
    fx = np.fft.rfftfreq(res)[None, None, :]
    high_pass = 1.0 - np.exp(-(fx * fx + fy * fy + fz * fz) / BLUE_CUTOFF ** 2)
    for _ in range(BLUE_ROUNDS):
        spectrum = np.fft.rfftn(values - values.mean()) * high_pass
        shaped = np.fft.irfftn(spectrum, s=values.shape)
        values = (_uniform_levels(shaped).astype(np.float64) + 0.5) / LEVELS
    return _uniform_levels(values)


SEED_MIX = (0x9E3779B9, 0x85EBCA6B, 0xC2B2AE35)  # each axis's multiple of the seed


def pcg3d(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The first output of the pcg3d hash (Jarzynski and Olano 2020) of uint32 arrays, as
    lib/noise.glsl computes it."""
    with np.errstate(over="ignore"):
        v = [(np.asarray(a, dtype=np.uint32) * np.uint32(1664525) + np.uint32(1013904223))
             for a in (x, y, z)]
        for round_index in range(2):
            v[0] = v[0] + v[1] * v[2]
            v[1] = v[1] + v[2] * v[0]
            v[2] = v[2] + v[0] * v[1]
            if round_index == 0:
                v = [a ^ (a >> np.uint32(16)) for a in v]
    return v[0]


def white_levels(res: int, seed: int) -> np.ndarray:
    """White noise levels, indexed [z, y, x]: the top 8 bits of a hash of each texel's index
    and the seed, which the shader computes in place of a fetch (lib/noise.glsl NOISE_HASHED)."""
    z, y, x = np.meshgrid(*(np.arange(res, dtype=np.uint32),) * 3, indexing="ij")
    with np.errstate(over="ignore"):
        mixed = [np.uint32(seed) * np.uint32(m) for m in SEED_MIX]
        hashed = pcg3d(x + mixed[0], y + mixed[1], z + mixed[2])
    return (hashed >> np.uint32(24)).astype(np.uint8)


@lru_cache(maxsize=4)
def noise_levels(res: int, seed: int, kind: str = "white") -> np.ndarray:
    """An ``res``³ uint8 array of uniform levels 0..255, indexed [z, y, x]: independent
    (``white``), or spectrally shaped (``blue``, cached on disk)."""
    if kind not in KINDS:
        raise ValueError(f"unknown noise {kind!r}")
    if kind == "white":
        return white_levels(res, seed)
    from .pointset import cache_folder, write_cache

    path = cache_folder() / f"noise-blue-v{BLUE_VERSION}-{res}-{seed}.npy"
    try:
        levels = np.load(path)
        if levels.shape == (res, res, res) and levels.dtype == np.uint8:
            return levels
    except (OSError, ValueError):
        pass
    levels = _blue_levels(res, np.random.default_rng([seed, res, BLUE_VERSION]))
    write_cache(path, lambda handle: np.save(handle, levels))
    return levels


@lru_cache(maxsize=4)
def white_noise(res: int, seed: int, kind: str = "white") -> np.ndarray:
    """The noise values the shader sees, (k + 0.5) / 256, as float32 [z, y, x]: strictly inside
    (0, 1), so a shade of exactly 1 is all paper and exactly 0 all ink."""
    return ((noise_levels(res, seed, kind).astype(np.float32) + 0.5) / LEVELS).astype(np.float32)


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
def linear_filter_cdf(res: int, seed: int, size: int = CDF_SIZE,
                      kind: str = "white") -> np.ndarray:
    """CDF of the trilinearly filtered noise at uniformly random positions, on ``size`` points
    spanning [0, 1].

    Mapping a filtered value through it makes the values uniform over a surface again. The CDF is
    estimated from the very texture it corrects, so it also holds for small N.
    """
    rng = np.random.default_rng([seed, res, 1])
    samples = trilinear_sample(white_noise(res, seed, kind), rng.random((1 << 19, 3)))
    samples.sort()
    grid = np.linspace(0.0, 1.0, size)
    return (np.searchsorted(samples, grid, side="right") / len(samples)).astype(np.float32)


def noise_sampler(ctx, linear: bool):
    """The sampler the noise texture is read with: REPEAT, nearest or linear filtering. Sampler
    objects leave the shared texture's own state alone."""
    import moderngl

    from .gpu.context import context_cache

    cache = context_cache(ctx, "noise")
    key = ("sampler", linear)
    sampler = cache.get(key)
    if sampler is None:
        filtering = moderngl.LINEAR if linear else moderngl.NEAREST
        sampler = ctx.sampler(filter=(filtering, filtering), repeat_x=True, repeat_y=True,
                              repeat_z=True)
        cache[key] = sampler
    return sampler


def noise_textures(ctx, res: int, seed: int, linear: bool, kind: str = "white"):
    """The 3D noise texture (and the CDF table when ``linear``), uploaded once per context.

    Returns ``(noise_texture, cdf_texture_or_None)``.
    """
    import moderngl

    from .gpu.context import context_cache

    cache = context_cache(ctx, "noise")
    key = (res, seed, kind)
    tex = cache.get(key)
    if tex is None:
        tex = ctx.texture3d((res, res, res), 1, noise_levels(res, seed, kind).tobytes(),
                            dtype="f1")
        cache[key] = tex
    cdf_tex = None
    if linear:
        cdf_key = (res, seed, kind, "cdf")
        cdf_tex = cache.get(cdf_key)
        if cdf_tex is None:
            table = linear_filter_cdf(res, seed, kind=kind)
            cdf_tex = ctx.texture((len(table), 1), 1, table.tobytes(), dtype="f4")
            cdf_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            cdf_tex.repeat_x = cdf_tex.repeat_y = False
            cache[cdf_key] = cdf_tex
    return tex, cdf_tex
