"""STL: binary files read at disk speed, their triangle count checked first.

A binary STL is an 80-byte header, a little-endian uint32 triangle count and 50 bytes per
triangle (a facet normal, three float32 corners, two attribute bytes). Its corners are read in
chunks straight into float32 vertices, three per triangle (the mesh's preparation merges the
ones that coincide), reporting progress in bytes. ASCII STL is left to trimesh.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..limits import check_file_holds, check_mesh
from .base import MeshArrays, ReadOptions

HEADER_BYTES = 84
RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
READ_CHUNK = 1 << 20  # triangles read per step


def is_binary(head: bytes, size: int) -> bool:
    """ASCII STL starts with "solid"; so do some binary ones, whose size then gives them away."""
    if size < HEADER_BYTES:
        return False
    if not head.lstrip().startswith(b"solid"):
        return True
    return HEADER_BYTES + RECORD.itemsize * triangle_count(head) == size


def triangle_count(head: bytes) -> int:
    return int.from_bytes(head[80:84], "little")


def check_binary(head: bytes, size: int, source: str, max_memory: Any,
                 lean: bool = False) -> int:
    """The triangle count, once the file is known to hold that many and memory to take them."""
    triangles = triangle_count(head)
    check_file_holds(HEADER_BYTES + RECORD.itemsize * triangles, size,
                     f"{triangles} triangles", source, "STL")
    check_mesh(3 * triangles, triangles, source, max_memory, "STL", lean=lean)
    return triangles


def read_stl(path: Path, options: ReadOptions = ReadOptions()) -> MeshArrays | None:
    """A binary STL as ``MeshArrays``; None for an ASCII one (trimesh reads it)."""
    source = str(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as stream:
            head = stream.read(HEADER_BYTES)
            if not is_binary(head, size):
                return None
            count = check_binary(head, size, source, options.max_memory, lean=True)
            if count == 0:
                raise InputError(f"{source}: the mesh is empty (no triangles)")
            if 3 * count >= 1 << 32:
                raise InputError(f"{source}: {count} triangles are more corners than 32-bit "
                                 "indices can number")
            vertices = np.empty((3 * count, 3), dtype=np.float32)
            buffer = np.empty(min(READ_CHUNK, count), dtype=RECORD)  # reused: no page faults
            for start in range(0, count, READ_CHUNK):
                records = buffer[:min(READ_CHUNK, count - start)]
                got = stream.readinto(memoryview(records).cast("B"))
                if got != records.nbytes:
                    raise InputError(f"cannot read {source}: corrupt or truncated STL file "
                                     "(it ends inside its triangles)")
                # nine floats a record, in one strided copy (reshaping the corners to
                # (-1, 3) first would copy them once more)
                vertices[3 * start:3 * (start + len(records))].reshape(-1, 9)[...] = (
                    records["corners"].reshape(-1, 9))
                if options.progress is not None:
                    options.progress(HEADER_BYTES + (start + len(records)) * RECORD.itemsize,
                                     size)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    faces = np.arange(3 * count, dtype=np.uint32).reshape(-1, 3)
    return MeshArrays(vertices, faces, None, source)
