"""Texture bricks: a volume too large for one 3D texture (beyond the driver's size limit, or
more than it will allocate at once) cut into blocks that each get a texture of their own.

A brick's texture holds its core of voxels and an apron of neighbours around it (clipped at
the volume's faces, where the texture's edge clamping repeats the face as the whole volume's
texture would), so every sample, bisection and central difference a ray takes near the core
reads the same texels as it would from one texture. Only bricks whose core may hold what the
options draw (the min/max grid says) are uploaded; rays cross the others without sampling.
The bricks are walked front to back along every ray by the order ``front_to_back`` gives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .field import BRICK_SIZE

# Voxels a side of a brick's core when a volume is cut: small enough that the bricks a scan's
# air fills are left out (half a CT, often), large enough that a frame is a few hundred passes.
DEFAULT_BRICK = 128


@dataclass(frozen=True)
class TextureBrick:
    index: tuple[int, int, int]      # position in the brick grid (x, y, z)
    core_lo: tuple[int, int, int]    # voxels (x, y, z) of the core, hi excluded
    core_hi: tuple[int, int, int]
    tex_lo: tuple[int, int, int]     # voxels of the texture: the core and its apron
    tex_hi: tuple[int, int, int]

    @property
    def tex_dims(self) -> tuple[int, int, int]:
        return tuple(int(b - a) for a, b in zip(self.tex_lo, self.tex_hi))

    def uniforms(self, dims: tuple[int, int, int]) -> dict[str, tuple[float, float, float]]:
        """raycast.glsl's BRICKED uniforms: the core in the whole volume's texture
        coordinates (beyond 0 and 1 on the volume's faces, so samples there are its own) and
        the map to the brick texture's coordinates."""
        dims_v = np.asarray(dims, dtype=np.float64)
        lo = np.asarray(self.core_lo) / dims_v
        hi = np.asarray(self.core_hi) / dims_v
        lo = np.where(np.asarray(self.core_lo) == 0, -1.0, lo)
        hi = np.where(np.asarray(self.core_hi) == dims_v, 2.0, hi)
        size = np.asarray(self.tex_dims, dtype=np.float64)
        return {"u_core_min": tuple(float(v) for v in lo),
                "u_core_max": tuple(float(v) for v in hi),
                "u_brick_scale": tuple(float(v) for v in dims_v / size),
                "u_brick_offset": tuple(float(v) for v in -np.asarray(self.tex_lo) / size)}


def apron_for(step: float) -> int:
    """Voxels of apron a brick needs: iso examines the steps that cross the core's faces (up to
    two steps beyond it), then bisects them and takes central differences (one voxel) of
    trilinear samples (one more)."""
    return int(math.ceil(2.0 * step)) + 2


def brick_grid(dims: tuple[int, int, int], core: int, apron: int) -> list[TextureBrick]:
    """The bricks of ``core`` voxels a side (the last ones smaller) covering the volume."""
    counts = [-(-n // core) for n in dims]
    bricks = []
    for bz in range(counts[2]):
        for by in range(counts[1]):
            for bx in range(counts[0]):
                index = (bx, by, bz)
                lo = tuple(i * core for i in index)
                hi = tuple(min(n, (i + 1) * core) for i, n in zip(index, dims))
                bricks.append(TextureBrick(
                    index, lo, hi, tuple(max(0, v - apron) for v in lo),
                    tuple(min(n, v + apron) for v, n in zip(hi, dims))))
    return bricks


def core_side(dims: tuple[int, int, int], limit: int, apron: int,
              wanted: int | None = None) -> int:
    """The core side of the bricks: ``wanted`` (or DEFAULT_BRICK) within what a texture of
    ``limit`` voxels a side holds with its apron, and a multiple of the skipping bricks so
    each texture brick holds whole ones."""
    side = min(wanted or DEFAULT_BRICK, limit - 2 * apron, max(dims))
    return max(BRICK_SIZE, side // BRICK_SIZE * BRICK_SIZE)


def touched(bricks: list[TextureBrick], drawn: np.ndarray) -> list[TextureBrick]:
    """The bricks whose core holds a skipping brick that may hold something drawn
    (``drawn`` [z, y, x] per skipping brick of BRICK_SIZE voxels)."""
    out = []
    for brick in bricks:
        (x0, y0, z0), (x1, y1, z1) = brick.core_lo, brick.core_hi
        cells = drawn[z0 // BRICK_SIZE:-(-z1 // BRICK_SIZE), y0 // BRICK_SIZE:-(-y1 // BRICK_SIZE),
                      x0 // BRICK_SIZE:-(-x1 // BRICK_SIZE)]
        if cells.any():
            out.append(brick)
    return out


def front_to_back(bricks: list[TextureBrick], eye: np.ndarray | None,
                  direction: np.ndarray, core: int) -> list[TextureBrick]:
    """The bricks in an order that meets them front to back along every ray: by their grid
    distance (summed over the axes) from the brick holding the eye, which grows by one at every
    brick a ray enters. ``eye`` in voxels (None for an orthographic view, whose rays all run
    along ``direction``)."""
    def distance(brick: TextureBrick) -> int:
        total = 0
        for axis, i in enumerate(brick.index):
            if eye is None:
                total += i if direction[axis] >= 0 else -i
            else:
                total += abs(i - math.floor(eye[axis] / core))
        return total

    return sorted(bricks, key=distance)
