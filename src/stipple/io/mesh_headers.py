"""What a mesh file's header announces, checked before trimesh allocates for it.

PLY, OFF and binary STL give their vertex and face counts up front; a count the file cannot
hold (a flipped bit, a hostile file) would otherwise have trimesh allocate for it, or loop over
it. Formats without counts (OBJ, glTF, ASCII STL) are bounded by their size in memory.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from stipple.errors import InputError
from stipple.limits import (MESH_BYTES_PER_FILE_BYTE, check_file_holds, check_memory,
                            check_mesh)

HEADER_LIMIT = 1 << 16  # a PLY or OFF header longer than this is not one

# PLY property types and their sizes in a binary file.
_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}


def check_mesh_file(path: Path, kind: str, max_memory: Any = None) -> None:
    """Refuse, before reading, a file whose header announces more than it or memory holds.
    ``kind`` is the reader's name (``"PLY"``, ``"STL"``, ...)."""
    size = path.stat().st_size
    source = str(path)
    with open(path, "rb") as stream:
        head = stream.read(HEADER_LIMIT)
    if kind == "PLY":
        _check_ply(head, size, source, max_memory)
    elif kind == "OFF":
        _check_off(head, size, source, max_memory)
    elif kind == "STL" and _is_binary_stl(head, size):
        triangles = int.from_bytes(head[80:84], "little")
        check_file_holds(84 + 50 * triangles, size, f"{triangles} triangles", source)
        check_mesh(3 * triangles, triangles, source, max_memory)
    else:
        check_memory(size * MESH_BYTES_PER_FILE_BYTE, f"a {kind} file of {size} bytes", source,
                     max_memory)


def _is_binary_stl(head: bytes, size: int) -> bool:
    # ASCII STL starts with "solid"; so do some binary ones, whose size then gives them away
    if size < 84:
        return False
    if not head.lstrip().startswith(b"solid"):
        return True
    return 84 + 50 * int.from_bytes(head[80:84], "little") == size


def _check_ply(head: bytes, size: int, source: str, max_memory: Any) -> None:
    end = re.search(rb"end_header\r?\n", head)
    if not head.startswith(b"ply") or end is None:
        return  # not a PLY header trimesh can read: it says so itself
    lines = head[:end.start()].decode("ascii", errors="replace").splitlines()
    encoding, elements = "ascii", []
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            encoding = words[1]
        elif words[0] == "element" and len(words) >= 3:
            try:
                count = int(words[2])
            except ValueError:
                raise InputError(f"{source}: PLY element {words[1]!r} has no count "
                                 f"({words[2]!r})") from None
            if count < 0:
                raise InputError(f"{source}: PLY element {words[1]!r} has a negative count")
            elements.append([words[1], count, 0, 0])  # name, count, fixed bytes, properties
        elif words[0] == "property" and elements and len(words) >= 3:
            element = elements[-1]
            element[3] += 1
            if words[1] == "list" and len(words) >= 5:
                element[2] += _PLY_SIZES.get(words[2], 1)  # the list's length, at least
            else:
                element[2] += _PLY_SIZES.get(words[1], 1)
    body = size - end.end()
    if encoding == "ascii":  # each value at least one digit and one separator
        need = sum(count * max(properties, 1) * 2 for _n, count, _b, properties in elements)
    else:
        need = sum(count * fixed for _n, count, fixed, _p in elements)
    what = ", ".join(f"{count} {name}" for name, count, _b, _p in elements)
    check_file_holds(need, body, what, source)
    counts = {name: count for name, count, _b, _p in elements}
    check_mesh(counts.get("vertex", 0), counts.get("face", 0), source, max_memory)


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
                     source)
    check_mesh(vertices, faces, source, max_memory)
