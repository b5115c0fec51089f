"""The object-space point sets that round dots are drawn at (``--dots round``).

A set is periodic: one point in each cell of a ``CELLS``³ grid, tiled through space like the
solid noise, each with a rank. A dot is drawn at a point where the point lies in a thin slab
around the surface and its rank is below the share of points the local tone asks for
(``shaders/lib/dots.glsl``).

The set is nested over ``LEVELS`` levels: the points of rank below ``CELLS³ / 8^l`` hold exactly
one point in each cell of the grid coarsened ``l`` times (cells of 2^l fine cells). The shader
searches the coarsest grid that still holds every point the tone needs, so as the object grows
or shrinks on the page or the tone changes, the same points stay and more are added or removed
in rank order: no scale ever swaps one set of dots for another.

- ``blue``: each point jittered in its cell, then relaxed by a few rounds of repulsion kept
  inside the cell; ranks level by level (one new point, at random, in each empty coarse cell),
  each level's points in periodic farthest-point order, so every prefix (the points drawn at a
  lighter tone) is itself well spaced. Slices through it at any orientation, which is what a
  surface sees, are well spaced too (tests, docs/quality.md).
- ``white``: each point uniform in its cell, the points of each level and their order chosen
  at random: the baseline.

Generating a blue set takes about forty seconds of one core (a white one a fraction of a
second), so sets are cached on disk (the user cache folder) and the default blue one ships
prebuilt in ``stipple/data``.

The period is 64 cells: the tones of a drawing use the coarser levels, and a period of few
points of the level in use would show on the page as a repeating pattern.
"""

from __future__ import annotations

import heapq
import os
import sys
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

CELLS = 64              # cells per side of one period
LEVELS = 7              # grids of 64³, 32³, ... 1³ cells
VERSION = 5             # bump when generation changes: cached files carry it in their name
KINDS = ("blue", "white")
RELAX_ROUNDS = 8
RELAX_RADIUS = 1.6      # cells: neighbours closer than this push each other apart
RELAX_STEP = 0.15
LEVEL_STEPS = 256       # positions and ranks within a level are stored as 8-bit integers


def _relaxed_points(rng: np.random.Generator) -> np.ndarray:
    from scipy.spatial import cKDTree

    n = CELLS
    cells = np.stack(np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij"),
                     axis=-1).reshape(-1, 3).astype(np.float64)
    points = cells + rng.random(cells.shape)
    for _ in range(RELAX_ROUNDS):
        tree = cKDTree(points % n, boxsize=n)
        pairs = tree.query_pairs(RELAX_RADIUS, output_type="ndarray")
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]  # an order independent of the tree
        delta = points[pairs[:, 0]] - points[pairs[:, 1]]
        delta -= n * np.round(delta / n)
        length = np.linalg.norm(delta, axis=1, keepdims=True)
        push = delta / np.maximum(length, 1e-9) * (RELAX_RADIUS - length)
        force = np.zeros_like(points)
        np.add.at(force, pairs[:, 0], push)
        np.add.at(force, pairs[:, 1], -push)
        points = np.clip(points + RELAX_STEP * force, cells, cells + 1.0 - 1e-9)
    return points


def cell_of(n: int) -> np.ndarray:
    """The cell (x, y, z) of each of ``n`` points: point i lies in cell i of C order over
    (x, y, z), x slowest (so it is known exactly, whatever rounding a stored position had)."""
    index = np.arange(n)
    return np.stack([index // (CELLS * CELLS), index // CELLS % CELLS, index % CELLS], axis=1)


def _level_keys(points: np.ndarray, level: int) -> np.ndarray:
    """The index of each point's cell in the grid coarsened ``level`` times."""
    side = CELLS >> level
    cell = cell_of(len(points)) >> level
    return (cell[:, 0] * side + cell[:, 1]) * side + cell[:, 2]


def nested_ranks(points: np.ndarray, rng: np.random.Generator, farthest: bool) -> np.ndarray:
    """Rank indices 0..n-1, level by level from the coarsest: each level gives every empty cell
    of its grid one point, chosen at random in the cell. ``farthest``: the level's points are
    ranked in periodic farthest-point order, each next the one farthest from all points ranked
    before it (a max-heap of distances updated within the current largest one), so every
    prefix is well spaced; otherwise in random order."""
    from scipy.spatial import cKDTree

    n, period = len(points), float(CELLS)
    chosen = np.zeros(n, dtype=bool)
    order: list[int] = []
    if not farthest:
        for level in range(LEVELS - 1, -1, -1):
            new = rng.permutation(_newcomers(points, chosen, level, rng))
            chosen[new] = True
            order += new.tolist()
        return _ranks_of(order)
    tree = cKDTree(points % period, boxsize=period)
    nearest = np.full(n, np.inf)

    def choose(i: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
        chosen[i] = True
        order.append(i)
        nearest[i] = -1.0
        near = np.asarray(tree.query_ball_point(points[i] % period, radius), dtype=np.int64)
        delta = points[near] - points[i]
        delta -= period * np.round(delta / period)
        dist2 = (delta * delta).sum(axis=1)
        closer = dist2 < nearest[near]
        nearest[near[closer]] = dist2[closer]
        return near[closer], dist2[closer]

    for level in range(LEVELS - 1, -1, -1):
        new = _newcomers(points, chosen, level, rng)
        is_new = np.zeros(n, dtype=bool)
        is_new[new] = True
        heap = [(-nearest[j], int(j)) for j in new]
        heapq.heapify(heap)
        # no distance grows: the largest at the start of a level bounds every update in it
        largest = float(nearest[new].max())
        radius = 2 * period if not np.isfinite(largest) else np.sqrt(largest) * 1.0001 + 1e-9
        while heap:
            negative, j = heapq.heappop(heap)
            if chosen[j] or -negative != nearest[j]:
                continue  # a stale entry
            for a, d in zip(*choose(j, radius)):
                if is_new[a] and not chosen[a]:
                    heapq.heappush(heap, (-float(d), int(a)))
    return _ranks_of(order)


def _newcomers(points: np.ndarray, chosen: np.ndarray, level: int,
               rng: np.random.Generator) -> np.ndarray:
    """Level ``level``'s new points: one at random in each of its cells that no point chosen
    so far lies in (choosing the farthest instead lines the points of a level up in rows on
    some slices)."""
    keys = _level_keys(points, level)
    filled = np.zeros((CELLS >> level) ** 3, dtype=bool)
    filled[keys[chosen]] = True
    candidates = rng.permutation(np.nonzero(~chosen & ~filled[keys])[0])
    _, first = np.unique(keys[candidates], return_index=True)
    return candidates[first]


def _ranks_of(order: list[int]) -> np.ndarray:
    """Rank indices from the points in rank order."""
    ranks = np.empty(len(order), dtype=np.int64)
    ranks[np.asarray(order)] = np.arange(len(order))
    return ranks


def generate(kind: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(points, rank indices): points in cell units [0, CELLS)³, one in each cell; rank index r
    below CELLS³ / 8^l for exactly one point in each cell of level l."""
    if kind not in KINDS:
        raise ValueError(f"unknown point set {kind!r}")
    rng = np.random.default_rng([seed, CELLS, VERSION, KINDS.index(kind)])
    if kind == "white":
        n = CELLS
        cells = np.stack(np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij"),
                         axis=-1).reshape(-1, 3).astype(np.float64)
        points = cells + rng.random(cells.shape)
        return points, nested_ranks(points, rng, farthest=False)
    points = _relaxed_points(rng)
    return points, nested_ranks(points, rng, farthest=True)


def level_depth(level: int) -> int:
    """Where level ``level`` starts along z in the texture, which stacks the levels' grids
    along z (32³ at z 0, 16³ at z 32, 8³ at z 48, ...)."""
    return 2 * CELLS - (2 * CELLS >> level)


def to_texels(points: np.ndarray, ranks: np.ndarray) -> np.ndarray:
    """The RGBA8 texture the shader reads, [z, y, x, 4], CELLS x CELLS x level_depth(LEVELS)
    texels: for each cell of each level, its point's position in the cell (x, y, z) and its
    rank within the level, each as k / 256 (the shader adds half a step). Level l holds the
    points of rank index below n / 8^l; its rank is the rank index over n / 8^l, so the shader
    draws a share f of a level's points where the stored rank is below f, and 8 bits resolve
    the tone within any level. (8-bit texels are the cheapest fetch a software rasteriser
    makes.)"""
    texels = np.zeros((level_depth(LEVELS), CELLS, CELLS, 4), dtype=np.uint8)
    fine_cells = cell_of(len(points))
    within_fine = np.clip(points - fine_cells, 0.0, 1.0 - 1e-6)
    for level in range(LEVELS):
        side = CELLS >> level
        members_count = len(points) // 8 ** level
        members = np.nonzero(ranks < members_count)[0]
        cell = fine_cells[members] >> level
        assert len(members) == side ** 3
        assert len(np.unique((cell[:, 0] * side + cell[:, 1]) * side + cell[:, 2])) == side ** 3
        within = (fine_cells[members] - (cell << level) + within_fine[members]) / (1 << level)
        z0 = level_depth(level)
        target = np.empty((len(members), 4), dtype=np.uint8)
        target[:, :3] = np.minimum(within * LEVEL_STEPS, LEVEL_STEPS - 1)
        target[:, 3] = np.minimum(ranks[members] * LEVEL_STEPS // members_count,
                                  LEVEL_STEPS - 1)
        texels[z0 + cell[:, 2], cell[:, 1], cell[:, 0]] = target
    return texels


def cache_folder() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "stipple"


def write_cache(path: Path, write: Callable[[Any], None]) -> bool:
    """Write a cache file atomically: ``write(handle)`` fills a temporary file beside ``path``,
    renamed over it once complete, so a process reading the cache never sees half a file.
    False where the cache folder cannot be written (a read-only home: made again next time)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.name}.{os.getpid()}.part")
        with open(temporary, "wb") as handle:
            write(handle)
        os.replace(temporary, path)
        return True
    except OSError:
        return False


def _file_name(kind: str, seed: int) -> str:
    return f"pointset-v{VERSION}-{kind}-{seed}.npz"


POSITION_STEPS = 1 << 16  # a stored position is the offset in its cell in 1/65536 of a cell


def save(path: Path, points: np.ndarray, ranks: np.ndarray) -> None:
    """Write a set compactly: each point's offset in its cell as 16-bit integers (the cell is
    implied by the point's index, ``cell_of``) and the rank indices, compressed."""
    offsets = np.floor((points - cell_of(len(points))) * POSITION_STEPS)
    np.savez_compressed(path, offsets=np.clip(offsets, 0, POSITION_STEPS - 1).astype(np.uint16),
                        ranks=ranks.astype(np.int32))


def load(path) -> tuple[np.ndarray, np.ndarray]:
    """(points, rank indices) of a file ``save`` wrote; ValueError for any other file."""
    with np.load(path) as data:
        offsets, ranks = data["offsets"], data["ranks"].astype(np.int64)
    if offsets.shape != (CELLS ** 3, 3) or ranks.shape != (CELLS ** 3,):
        raise ValueError(f"{path}: not a point set of {CELLS}^3 points")
    return cell_of(len(offsets)) + (offsets.astype(np.float64) + 0.5) / POSITION_STEPS, ranks


@lru_cache(maxsize=4)
def point_set(kind: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(points, rank indices) of set ``kind`` with ``seed``: prebuilt, cached on disk, or
    generated (and then cached, when the cache folder is writable). Points come back as
    stored, whichever way they were found, so a render is the same on first use and after."""
    name = _file_name(kind, seed)
    prebuilt = resources.files("stipple").joinpath("data", name)
    candidates = [prebuilt] if prebuilt.is_file() else []
    cached = cache_folder() / name
    candidates.append(cached)
    for candidate in candidates:
        try:
            with resources.as_file(candidate) as path:
                return load(path)
        except (OSError, ValueError, KeyError):
            pass
    if sys.stderr.isatty() and kind == "blue":
        print(f"stipple: making blue point set {seed} (about a minute, once; then cached in "
              f"{cache_folder()})", file=sys.stderr)
    points, ranks = generate(kind, seed)
    if write_cache(cached, lambda handle: save(handle, points, ranks)):
        return load(cached)
    offsets = np.floor((points - cell_of(len(points))) * POSITION_STEPS)
    offsets = np.clip(offsets, 0, POSITION_STEPS - 1)
    return cell_of(len(points)) + (offsets + 0.5) / POSITION_STEPS, ranks


@lru_cache(maxsize=4)
def point_texels(kind: str, seed: int) -> np.ndarray:
    """The texels of set ``kind`` with ``seed`` (``to_texels``)."""
    return to_texels(*point_set(kind, seed))


def decode(texels: np.ndarray, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The points of level ``level`` as the shader sees them: positions in fine-cell units,
    (n, 3) in (x, y, z) order, and ranks within the level in (0, 1)."""
    side = CELLS >> level
    z0 = level_depth(level)
    grid = texels[z0:z0 + side, :side, :side].astype(np.float64)
    z, y, x = np.meshgrid(np.arange(side), np.arange(side), np.arange(side), indexing="ij")
    corner = np.stack([x, y, z], axis=-1).astype(np.float64)
    points = (corner + (grid[..., :3] + 0.5) / LEVEL_STEPS) * (1 << level)
    ranks = (grid[..., 3] + 0.5) / LEVEL_STEPS
    return points.reshape(-1, 3), ranks.reshape(-1)


def point_texture(ctx, kind: str, seed: int):
    """The set as an RGBA8 3D texture, uploaded once per context."""
    from .gpu.context import context_cache

    cache = context_cache(ctx, "point sets")
    texture = cache.get((kind, seed))
    if texture is None:
        import moderngl

        texture = ctx.texture3d((CELLS, CELLS, level_depth(LEVELS)), 4,
                                point_texels(kind, seed).tobytes(), dtype="f1")
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        cache[(kind, seed)] = texture
    return texture
