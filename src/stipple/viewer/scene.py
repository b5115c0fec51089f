"""The scene format the viewer reads: a mesh or a prepared volume as one binary buffer.

Layout: the 4 bytes ``STPL``, a little-endian uint32 header length, a UTF-8 JSON header padded
with spaces to a multiple of 8 bytes, then the arrays, each at a multiple of 8 bytes from the
start of the data. The header names each array's dtype, shape, offset and byte length, and
carries the scalars (bounding sphere, value range, placement). Meshes and volumes arrive in
the page exactly as the Python loaders made them, so every format the CLI reads can be viewed.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.mesh import MESH_SUFFIXES, MeshData, load_mesh

MAGIC = b"STPL"
FORMAT_VERSION = 1
# Volumes are sent at most this many voxels a side (larger ones are downsampled with a
# warning): two 16-bit copies of 256^3 are 64 MiB for the page to hold.
VIEWER_MAX_VOXELS = 256
_DTYPES = {"float32": "<f4", "uint32": "<u4", "uint16": "<u2", "uint8": "u1"}


def encode(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> bytes:
    """``header`` (JSON values) and named arrays as one buffer."""
    chunks, table, offset = [], {}, 0
    for name, array in arrays.items():
        dtype = np.dtype(array.dtype).name
        if dtype not in _DTYPES:
            raise ValueError(f"array {name}: dtype {dtype} is not part of the scene format")
        raw = np.ascontiguousarray(array, dtype=_DTYPES[dtype]).tobytes()
        table[name] = {"dtype": dtype, "shape": list(array.shape), "offset": offset,
                       "bytes": len(raw)}
        padding = (-len(raw)) % 8
        chunks.append(raw + b"\0" * padding)
        offset += len(raw) + padding
    text = json.dumps({"format": FORMAT_VERSION, **header, "arrays": table}).encode("utf-8")
    text += b" " * ((-len(text)) % 8)
    return MAGIC + struct.pack("<I", len(text)) + text + b"".join(chunks)


def decode(buffer: bytes) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The header and arrays of a buffer made by ``encode``."""
    if buffer[:4] != MAGIC:
        raise ValueError("not a stipple scene buffer")
    (length,) = struct.unpack("<I", buffer[4:8])
    header = json.loads(buffer[8:8 + length].decode("utf-8"))
    start = 8 + length
    arrays = {}
    for name, entry in header.pop("arrays").items():
        at = start + entry["offset"]
        arrays[name] = np.frombuffer(buffer[at:at + entry["bytes"]],
                                     dtype=_DTYPES[entry["dtype"]]).reshape(entry["shape"])
    return header, arrays


def encode_mesh(mesh: MeshData, name: str) -> bytes:
    return encode({"kind": "mesh", "name": name, "centre": [float(v) for v in mesh.centre],
                   "radius": float(mesh.radius), "encloses": bool(mesh.encloses)},
                  {"positions": mesh.positions.astype(np.float32),
                   "normals": mesh.normals.astype(np.float32),
                   "indices": mesh.indices.astype(np.uint32)})


def encode_volume(field, name: str) -> bytes:
    """A ``stipple.volume.ScalarField``: its 16-bit texels and where they lie. The page makes
    the brick grid, the blurred copy for normals and the scalar mapping itself, as it does for
    an NRRD file dropped on it."""
    return encode({"kind": "volume", "name": name,
                   "value_range": [float(field.value_lo), float(field.value_hi)],
                   "spacing": [float(v) for v in field.spacing],
                   "tex_to_object": [float(v) for v in np.asarray(field.tex_to_object).ravel()],
                   "downsampled": [int(v) for v in field.downsampled]},
                  {"texels": np.ascontiguousarray(field.texels, dtype=np.uint16)})


def is_mesh_path(path: Path) -> bool:
    return path.suffix.lower() in MESH_SUFFIXES


def load_scene(path: Path, **volume_options: Any) -> bytes:
    """Read ``path`` with the Python loaders (a mesh by its suffix, otherwise a volume in any
    format ``stipple volume`` reads) into a scene buffer. Raises the loaders' InputError and
    UsageError, so a bad file fails before anything is served."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"file not found: {path}")
    if is_mesh_path(path):
        return encode_mesh(load_mesh(path), path.name)
    from ..volume import as_volume, prepare_field

    volume = as_volume(path, **volume_options)
    return encode_volume(prepare_field(volume, max_size=VIEWER_MAX_VOXELS), path.name)


def bunny_scene() -> bytes:
    from ..io.mesh import bunny

    return encode_mesh(bunny(), "built-in bunny")


# The noise textures a static page ships (the default seed, both kinds): the larger ones and
# other seeds come from ``stipple view``, which computes them with ``stipple.noise``.
SHIPPED_NOISE = tuple((kind, res, 0) for kind in ("white", "blue") for res in (8, 16, 32, 64, 128))


def noise_name(kind: str, res: int, seed: int) -> str:
    """The file name of one noise texture, shipped (``data/``) and served (``api/``) alike."""
    return f"noise-{kind}-{res}-{seed}.stpl"


def encode_noise(res: int, seed: int, kind: str = "white") -> bytes:
    """The noise texture of ``kind``, ``res`` and ``seed`` (8-bit levels, [z, y, x]) and the CDF
    table that corrects its linear filtering: the very bytes the Python renderer uploads, since
    the page must draw the same dots and must not make its own random numbers."""
    from ..noise import linear_filter_cdf, noise_levels

    return encode({"kind": "noise", "noise": kind, "res": int(res), "seed": int(seed)},
                  {"levels": noise_levels(res, seed, kind),
                   "cdf": linear_filter_cdf(res, seed, kind=kind)})


# Round dots of the default seed, both kinds of point set, for a static page; other seeds come
# from ``stipple view``.
SHIPPED_POINT_SETS = (("blue", 0), ("white", 0))


def points_name(kind: str, seed: int) -> str:
    return f"points-{kind}-{seed}.stpl"


def encode_points(kind: str, seed: int) -> bytes:
    """The point set round dots are drawn at (``stipple.pointset``), as the RGBA8 texels
    [z, y, x, 4] that ``pointset.point_texture`` uploads."""
    from ..pointset import CELLS, LEVELS, point_texels

    return encode({"kind": "points", "noise": kind, "seed": int(seed), "cells": CELLS,
                   "levels": LEVELS}, {"texels": point_texels(kind, seed)})


def encode_dot_table(kind: str, seed: int, dot_pixels: float) -> bytes:
    """The tone calibration of point set ``kind``/``seed`` measured for dots of ``dot_pixels``,
    one of ``calibration.SIZES`` ([phase and tilt, cover] float32, ``measured_table``); the
    page interpolates between two of them as ``calibration.density_table`` does. Measuring a
    table that is neither shipped nor cached draws through the GL context: call it on the
    thread that owns it."""
    from ..calibration import SIZES, measured_table

    if float(dot_pixels) not in SIZES:
        raise ValueError(f"no calibration is measured for {dot_pixels:g}-pixel dots")
    table = np.ascontiguousarray(measured_table(kind, seed, float(dot_pixels)), dtype=np.float32)
    return encode({"kind": "dot-table", "noise": kind, "seed": int(seed),
                   "dot_pixels": float(dot_pixels)}, {"table": table})


def dot_table_name(kind: str, seed: int, dot_pixels: float) -> str:
    """The file name of one calibration table, shipped and served alike."""
    return f"dot-table-{kind}-{seed}-d{dot_pixels:g}.stpl"
