"""What every reader shares: the ``Volume`` they all return, what a caller asks of a read
(``ReadOptions``), and the wording of a library's exception in a one-line error.

Format modules import from here and from nowhere else in ``stipple.io``, so they never import
each other or the dispatch that picks them (``stipple.io.formats``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


@dataclass
class Volume:
    """A 3D scalar grid placed in patient space.

    ``data`` is indexed ``[z, y, x]`` and C-contiguous, in native byte order, with the file's own
    dtype (after DICOM rescaling: float32 or an integer type wide enough for the rescaled range).
    ``spacing`` is the voxel size along (x, y, z) in mm. ``direction[:, i]`` is the unit LPS
    vector of index axis i (0 = x, the fastest axis), so a voxel's position is
    ``origin + direction @ (spacing * (x, y, z))``; see :attr:`index_to_lps`.
    """

    data: np.ndarray
    spacing: tuple[float, float, float]
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: np.ndarray = field(default_factory=lambda: np.eye(3))
    source: str = ""

    @property
    def shape_xyz(self) -> tuple[int, int, int]:
        nz, ny, nx = self.data.shape
        return (nx, ny, nz)

    def physical_extent(self) -> np.ndarray:
        """Size of the grid along its own x, y, z axes in mm (voxel count times voxel size)."""
        return np.asarray(self.shape_xyz, dtype=np.float64) * np.asarray(self.spacing)

    @property
    def index_to_lps(self) -> np.ndarray:
        """4x4 matrix taking homogeneous voxel indices (x, y, z, 1) to LPS millimetres."""
        matrix = np.eye(4)
        matrix[:3, :3] = np.asarray(self.direction, dtype=np.float64) * np.asarray(self.spacing)
        matrix[:3, 3] = self.origin
        return matrix


@dataclass(frozen=True)
class MeshArrays:
    """A triangle mesh as a reader of its own (binary PLY, binary STL) returns it: the file's
    vertices (float32 or float64, (V, 3)) and triangles ((F, 3) integers), and its vertex
    normals where it has them."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    source: str = ""


@dataclass(frozen=True)
class ReadOptions:
    """What the caller says about a file beyond its path: a raw file's grid (``shape`` x, y, z,
    ``dtype``, ``endian``), the DICOM ``series`` to draw, and ``max_memory``, the bytes a read
    (and the render after it) may take, checked against what the header announces before
    anything is allocated (``stipple.limits``); ``progress``, where given, is told
    ``progress(done, total)`` as a reader that can say how far it is goes (bytes read)."""

    shape: Any = None
    dtype: Any = None
    endian: str = "little"
    series: str | None = None
    max_memory: int | None = None
    progress: Callable[[float, float], None] | None = None


def one_line(exc: BaseException) -> str:
    """A library exception as one line of text, for wrapping into a user-facing error."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__
