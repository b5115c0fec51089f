"""Scalar volumes (CT, MR, simulations) and the one entry point that loads them from disk.

Every format lands in the same :class:`Volume`: voxels indexed ``[z, y, x]`` so that x is the
fastest axis in memory (the order OpenGL expects when a 3D texture is uploaded), and the
geometry in DICOM's patient frame, LPS, in millimetres. Each file format family lives in its own
module (``nrrd_format``, ``nifti_format``, ...); this module picks one, then checks the result
once, in one place, so every format fails the same way on the same bad data.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from stipple.errors import InputError, UsageError
from stipple.io import formats
from stipple.io.base import ReadOptions, Volume  # noqa: F401  (Volume: public here)


def load_volume(
    path: str | os.PathLike[str],
    *,
    shape: tuple[int, int, int] | None = None,
    dtype: str | np.dtype[Any] | None = None,
    endian: str = "little",
    spacing: tuple[float, float, float] | None = None,
    series: str | None = None,
    max_memory: Any = None,
) -> Volume:
    """Load a volume from a file or a DICOM folder, picking the reader from the path.

    ``shape`` (x, y, z), ``dtype`` and ``endian`` describe headerless raw files only. ``spacing``
    (x, y, z in mm) is used for formats that carry none (NumPy, raw) and, when given, replaces
    the voxel size a header records (e.g. a NRRD saved without spacing). ``series`` picks one
    SeriesInstanceUID from a DICOM folder holding several. A header that announces more
    voxels than the file or memory holds is refused before anything is allocated
    (``stipple.limits``; ``max_memory``, e.g. ``"4G"``, replaces the memory budget).
    """
    location = Path(path)
    source = str(location)
    if endian not in ("little", "big"):
        raise UsageError(
            f"{source}: unknown byte order {endian!r} for --endian (use little or big)"
        )
    spacing_option = None if spacing is None else checked_spacing_option(spacing, source)
    if not location.exists():
        raise InputError(f"{source}: no such file or folder")

    reader = _reader_of(location, raw_shape_given=shape is not None)
    if reader.own_grid and (shape is not None or dtype is not None):
        raise UsageError(
            f"{source}: --shape and --dtype are for headerless raw files; this {reader.name} "
            "file records its own grid"
        )
    if series is not None and "DICOM" not in reader.name:
        raise UsageError(f"{source}: --series only applies to DICOM folders and files")

    options = ReadOptions(shape=shape, dtype=dtype, endian=endian, series=series,
                          max_memory=max_memory)
    volume = reader.load()(location, options)
    if spacing_option is not None:
        volume.spacing = spacing_option
    return finished_volume(volume)


def from_array(
    array: Any, spacing: tuple[float, float, float] = (1.0, 1.0, 1.0), source: str = "array"
) -> Volume:
    """Wrap an in-memory ``[z, y, x]`` array as a checked Volume at the LPS origin."""
    return finished_volume(
        Volume(
            data=np.asarray(array), spacing=checked_spacing_option(spacing, source), source=source
        )
    )


def list_dicom_series(folder: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The image series in a DICOM folder: dicts with ``uid``, ``description`` and ``slices``."""
    location = Path(folder)
    if not location.is_dir():
        raise InputError(f"{location}: not a folder (DICOM series are read from a folder)")
    return formats.folder_reader("volume").module().list_series(location)


# --- dispatch ------------------------------------------------------------------------------


def _reader_of(location: Path, *, raw_shape_given: bool) -> formats.Reader:
    if location.is_dir():
        return formats.folder_reader("volume")
    reader = formats.by_extension(location, "volume") or formats.by_magic(location, "volume")
    if reader is not None:
        return reader
    if raw_shape_given:
        return formats.headerless_reader("volume")
    known = " ".join(formats.extensions("volume"))
    raise InputError(
        f"{location}: unknown volume format {location.suffix or '(no extension)'!r} "
        f"(known: {known}, a DICOM folder, or headerless raw data with --shape X,Y,Z)"
    )


# --- checks shared by every format ---------------------------------------------------------


def finished_volume(volume: Volume) -> Volume:
    """Check a freshly read volume and bring it to the canonical in-memory form.

    Raises InputError naming ``volume.source`` for anything the renderer could not draw.
    """
    source = volume.source or "volume"
    data = np.asarray(volume.data)
    if data.ndim != 3:
        raise InputError(
            f"{source}: not a 3D volume (the data has {data.ndim} dimension(s), shape "
            f"{_shape_text(data.shape)})"
        )
    if 0 in data.shape:
        raise InputError(f"{source}: the volume is empty (shape [z,y,x] {_shape_text(data.shape)})")
    if data.dtype.kind == "b":
        data = data.astype(np.uint8)
    if data.dtype.kind not in "iuf":
        raise InputError(
            f"{source}: voxels of type {data.dtype} are not scalar numbers "
            "(need integers or floats)"
        )

    # min/max in one pass each doubles as the NaN/inf check: NaN propagates through both, and
    # an infinity shows up in one of them, without allocating a mask the size of the volume.
    low, high = data.min(), data.max()
    if not (np.isfinite(low) and np.isfinite(high)):
        raise InputError(f"{source}: the volume contains NaN or infinite values")
    if low == high:
        raise InputError(f"{source}: every voxel has the value {low}: nothing to draw")

    spacing = tuple(float(s) for s in np.asarray(volume.spacing, dtype=np.float64).reshape(-1))
    if len(spacing) != 3 or not all(np.isfinite(s) and s > 0 for s in spacing):
        raise InputError(f"{source}: voxel spacing must be three positive sizes, got {spacing}")
    origin = tuple(float(o) for o in np.asarray(volume.origin, dtype=np.float64).reshape(-1))
    if len(origin) != 3 or not all(np.isfinite(origin)):
        raise InputError(f"{source}: the volume's origin is not a finite 3D point: {origin}")
    direction = np.array(volume.direction, dtype=np.float64)
    if direction.shape != (3, 3) or not np.isfinite(direction).all():
        raise InputError(f"{source}: the volume's axis directions are not a finite 3x3 matrix")
    column_lengths = np.linalg.norm(direction, axis=0)
    if np.any(column_lengths < 1e-6):
        raise InputError(f"{source}: an axis direction of the volume is zero")
    if abs(np.linalg.det(direction / column_lengths)) < 1e-6:
        raise InputError(f"{source}: the volume's axis directions are degenerate (not 3D)")

    # Native byte order: a big-endian file read as '>i2' would otherwise be byte-swapped on
    # every later operation and be rejected by OpenGL uploads.
    native = data.dtype.newbyteorder("=")
    return Volume(
        data=np.ascontiguousarray(data, dtype=native),
        spacing=spacing,  # type: ignore[arg-type]
        origin=origin,  # type: ignore[arg-type]
        direction=direction / column_lengths,
        source=volume.source,
    )


def checked_spacing_option(spacing: Any, source: str) -> tuple[float, float, float]:
    """A user-given (x, y, z) voxel size, as floats; UsageError unless three positive numbers."""
    problem = f"{source}: --spacing must be three positive numbers X,Y,Z, got {spacing!r}"
    try:
        values = tuple(float(s) for s in spacing)
    except (TypeError, ValueError):
        raise UsageError(problem) from None
    if len(values) != 3 or not all(np.isfinite(v) and v > 0 for v in values):
        raise UsageError(problem)
    return values  # type: ignore[return-value]


def _shape_text(shape: tuple[int, ...]) -> str:
    return "x".join(str(n) for n in shape) or "scalar"
