"""Resource limits, checked before anything is allocated: what a file's header announces (its
vertices, faces or voxels) must fit in the file and in memory.

In the manner of Pillow's decompression-bomb guard: a header is only a claim, and a few bytes
can claim a billion voxels. Every reader turns the header into a byte count first and asks
``check_file_holds`` (can the file hold that much?) and ``check_memory`` (would loading and
drawing it fit in memory?), so a hostile or corrupt file gets a one-line error (exit 3) instead
of a MemoryError, a swapping machine or a process killed by the kernel.

The memory budget is ``MEMORY_SHARE`` of the memory the system reports available
(``MemAvailable``), or what the caller gives: ``--max-memory 4G`` on the command line,
``max_memory="4G"`` (or a byte count) in the API.
"""

from __future__ import annotations

import math
import os
import re
from typing import Any

from .errors import InputError, UsageError

MEMORY_SHARE = 0.8  # of the available memory, leaving room for the rest of the process
FALLBACK_BUDGET = 4 << 30  # where the system does not say what is available

# Bytes a drawn volume needs per voxel beyond its own data: the driver's 16-bit textures of the
# texels and of the blurred copy normals come from (on llvmpipe, in main memory). Both are made
# from the data a slab of planes at a time, and a large volume uploads only the bricks that
# hold what is drawn (stipple.volume.bricks), so this is the most it takes.
VOLUME_DRAW_BYTES_PER_VOXEL = 2 + 2
# A mesh through trimesh and the renderer: float64 vertices, normals and their merged copies,
# float32 positions and normals for the GPU, and the driver's buffers; int64 faces likewise.
MESH_BYTES_PER_VERTEX = 256
MESH_BYTES_PER_FACE = 160
# A mesh read by stipple's own binary PLY and STL readers (``lean``): the file's float32
# vertices, the unit-cube positions, normals and the sort keys that merge corners while they
# are made, the driver's float32 buffers; the uint32 triangles, their copy in the driver and
# what the driver queues while it draws (see ``stipple.io.mesh_arrays``).
LEAN_MESH_BYTES_PER_VERTEX = 112
LEAN_MESH_BYTES_PER_FACE = 48
# A mesh file whose counts the header does not give (OBJ, glTF, ASCII STL) becomes in memory
# at most about this many times its size (an OBJ vertex line of ~30 bytes -> ~256 bytes).
MESH_BYTES_PER_FILE_BYTE = 24

_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*([kmgt]?)(i?b)?\s*$", re.IGNORECASE)
_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def parse_memory(value: Any, what: str = "--max-memory") -> int:
    """``"512M"``, ``"4G"``, ``"1.5GiB"`` or a byte count, to bytes (binary units)."""
    if isinstance(value, bool):
        raise UsageError(f"{what} must be a size such as 512M or 4G, got {value!r}")
    if isinstance(value, (int, float)):
        number, unit = float(value), ""
    else:
        match = _SIZE.match(str(value))
        if not match:
            raise UsageError(f"{what} must be a size such as 512M or 4G, got {value!r}")
        number, unit = float(match.group(1)), match.group(2).lower()
    size = number * _UNITS[unit]
    if not math.isfinite(size) or size < 1 << 20:
        raise UsageError(f"{what} must be at least 1M, got {value!r}")
    return int(size)


def available_memory() -> int | None:
    """The memory the system could give this process now, in bytes (None where unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def memory_budget(max_memory: Any = None) -> int:
    """The bytes a load and its render may take: ``max_memory`` when given, else a share of
    the available memory."""
    if max_memory is not None:
        return parse_memory(max_memory)
    available = available_memory()
    return int(available * MEMORY_SHARE) if available else FALLBACK_BUDGET


def format_bytes(count: float) -> str:
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if count >= size:
            return f"{count / size:.1f} {unit}"
    return f"{int(count)} bytes"


def _where(source: str, kind: str) -> str:
    return f"{source}: cannot read {kind}:" if kind else f"{source}:"


def check_memory(need: float, what: str, source: str, max_memory: Any = None,
                 kind: str = "") -> None:
    """Refuse, before allocating, a load that would take more than the budget. ``kind``
    names the format in the message ("cannot read NRRD: ...")."""
    budget = memory_budget(max_memory)
    if need > budget:
        limit = ("--max-memory" if max_memory is not None
                 else "the memory available; --max-memory to change it")
        raise InputError(f"{_where(source, kind)} {what} would take {format_bytes(need)} to load and "
                         f"draw, more than the {format_bytes(budget)} allowed ({limit})")


def check_file_holds(need: float, have: int, what: str, source: str, kind: str = "") -> None:
    """Refuse a header that announces more data than the file holds."""
    if need > have:
        raise InputError(f"{_where(source, kind)} the header announces {what}, which needs at least "
                         f"{format_bytes(need)}, but the file holds {format_bytes(have)}: "
                         "corrupt or truncated")


def voxel_count(shape: Any) -> int:
    return math.prod(int(n) for n in shape)


def check_volume(shape: Any, itemsize: int, source: str, max_memory: Any = None,
                 file_bytes: int | None = None, kind: str = "") -> None:
    """A volume of ``shape`` voxels of ``itemsize`` bytes: in the file (where it is stored
    uncompressed, ``file_bytes``) and in memory, with what drawing it adds."""
    voxels = voxel_count(shape)
    grid = "x".join(str(int(n)) for n in shape)
    if file_bytes is not None:
        check_file_holds(voxels * itemsize, file_bytes, f"{grid} voxels", source, kind)
    check_memory(voxels * (itemsize + VOLUME_DRAW_BYTES_PER_VOXEL), f"{grid} voxels", source,
                 max_memory, kind)


def check_mesh(vertices: int, faces: int, source: str, max_memory: Any = None,
               kind: str = "", lean: bool = False) -> None:
    """``lean``: read by stipple's own readers (binary PLY and STL), not through trimesh;
    ``kind`` names the format in the message."""
    per_vertex, per_face = ((LEAN_MESH_BYTES_PER_VERTEX, LEAN_MESH_BYTES_PER_FACE) if lean
                            else (MESH_BYTES_PER_VERTEX, MESH_BYTES_PER_FACE))
    check_memory(vertices * per_vertex + faces * per_face,
                 f"{vertices} vertices and {faces} faces", source, max_memory, kind)
