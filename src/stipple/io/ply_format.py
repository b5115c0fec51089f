"""PLY: the header (its counts checked against the file and memory before anything is read),
and binary triangle meshes read at disk speed.

A binary PLY whose faces are all triangles is read here in chunks straight into float32
vertices and uint32 triangles (and the file's normals, where it has ``nx ny nz``), reporting
its progress in bytes; anything else (ASCII, polygons, lists before the faces) is left to
trimesh, which reads every PLY.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..limits import check_file_holds, check_mesh
from .base import MeshArrays, ReadOptions

HEADER_LIMIT = 1 << 16  # a PLY header longer than this is not one
READ_CHUNK = 1 << 20    # records read per step

# PLY property types: their sizes in a binary file and numpy's name for them.
TYPES = {
    "char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1",
    "short": "i2", "ushort": "u2", "int16": "i2", "uint16": "u2",
    "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4", "float": "f4", "float32": "f4",
    "double": "f8", "float64": "f8",
}
_ENDIAN = {"binary_little_endian": "<", "binary_big_endian": ">"}
_INDEX_NAMES = ("vertex_indices", "vertex_index")


@dataclass
class Element:
    name: str
    count: int
    properties: list[tuple[str, str, str | None]] = field(default_factory=list)
    # (name, type, list count type or None)

    @property
    def fixed_bytes(self) -> int:
        """Bytes of one record, lists counted by their length field alone (a lower bound)."""
        return sum(_size(count if count else kind) for _n, kind, count in self.properties)

    @property
    def has_lists(self) -> bool:
        return any(count is not None for _n, _k, count in self.properties)


@dataclass
class Header:
    encoding: str
    elements: list[Element]
    body_offset: int  # bytes from the start of the file to the first record


def _size(kind: str) -> int:
    return int(TYPES[kind][1]) if kind in TYPES else 1


def parse_header(head: bytes, source: str) -> Header | None:
    """The header at the start of ``head``, or None where it is not a PLY header (trimesh
    then says what is wrong). Counts that are not numbers, or negative, are refused."""
    end = re.search(rb"end_header\r?\n", head)
    if not head.startswith(b"ply") or end is None:
        return None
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
            elements.append(Element(words[1], count))
        elif words[0] == "property" and elements and len(words) >= 3:
            if words[1] == "list" and len(words) >= 5:
                elements[-1].properties.append((words[4], words[3], words[2]))
            else:
                elements[-1].properties.append((words[2], words[1], None))
    return Header(encoding, elements, end.end())


def check_header(header: Header, size: int, source: str, max_memory: Any,
                 lean: bool = False) -> None:
    """Refuse a header that announces more than the file holds, or than memory would take to
    load and draw (``lean``: read here, not through trimesh)."""
    body = size - header.body_offset
    if header.encoding == "ascii":  # each value at least one digit and one separator
        need = sum(e.count * max(len(e.properties), 1) * 2 for e in header.elements)
    else:
        need = sum(e.count * e.fixed_bytes for e in header.elements)
    what = ", ".join(f"{e.count} {e.name}" for e in header.elements)
    check_file_holds(need, body, what, source, "PLY")
    counts = {e.name: e.count for e in header.elements}
    check_mesh(counts.get("vertex", 0), counts.get("face", 0), source, max_memory, "PLY",
               lean=lean)


def _fast_layout(header: Header):
    """For a binary file of triangles this module can read: the numpy record types of the
    vertex and face elements and their byte offsets; else None."""
    endian = _ENDIAN.get(header.encoding)
    names = [e.name for e in header.elements]
    if endian is None or "vertex" not in names or "face" not in names:
        return None
    offset, layout = header.body_offset, {}
    for element in header.elements:
        if element.name == "face":
            lists = [p for p in element.properties if p[2] is not None]
            if len(lists) != 1 or lists[0][0] not in _INDEX_NAMES:
                return None
            fields = []
            for name, kind, count in element.properties:
                if kind not in TYPES or (count is not None and count not in TYPES):
                    return None
                if count is not None:  # a triangle: its length, then three indices
                    fields += [("count", endian + TYPES[count]),
                               ("indices", endian + TYPES[kind], (3,))]
                else:
                    fields.append((f"_{len(fields)}", endian + TYPES[kind]))
            dtype = np.dtype(fields)
        else:
            if element.has_lists:
                if "face" not in layout:
                    return None  # records of unknown length before the faces
                continue
            if any(kind not in TYPES for _n, kind, _c in element.properties):
                return None
            unique = {n for n, _k, _c in element.properties}
            if len(unique) != len(element.properties):
                return None
            dtype = np.dtype([(name, endian + TYPES[kind])
                              for name, kind, _c in element.properties])
        if element.name in ("vertex", "face") and element.name not in layout:
            layout[element.name] = (dtype, offset, element.count)
        offset += element.count * dtype.itemsize
    vertex_fields = layout["vertex"][0].names
    if not {"x", "y", "z"} <= set(vertex_fields):
        return None
    return layout


def _read_records(stream, dtype: np.dtype, offset: int, count: int, take, source: str,
                  progress, done: list[int], total: int) -> bool:
    """Read ``count`` records from ``offset`` in chunks (into one buffer, reused), handing
    each to ``take(start, records)``; False as soon as ``take`` returns False (a layout the
    fast path cannot use)."""
    stream.seek(offset)
    buffer = np.empty(min(READ_CHUNK, count), dtype=dtype)
    for start in range(0, count, READ_CHUNK):
        records = buffer[:min(READ_CHUNK, count - start)]
        got = stream.readinto(memoryview(records).cast("B"))
        if got != records.nbytes:
            raise InputError(f"cannot read {source}: corrupt or truncated PLY file (it ends "
                             f"inside its records)")
        if take(start, records) is False:
            return False
        done[0] += got
        if progress is not None:
            progress(done[0], total)
    return True


def read_ply(path: Path, options: ReadOptions = ReadOptions()) -> MeshArrays | None:
    """A binary triangle PLY as ``MeshArrays``; None for a PLY that trimesh should read."""
    source = str(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as stream:
            header = parse_header(stream.read(HEADER_LIMIT), source)
            layout = _fast_layout(header) if header is not None else None
            if layout is None:
                return None  # not ours: trimesh reads it (its own checks first)
            check_header(header, size, source, options.max_memory, lean=True)
            vertex_dtype, vertex_at, vertex_count = layout["vertex"]
            face_dtype, face_at, face_count = layout["face"]
            names = vertex_dtype.names
            # doubles stay doubles until they are placed in the unit cube: a scan in map
            # coordinates (hundreds of kilometres) would lose its millimetres in float32
            precision = (np.float64 if any(vertex_dtype[n].itemsize > 4 for n in "xyz")
                         else np.float32)
            vertices = np.empty((vertex_count, 3), dtype=precision)
            has_normals = {"nx", "ny", "nz"} <= set(names)
            # records of x, y, z alone in the machine's byte order are the vertices as they are
            xyz_only = (names == ("x", "y", "z") and all(
                vertex_dtype[n] == np.dtype(precision) for n in names))
            normals = np.empty((vertex_count, 3), dtype=np.float32) if has_normals else None
            faces = np.empty((face_count, 3), dtype=np.uint32)
            total = vertex_count * vertex_dtype.itemsize + face_count * face_dtype.itemsize
            done = [0]

            def take_vertices(start, records):
                rows = slice(start, start + len(records))
                if xyz_only:
                    vertices[rows] = records.view(vertices.dtype).reshape(-1, 3)
                else:
                    for axis, name in enumerate("xyz"):
                        vertices[rows, axis] = records[name]
                if normals is not None:
                    for axis, name in enumerate(("nx", "ny", "nz")):
                        normals[rows, axis] = records[name]

            def take_faces(start, records):
                if (records["count"] != 3).any():
                    return False  # polygons: trimesh triangulates them
                faces[start:start + len(records)] = records["indices"]
                return True

            # the faces first: a polygon among them hands the file to trimesh at once
            if not _read_records(stream, face_dtype, face_at, face_count, take_faces, source,
                                 options.progress, done, total):
                return None
            with np.errstate(all="ignore"):  # normals beyond float32 become inf: ignored
                _read_records(stream, vertex_dtype, vertex_at, vertex_count, take_vertices,
                              source, options.progress, done, total)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    return MeshArrays(vertices, faces, normals, source)
