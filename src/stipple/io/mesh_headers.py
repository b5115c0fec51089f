"""What a mesh file's header announces, checked before trimesh allocates for it.

PLY, OFF and binary STL give their vertex and face counts up front; a count the file cannot
hold (a flipped bit, a hostile file) would otherwise have trimesh allocate for it, or loop over
it. Formats without counts (OBJ, glTF, ASCII STL) are bounded by their size in memory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from stipple.errors import InputError
from stipple.limits import (MESH_BYTES_PER_FILE_BYTE, check_file_holds, check_memory,
                            check_mesh)

from . import ply_format, stl_format

HEADER_LIMIT = 1 << 16  # a PLY or OFF header longer than this is not one


def check_mesh_file(path: Path, kind: str, max_memory: Any = None) -> None:
    """Refuse, before reading, a file whose header announces more than it or memory holds.
    ``kind`` is the reader's name (``"PLY"``, ``"STL"``, ...). The checks of what trimesh
    reads: stipple's own binary readers check their headers themselves, for what they take."""
    size = path.stat().st_size
    source = str(path)
    with open(path, "rb") as stream:
        head = stream.read(HEADER_LIMIT)
    if kind == "PLY":
        header = ply_format.parse_header(head, source)
        if header is not None:
            ply_format.check_header(header, size, source, max_memory)
    elif kind == "OFF":
        _check_off(head, size, source, max_memory)
    elif kind == "STL" and stl_format.is_binary(head, size):
        stl_format.check_binary(head, size, source, max_memory)
    else:
        check_memory(size * MESH_BYTES_PER_FILE_BYTE, f"a file of {size} bytes", source,
                     max_memory, kind)


def _check_off(head: bytes, size: int, source: str, max_memory: Any) -> None:
    text = head.decode("ascii", errors="replace")
    words = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            words.extend(line.split())
        if len(words) >= 4:
            break
    if not words or not words[0].endswith("OFF"):
        return
    try:
        vertices, faces = int(words[1]), int(words[2])
    except (IndexError, ValueError):
        return  # trimesh reports a header it cannot read
    if vertices < 0 or faces < 0:
        raise InputError(f"{source}: OFF header has a negative count")
    # a vertex line holds at least "0 0 0\n", a face line "3 0 1 2\n"
    check_file_holds(6 * vertices + 8 * faces, size, f"{vertices} vertices and {faces} faces",
                     source, "OFF")
    check_mesh(vertices, faces, source, max_memory, "OFF")
