"""Headerless raw voxel files: the caller supplies grid size, voxel type and byte order.

The file must hold exactly X*Y*Z voxels, x fastest, then y, then z, with no header or padding;
an exact size match is the only check available that the options describe the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from stipple.errors import InputError, UsageError
from stipple.io.base import ReadOptions, Volume, one_line
from stipple.limits import check_volume

RAW_DTYPES = ("uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64")

# When no --dtype is given: the type of most raw volume collections (CT/MR demo data sets).
DEFAULT_RAW_DTYPE = "uint8"


def read_raw(path: Path, options: ReadOptions) -> Volume:
    source = str(path)
    shape, dtype, endian = options.shape, options.dtype, options.endian
    if shape is None:
        raise UsageError(
            f"{source}: raw voxel data has no header; give its grid size with --shape X,Y,Z"
        )
    nx, ny, nz = _checked_shape(shape, source)
    voxel_type = _checked_dtype(DEFAULT_RAW_DTYPE if dtype is None else dtype, source)
    file_type = voxel_type.newbyteorder("<" if endian == "little" else ">")

    voxels = nx * ny * nz
    expected = voxels * file_type.itemsize
    try:
        actual = path.stat().st_size
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {one_line(exc)}") from exc
    if actual != expected:
        raise InputError(
            f"{source}: {_size_mismatch(actual, expected, voxels, nx, ny, nz, voxel_type)}"
        )

    check_volume((nx, ny, nz), voxel_type.itemsize, source, options.max_memory,
                 kind="raw data")
    try:
        flat = np.fromfile(path, dtype=file_type, count=voxels)
    except (OSError, ValueError) as exc:
        raise InputError(f"{source}: cannot read raw data: {one_line(exc)}") from exc
    if flat.size != voxels:  # the file shrank between stat and read
        raise InputError(f"{source}: raw data is truncated ({flat.size} of {voxels} voxels read)")
    # x fastest in the file is exactly C order for an array indexed [z, y, x].
    return Volume(data=flat.reshape(nz, ny, nx), spacing=(1.0, 1.0, 1.0), source=source)


def _checked_shape(shape: Any, source: str) -> tuple[int, int, int]:
    try:
        sizes = [int(n) for n in shape]
        exact = all(float(n) == int(n) for n in shape)
    except (TypeError, ValueError):
        sizes, exact = [], False
    if len(sizes) != 3 or not exact or min(sizes) <= 0:
        raise UsageError(
            f"{source}: --shape must be three positive whole numbers X,Y,Z, got {shape!r}"
        )
    return sizes[0], sizes[1], sizes[2]


def _checked_dtype(dtype: str | np.dtype[Any], source: str) -> np.dtype[Any]:
    try:
        name = np.dtype(dtype).name
    except TypeError:
        name = str(dtype)
    if name not in RAW_DTYPES:
        raise UsageError(
            f"{source}: unknown voxel type {str(dtype)!r} for --dtype "
            f"(known: {', '.join(RAW_DTYPES)})"
        )
    return np.dtype(name)


def _size_mismatch(
    actual: int, expected: int, voxels: int, nx: int, ny: int, nz: int, voxel_type: np.dtype[Any]
) -> str:
    problem = "truncated" if actual < expected else "larger than the grid"
    message = (
        f"raw data is {problem}: --shape {nx},{ny},{nz} of {voxel_type.name} needs "
        f"{expected} bytes, the file has {actual} bytes"
    )
    # The commonest slip is the wrong --dtype; a file holding a whole number of wider voxels
    # says which widths would fit.
    if actual % voxels == 0 and actual != expected:
        width = actual // voxels
        fitting = [name for name in RAW_DTYPES if np.dtype(name).itemsize == width]
        if fitting:
            message += f" ({width} bytes per voxel: try --dtype {' or '.join(fitting)})"
    return message
