"""NRRD volumes (``.nrrd``, and ``.nhdr`` headers with detached data), read with pynrrd."""

from __future__ import annotations

from pathlib import Path

import nrrd
import numpy as np

from stipple.errors import InputError
from stipple.io.base import ReadOptions, Volume, one_line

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
