"""The order the surface pass draws triangles in: grouped once into cells of a grid over the
mesh, uploaded once in that grouping, and the cells drawn nearest first for each view.

Early depth testing rejects a hidden fragment before it is shaded only when whatever hides it
was drawn first, so drawing near triangles first shades a covered pixel about once instead of
once per layer of the mesh. Sorting the triangles themselves for every view would rewrite the
whole index buffer on each camera change; instead the triangles are sorted once by cell (a
stable sort on 16-bit keys, so within a cell the file's order and its vertex locality are
kept), and a view only orders the cells (a few thousand at most) and issues one draw per run
of cells that lie next to each other in the buffer.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..io.mesh_arrays import CHUNK, bounds, spans

# About this many triangles per cell, and at most this many cells a side: a cell is a draw
# call on the busiest views, and a few thousand draws cost a few milliseconds.
TRIANGLES_PER_CELL = 4096
MAX_CELLS_PER_SIDE = 16
SORT_CHUNK = 1 << 20  # triangles sorted per step while uploading (a write per cell each)


def cells_per_side(triangles: int) -> int:
    return int(min(MAX_CELLS_PER_SIDE,
                   max(1, round((triangles / TRIANGLES_PER_CELL) ** (1 / 3)))))


class CellOrder:
    """Triangles grouped by the grid cell holding their first corner: ``starts[c]`` is cell c's
    first triangle in the uploaded order (``starts[-1]`` the triangle count)."""

    def __init__(self, starts: np.ndarray, centres: np.ndarray, side: int):
        self.starts = starts
        self.side = side
        self.cells = np.flatnonzero(np.diff(starts))  # the cells holding triangles
        self.centres = centres[self.cells]
        self._runs_for: tuple[bytes, list[tuple[int, int]]] | None = None

    @property
    def cell_count(self) -> int:
        return int(len(self.cells))

    def nearest_first(self, model_view: np.ndarray) -> np.ndarray:
        """The non-empty cells, nearest the camera first (by the view depth of their centre)."""
        depth = -(self.centres @ model_view[2, :3] + model_view[2, 3])
        return self.cells[np.argsort(depth, kind="stable")]

    def runs(self, model_view: np.ndarray) -> list[tuple[int, int]]:
        """(first triangle, triangle count) draws for the view, nearest cells first; cells
        that follow each other in the buffer are joined into one draw. Made once per view."""
        key = np.ascontiguousarray(model_view, dtype=np.float64).tobytes()
        if self._runs_for is not None and self._runs_for[0] == key:
            return self._runs_for[1]
        order = self.nearest_first(model_view)
        first, end = self.starts[order], self.starts[order + 1]
        # a new draw wherever a cell does not start where the previous one ended
        breaks = np.flatnonzero(first[1:] != end[:-1]) + 1
        run_first = first[np.concatenate([[0], breaks])]
        run_end = end[np.concatenate([breaks - 1, [len(order) - 1]])]
        runs = [(int(a), int(b - a)) for a, b in zip(run_first, run_end)]
        self._runs_for = (key, runs)
        return runs


def group_by_cell(positions: np.ndarray, indices: np.ndarray,
                  write: Callable[[int, np.ndarray], None]) -> CellOrder:
    """Sort the triangles by cell and hand the sorted index rows to ``write(first_triangle,
    rows)`` piece by piece (the GPU buffer takes them in place, so no sorted copy of the whole
    index array is made). Peak memory: two bytes per triangle and one sorted chunk."""
    count = len(indices)
    side = cells_per_side(count)
    lo, hi = bounds(positions)
    size = np.where(hi > lo, (hi - lo) / side, 1.0)
    keys = np.empty(count, dtype=np.uint16)
    counts = np.zeros(side ** 3, dtype=np.int64)
    scale = (1.0 / size).astype(np.float32)
    offset = lo.astype(np.float32)
    for rows in spans(count):
        # a triangle is small beside a cell: its first corner says which cell it is in
        corner = positions[indices[rows, 0]]
        corner -= offset
        corner *= scale
        cell = np.clip(corner.astype(np.int32), 0, side - 1)
        key = cell[:, 0] + side * (cell[:, 1] + side * cell[:, 2])
        keys[rows] = key
        counts += np.bincount(key, minlength=side ** 3)  # per chunk: bincount widens to int64
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    cursor = starts[:-1].copy()
    for rows in spans(count, SORT_CHUNK):
        chunk_keys = keys[rows]
        order = np.argsort(chunk_keys, kind="stable")  # radix sort of 16-bit keys
        ordered = indices[rows][order]
        chunk_counts = np.bincount(chunk_keys, minlength=side ** 3)
        chunk_starts = np.concatenate([[0], np.cumsum(chunk_counts)])
        for cell in np.flatnonzero(chunk_counts):
            write(int(cursor[cell]), ordered[chunk_starts[cell]:chunk_starts[cell + 1]])
            cursor[cell] += chunk_counts[cell]
    grid = np.stack(np.meshgrid(*(np.arange(side),) * 3, indexing="ij"), axis=-1)
    # cell id = x + side * (y + side * z): the grid's last axis fastest
    ijk = grid.transpose(2, 1, 0, 3).reshape(-1, 3)
    centres = lo + (ijk + 0.5) * size
    return CellOrder(starts, centres, side)
