"""Scalar volumes (CT, MR, simulations) and the one entry point that loads them from disk.

Every format lands in the same :class:`Volume`: voxels indexed ``[z, y, x]`` so that x is the
fastest axis in memory (the order OpenGL expects when a 3D texture is uploaded), and the
geometry in DICOM's patient frame, LPS, in millimetres. Each file format family lives in its own
module (``nrrd_format``, ``nifti_format``, ...); this module picks one, then checks the result
once, in one place, so every format fails the same way on the same bad data.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stipple.errors import InputError, UsageError

# Extensions, in the order they are listed to the user. ``.nii.gz`` must be tested before
# ``.gz``-less suffixes, which is why lookups go through ``_format_of`` rather than Path.suffix.
NRRD_EXTENSIONS = (".nrrd", ".nhdr")
NIFTI_EXTENSIONS = (".nii", ".nii.gz")
DICOM_EXTENSIONS = (".dcm", ".dicom")
NUMPY_EXTENSIONS = (".npy", ".npz")
RAW_EXTENSIONS = (".raw", ".bin")
KNOWN_EXTENSIONS = (
    NRRD_EXTENSIONS + NIFTI_EXTENSIONS + DICOM_EXTENSIONS + NUMPY_EXTENSIONS + RAW_EXTENSIONS
)

# Formats whose own header says how big the grid is; --shape/--dtype would contradict it.
_SELF_DESCRIBING = ("nrrd", "nifti", "dicom", "dicom-folder", "numpy")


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


def load_volume(
    path: str | os.PathLike[str],
    *,
    shape: tuple[int, int, int] | None = None,
    dtype: str | np.dtype[Any] | None = None,
    endian: str = "little",
    spacing: tuple[float, float, float] | None = None,
    series: str | None = None,
) -> Volume:
    """Load a volume from a file or a DICOM folder, picking the reader from the path.

    ``shape`` (x, y, z), ``dtype`` and ``endian`` describe headerless raw files only. ``spacing``
    (x, y, z in mm) is used for formats that carry none (NumPy, raw) and, when given, replaces
    the voxel size a header records (e.g. a NRRD saved without spacing). ``series`` picks one
    SeriesInstanceUID from a DICOM folder holding several.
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

    kind = _format_of(location, raw_shape_given=shape is not None)
    if kind in _SELF_DESCRIBING and (shape is not None or dtype is not None):
        raise UsageError(
            f"{source}: --shape and --dtype are for headerless raw files; this {kind.upper()} "
            "file records its own grid"
        )
    if series is not None and not kind.startswith("dicom"):
        raise UsageError(f"{source}: --series only applies to DICOM folders and files")

    volume = _read(kind, location, shape=shape, dtype=dtype, endian=endian, series=series)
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
    dicom_format = _format_module("dicom")
    return dicom_format.list_series(location)


# --- dispatch ------------------------------------------------------------------------------


def _format_of(location: Path, *, raw_shape_given: bool) -> str:
    if location.is_dir():
        return "dicom-folder"
    name = location.name.lower()
    for kind, extensions in (
        ("nrrd", NRRD_EXTENSIONS),
        ("nifti", NIFTI_EXTENSIONS),
        ("dicom", DICOM_EXTENSIONS),
        ("numpy", NUMPY_EXTENSIONS),
        ("raw", RAW_EXTENSIONS),
    ):
        if name.endswith(extensions):
            return kind
    # Scanners often write DICOM slices with no extension at all (IM0001, 1.2.840...), and a
    # NRRD can be renamed; both announce themselves in their first bytes, so look before
    # giving up.
    sniffed = _sniff_magic(location)
    if sniffed is not None:
        return sniffed
    if raw_shape_given:
        return "raw"
    known = " ".join(KNOWN_EXTENSIONS)
    raise InputError(
        f"{location}: unknown volume format {location.suffix or '(no extension)'!r} "
        f"(known: {known}, a DICOM folder, or headerless raw data with --shape X,Y,Z)"
    )


def _sniff_magic(location: Path) -> str | None:
    try:
        with open(location, "rb") as stream:
            head = stream.read(132)
    except OSError as exc:
        raise InputError(f"{location}: cannot read: {one_line(exc)}") from exc
    if head[128:132] == b"DICM":
        return "dicom"
    if head.startswith(b"NRRD000"):
        return "nrrd"
    return None


def _read(
    kind: str,
    location: Path,
    *,
    shape: tuple[int, int, int] | None,
    dtype: str | np.dtype[Any] | None,
    endian: str,
    series: str | None,
) -> Volume:
    readers: dict[str, Callable[[], Volume]] = {
        "nrrd": lambda: _format_module("nrrd").read_nrrd(location),
        "nifti": lambda: _format_module("nifti").read_nifti(location),
        "dicom-folder": lambda: _format_module("dicom").read_series_folder(location, series),
        "dicom": lambda: _format_module("dicom").read_series_of_file(location, series),
        "numpy": lambda: _format_module("numpy").read_numpy(location),
        "raw": lambda: _format_module("raw").read_raw(location, shape, dtype, endian),
    }
    return readers[kind]()


# The package each format needs, so a missing one is reported by its pip name.
_FORMAT_PACKAGES = {"nrrd": "pynrrd", "nifti": "nibabel", "dicom": "pydicom"}


def _format_module(kind: str) -> Any:
    """Import a format module on first use.

    Imported lazily so that rendering a mesh never pays for importing pydicom and nibabel, and
    so that a missing optional reader library only matters to the files that need it.
    """
    try:
        if kind == "nrrd":
            from stipple.io import nrrd_format as module
        elif kind == "nifti":
            from stipple.io import nifti_format as module
        elif kind == "dicom":
            from stipple.io import dicom_format as module
        elif kind == "numpy":
            from stipple.io import numpy_format as module
        else:
            from stipple.io import raw_format as module
    except ImportError as exc:
        package = _FORMAT_PACKAGES.get(kind, exc.name or "a library")
        raise InputError(
            f"reading {kind.upper()} volumes needs the {package!r} package (pip install {package})"
        ) from exc
    return module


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


def one_line(exc: BaseException) -> str:
    """A library exception as one line of text, for wrapping into a user-facing error."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _shape_text(shape: tuple[int, ...]) -> str:
    return "x".join(str(n) for n in shape) or "scalar"
