"""The tone calibration of round dots: how many dots per disc area draw a given share of ink.

Discs overlap, more as they get denser, and thinning drops some: the ink of ``lambda`` dots per
disc area is not ``lambda``. The table maps (ink wanted, tilt of the surface to the view ray) to
the ``lambda`` the shader must aim for (shaders/lib/dots.glsl, ``dots_per_area``).
"""

from __future__ import annotations

import numpy as np

COVER_STEPS = 65   # ink 0..1
TILT_STEPS = 9     # |n . v| 0..1
MAX_LAMBDA = 12.0


def poisson_table() -> np.ndarray:
    """[tilt, cover] float32: the lambda of randomly placed discs, 1 - exp(-lambda) = ink."""
    cover = np.linspace(0.0, 1.0, COVER_STEPS)
    lam = -np.log(np.clip(1.0 - cover, np.exp(-MAX_LAMBDA), 1.0))
    return np.tile(lam.astype(np.float32), (TILT_STEPS, 1))


def density_table(kind: str, seed: int) -> np.ndarray:
    """The table for point set ``kind`` with ``seed``."""
    return poisson_table()


_textures: dict = {}


def density_texture(ctx, table: np.ndarray):
    """The table as a linearly filtered R32F texture, uploaded once per context and table."""
    import moderngl

    key = (id(ctx), table.tobytes())
    texture = _textures.get(key)
    if texture is None:
        table = np.ascontiguousarray(table, dtype=np.float32)
        texture = ctx.texture((table.shape[1], table.shape[0]), 1, table.tobytes(), dtype="f4")
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = False
        _textures[key] = texture
    return texture
