"""NRRD volumes (``.nrrd``, and ``.nhdr`` headers with detached data), read with pynrrd."""

from __future__ import annotations

from pathlib import Path

import nrrd
import numpy as np

from stipple.errors import InputError
from stipple.io.base import ReadOptions, Volume, one_line
from stipple.limits import check_volume

# Sign flips taking each anatomical NRRD space to LPS: RAS differs from LPS in the first two
# axes, LAS in the second only. The non-anatomical spaces have no patient frame to convert
# from, so their coordinates are taken as they are.
_TO_LPS_SIGNS = {
    "left-posterior-superior": (1.0, 1.0, 1.0),
    "lps": (1.0, 1.0, 1.0),
    "right-anterior-superior": (-1.0, -1.0, 1.0),
    "ras": (-1.0, -1.0, 1.0),
    "left-anterior-superior": (1.0, -1.0, 1.0),
    "las": (1.0, -1.0, 1.0),
    "scanner-xyz": (1.0, 1.0, 1.0),
    "3d-right-handed": (1.0, 1.0, 1.0),
    "3d-left-handed": (1.0, 1.0, 1.0),
}


def read_nrrd(path: Path, options: ReadOptions = ReadOptions()) -> Volume:
    source = str(path)
    try:
        announced = nrrd.read_header(source)
    except Exception as exc:  # pynrrd raises many kinds for a bad header
        raise InputError(f"{source}: cannot read NRRD: {one_line(exc)}") from exc
    _check_announced(announced, path, options)
    try:
        # index_order='C' hands back [z, y, x]; the header keeps the file's axis order (x first).
        data, header = nrrd.read(source, index_order="C")
    except Exception as exc:  # pynrrd and the zlib/bz2 codecs raise many kinds for a bad file
        raise InputError(f"{source}: cannot read NRRD: {one_line(exc)}") from exc

    if data.ndim != 3:
        # Geometry fields have one entry per axis, so nothing below applies; let the shared
        # check word the error like every other format.
        return Volume(data=data, spacing=(1.0, 1.0, 1.0), source=source)

    signs = _lps_signs(header, source)
    if "space directions" in header:
        # One row per axis in file order (x, y, z): row i is the step, in space, of index i.
        steps = np.asarray(header["space directions"], dtype=np.float64)
        if steps.shape != (3, 3) or not np.isfinite(steps).all():
            raise InputError(
                f"{source}: NRRD 'space directions' must give a 3D vector for each of the 3 axes"
            )
        axis_vectors = steps.T * np.asarray(signs)[:, None]
        spacing = np.linalg.norm(axis_vectors, axis=0)
        if np.any(spacing == 0):
            raise InputError(f"{source}: NRRD 'space directions' has a zero-length axis")
        direction = axis_vectors / spacing
    else:
        spacing = _spacings_field(header, source)
        direction = np.eye(3)

    origin = np.zeros(3)
    if "space origin" in header:
        origin = np.asarray(header["space origin"], dtype=np.float64).reshape(-1)
        if origin.shape != (3,):
            raise InputError(f"{source}: NRRD 'space origin' must be a 3D point")
        origin = origin * np.asarray(signs)

    return Volume(
        data=data,
        spacing=tuple(spacing),  # type: ignore[arg-type]
        origin=tuple(origin),  # type: ignore[arg-type]
        direction=direction,
        source=source,
    )


# Bytes per value of the NRRD types (pynrrd's names and their synonyms).
_TYPE_SIZES = {
    1: ("signed char", "int8", "int8_t", "uchar", "unsigned char", "uint8", "uint8_t"),
    2: ("short", "short int", "signed short", "signed short int", "int16", "int16_t",
        "ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"),
    4: ("int", "signed int", "int32", "int32_t", "uint", "unsigned int", "uint32", "uint32_t",
        "float"),
    8: ("longlong", "long long", "long long int", "signed long long", "signed long long int",
        "int64", "int64_t", "ulonglong", "unsigned long long", "unsigned long long int",
        "uint64", "uint64_t", "double"),
}
_ITEMSIZE = {name: size for size, names in _TYPE_SIZES.items() for name in names}


def _check_announced(header: dict, path: Path, options: ReadOptions) -> None:
    """The voxels the header announces must fit in the file (raw encoding) and in memory,
    before pynrrd allocates for them."""
    try:
        sizes = [int(n) for n in np.asarray(header.get("sizes", []), dtype=np.int64).ravel()]
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{path}: NRRD 'sizes' must be whole numbers") from None
    if not sizes or min(sizes) <= 0:
        raise InputError(f"{path}: NRRD 'sizes' must be positive voxel counts, got {sizes}")
    itemsize = _ITEMSIZE.get(str(header.get("type", "")).lower(), 1)
    file_bytes = None
    if str(header.get("encoding", "raw")).lower() == "raw":
        data_file = header.get("data file") or header.get("datafile")
        stored = path if not data_file else path.parent / str(data_file).split()[0]
        try:
            file_bytes = stored.stat().st_size
        except OSError as exc:
            raise InputError(f"{path}: cannot read the NRRD data file {stored}: "
                             f"{one_line(exc)}") from exc
    elif str(header.get("encoding", "")).lower() in ("ascii", "text", "txt"):
        itemsize = 1  # one digit a value at least
        file_bytes = path.stat().st_size
    check_volume(sizes, itemsize, str(path), options.max_memory, file_bytes,
                 kind="NRRD")


def _lps_signs(header: dict, source: str) -> tuple[float, float, float]:
    space = header.get("space")
    if space is None:
        return (1.0, 1.0, 1.0)
    try:
        return _TO_LPS_SIGNS[str(space).lower()]
    except KeyError:
        raise InputError(
            f"{source}: NRRD space {space!r} is not a 3D space stipple can place "
            "(use RAS, LAS, LPS or scanner-xyz)"
        ) from None


def _spacings_field(header: dict, source: str) -> np.ndarray:
    # Older NRRDs give only per-axis sample distances; an axis marked 'nan' has none recorded,
    # and a unit step is the only sensible guess for it.
    if "spacings" not in header:
        return np.ones(3)
    spacings = np.asarray(header["spacings"], dtype=np.float64).reshape(-1)
    if spacings.shape != (3,):
        raise InputError(f"{source}: NRRD 'spacings' must give one value per axis")
    spacings = np.where(np.isnan(spacings), 1.0, spacings)
    # pynrrd keeps the sign; a negative spacing means the axis runs backwards, which the
    # shared check reports rather than silently flipping the data.
    return spacings
