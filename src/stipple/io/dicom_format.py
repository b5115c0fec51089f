"""DICOM series: one 2D slice per file, read with pydicom and stacked into a volume.

A folder is read in two passes: first every file's header only (cheap, and enough to group
slices by SeriesInstanceUID and to order them), then the pixels of the one chosen series.
Only the folder's own files are read, not its subfolders, so a folder given is the folder read.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pydicom
from pydicom.errors import InvalidDicomError

from stipple.errors import InputError, UsageError
from stipple.io.base import ReadOptions, Volume, one_line
from stipple.limits import check_volume

# Slices closer than this along the normal (mm) are taken to be at the same place: a series
# that holds several stacks (echoes, phases, repeats) rather than one volume.
_SAME_POSITION_MM = 1e-3

# ImageOrientationPatient values are rounded to a few decimals by many scanners; cosines that
# differ by less than this still describe one orientation.
_ORIENTATION_TOLERANCE = 1e-4


@dataclass
class _SliceHeader:
    """What the header pass keeps of one image file."""

    path: Path
    series_uid: str
    description: str
    rows: int
    columns: int
    frames: int
    position: np.ndarray | None  # ImagePositionPatient, LPS mm
    orientation: np.ndarray | None  # ImageOrientationPatient: row cosines, then column cosines
    instance_number: int | None
    pixel_spacing: tuple[float, float] | None  # (between rows, between columns)
    slice_gap: float | None  # SpacingBetweenSlices, else SliceThickness


def list_series(folder: Path) -> list[dict[str, Any]]:
    return [
        {"uid": uid, "description": slices[0].description, "slices": len(slices)}
        for uid, slices in _scan_folder(folder).items()
    ]


def read_series_folder(folder: Path, options: ReadOptions = ReadOptions()) -> Volume:
    series = options.series
    groups = _scan_folder(folder)
    if not groups:
        raise InputError(f"{folder}: no DICOM image slices in this folder")
    if series is None:
        if len(groups) > 1:
            raise InputError(
                f"{folder}: holds {len(groups)} DICOM series, pass --series UID to pick one: "
                f"{_describe(groups)}"
            )
        (slices,) = groups.values()
    elif series in groups:
        slices = groups[series]
    else:
        raise InputError(f"{folder}: no DICOM series {series!r} here (found: {_describe(groups)})")
    return _assemble(slices, str(folder), options)


def read_series_of_file(path: Path, options: ReadOptions = ReadOptions()) -> Volume:
    """The whole series a single slice belongs to, gathered from the slice's folder."""
    series = options.series
    header = _read_header(path)
    if header is None:
        raise InputError(f"{path}: not a DICOM file (no 'DICM' marker after the preamble)")
    if header.rows == 0:
        raise InputError(f"{path}: this DICOM file holds no image")
    if series is not None and series != header.series_uid:
        raise UsageError(
            f"{path}: this slice belongs to series {header.series_uid}, not --series {series}"
        )
    slices = _scan_folder(path.parent)[header.series_uid]
    return _assemble(slices, str(path), options)


# --- header pass ---------------------------------------------------------------------------


def _scan_folder(folder: Path) -> dict[str, list[_SliceHeader]]:
    """Image slices in the folder, grouped by series in order of first appearance."""
    try:
        entries = sorted(entry for entry in folder.iterdir() if entry.is_file())
    except OSError as exc:
        raise InputError(f"{folder}: cannot list the folder: {one_line(exc)}") from exc
    groups: dict[str, list[_SliceHeader]] = {}
    for entry in entries:
        header = _read_header(entry)
        # Not DICOM at all (READMEs, thumbnails), or DICOM without an image (DICOMDIR,
        # structured reports, presentation states): neither is a slice.
        if header is None or header.rows == 0:
            continue
        groups.setdefault(header.series_uid, []).append(header)
    return groups


def _read_header(path: Path) -> _SliceHeader | None:
    """The slice header of a file, None for a file that is not DICOM; InputError if corrupt."""
    try:
        dataset = pydicom.dcmread(path, stop_before_pixels=True)
    except InvalidDicomError:
        return None
    except Exception as exc:  # a file with the DICM marker that pydicom cannot parse
        raise InputError(f"{path}: corrupt DICOM file: {one_line(exc)}") from exc
    # pydicom reads a file cut short without complaint, up to where it ends; what the cut took
    # away is the only sign: the mandatory file meta, or the image size of an image object.
    meta = getattr(dataset, "file_meta", None)
    try:  # elements are converted on first access: a damaged one raises here
        sop_class = None if meta is None else meta.get("MediaStorageSOPClassUID")
        sop_name = str(getattr(sop_class, "name", ""))
    except Exception as exc:
        raise InputError(f"{path}: corrupt DICOM file meta: {one_line(exc)}") from exc
    if sop_class is None or "TransferSyntaxUID" not in meta:
        raise InputError(f"{path}: corrupt or truncated DICOM file (no file meta information)")
    if "Rows" not in dataset or "Columns" not in dataset:
        if sop_name.endswith("Image Storage"):
            raise InputError(
                f"{path}: corrupt or truncated DICOM file (an image without Rows/Columns)"
            )
        # Valid DICOM without an image (DICOMDIR, reports): zero rows marks it as no slice.
        return _SliceHeader(path, "", "", 0, 0, 0, None, None, None, None, None)
    try:
        return _SliceHeader(
            path=path,
            series_uid=str(dataset.get("SeriesInstanceUID", "")),
            description=str(dataset.get("SeriesDescription", "")),
            rows=int(dataset.Rows),
            columns=int(dataset.Columns),
            frames=int(dataset.get("NumberOfFrames", 1) or 1),
            position=_vector(dataset, "ImagePositionPatient", 3),
            orientation=_vector(dataset, "ImageOrientationPatient", 6),
            instance_number=_integer(dataset, "InstanceNumber"),
            pixel_spacing=_pixel_spacing(dataset),
            slice_gap=_slice_gap(dataset),
        )
    except Exception as exc:  # malformed values surface only when pydicom converts them
        raise InputError(f"{path}: corrupt DICOM header: {one_line(exc)}") from exc


def _vector(dataset: pydicom.Dataset, keyword: str, length: int) -> np.ndarray | None:
    value = dataset.get(keyword)
    if value is None:
        return None
    try:
        vector = np.array([float(v) for v in value], dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return vector if vector.shape == (length,) and np.isfinite(vector).all() else None


def _integer(dataset: pydicom.Dataset, keyword: str) -> int | None:
    value = dataset.get(keyword)
    try:
        return None if value is None or value == "" else int(value)
    except (TypeError, ValueError):
        return None


def _pixel_spacing(dataset: pydicom.Dataset) -> tuple[float, float] | None:
    # ImagerPixelSpacing (at the detector) is what projection modalities record instead.
    for keyword in ("PixelSpacing", "ImagerPixelSpacing"):
        vector = _vector(dataset, keyword, 2)
        if vector is not None:
            return float(vector[0]), float(vector[1])
    return None


def _slice_gap(dataset: pydicom.Dataset) -> float | None:
    for keyword in ("SpacingBetweenSlices", "SliceThickness"):
        value = dataset.get(keyword)
        try:
            gap = abs(float(value)) if value not in (None, "") else 0.0
        except (TypeError, ValueError):
            continue
        if gap > 0:
            return gap
    return None


def _describe(groups: dict[str, list[_SliceHeader]]) -> str:
    return "; ".join(
        f"{uid or '(no UID)'} ({slices[0].description or 'no description'!r}, {len(slices)} slices)"
        for uid, slices in groups.items()
    )


# --- geometry and pixels -------------------------------------------------------------------


def _assemble(slices: list[_SliceHeader], source: str, options: ReadOptions) -> Volume:
    if any(s.frames > 1 for s in slices):
        raise InputError(
            f"{source}: multi-frame DICOM (several images in one file) is not supported; "
            "export the series as one file per slice"
        )
    sizes = Counter((s.rows, s.columns) for s in slices)
    if len(sizes) > 1:
        odd = next(s for s in slices if (s.rows, s.columns) != sizes.most_common(1)[0][0])
        listed = ", ".join(f"{n} of {r}x{c}" for (r, c), n in sizes.most_common())
        raise InputError(
            f"{source}: the series mixes slice sizes (rows x columns: {listed}), "
            f"e.g. {odd.path.name}"
        )

    ordered, gap, origin, direction = _stack_geometry(slices, source)
    row_step, column_step = ordered[0].pixel_spacing or (1.0, 1.0)
    # the stack, in the stored type and a rescaled one (16-bit pixels, rescaled to 32 bits at
    # most), before any pixel is read
    check_volume((ordered[0].columns, ordered[0].rows, len(ordered)), 2 + 4, source,
                 options.max_memory, kind="DICOM series")
    data = _read_pixels(ordered)
    return Volume(
        data=data,
        # PixelSpacing is (between rows, between columns): the column step is the x voxel size.
        spacing=(column_step, row_step, gap),
        origin=tuple(origin),  # type: ignore[arg-type]
        direction=direction,
        source=source,
    )


def _stack_geometry(
    slices: list[_SliceHeader], source: str
) -> tuple[list[_SliceHeader], float, np.ndarray, np.ndarray]:
    """Slices in stacking order, the slice gap, the first slice's position, the axis directions."""
    fallback_gap = slices[0].slice_gap or 1.0
    orientation = slices[0].orientation
    if orientation is not None and all(s.orientation is not None for s in slices):
        if any(
            not np.allclose(s.orientation, orientation, atol=_ORIENTATION_TOLERANCE) for s in slices
        ):
            raise InputError(
                f"{source}: the series mixes slice orientations (a localizer among the slices?)"
            )
        row_axis = orientation[:3] / np.linalg.norm(orientation[:3])
        column_axis = orientation[3:] / np.linalg.norm(orientation[3:])
        normal = np.cross(row_axis, column_axis)
        direction = np.column_stack([row_axis, column_axis, normal / np.linalg.norm(normal)])
    else:
        orientation = None
        direction = np.eye(3)

    if orientation is None or any(s.position is None for s in slices):
        # Without positions the scanner's numbering is the only order there is.
        ordered = sorted(
            slices, key=lambda s: (s.instance_number is None, s.instance_number or 0, s.path.name)
        )
        first_position = ordered[0].position
        origin = first_position if first_position is not None else np.zeros(3)
        return ordered, fallback_gap, origin, direction

    # InstanceNumber may count either way along the body, and file names mean nothing;
    # the position along the slice normal is the one order that matches space.
    heights = np.array([s.position @ direction[:, 2] for s in slices])
    order = np.argsort(heights, kind="stable")
    ordered = [slices[i] for i in order]
    heights = heights[order]
    gaps = np.diff(heights)
    if gaps.size and gaps.min() < _SAME_POSITION_MM:
        at = int(np.argmin(gaps))
        raise InputError(
            f"{source}: slices {ordered[at].path.name} and {ordered[at + 1].path.name} lie at the "
            "same position; the series holds several stacks (echoes, phases or repeats?)"
        )
    # Mean gap: scanners jitter positions by rounding, and a uniform grid spanning the first
    # to the last slice keeps the volume's overall extent right even then.
    gap = float(heights[-1] - heights[0]) / (len(ordered) - 1) if len(ordered) > 1 else fallback_gap
    return ordered, gap, ordered[0].position, direction


def _read_pixels(ordered: list[_SliceHeader]) -> np.ndarray:
    stored: list[np.ndarray] = []
    slopes: list[float] = []
    intercepts: list[float] = []
    for header in ordered:
        try:
            dataset = pydicom.dcmread(header.path)
            pixels = dataset.pixel_array
            slope = float(dataset.get("RescaleSlope", 1.0) or 1.0)
            intercept = float(dataset.get("RescaleIntercept", 0.0) or 0.0)
        except Exception as exc:  # missing/truncated PixelData, no decoder for the transfer syntax
            raise InputError(
                f"{header.path}: cannot read DICOM pixel data: {one_line(exc)}"
            ) from exc
        if pixels.shape != (header.rows, header.columns):
            raise InputError(
                f"{header.path}: DICOM slice is not a single grey image (pixel array shape "
                f"{pixels.shape}); colour and multi-sample images are not supported"
            )
        stored.append(pixels)
        slopes.append(slope)
        intercepts.append(intercept)
    return _rescaled_stack(stored, slopes, intercepts)


def _rescaled_stack(
    stored: list[np.ndarray], slopes: list[float], intercepts: list[float]
) -> np.ndarray:
    """Stack slices into [z, y, x], applying each slice's own RescaleSlope/RescaleIntercept.

    Whole-number rescaling (the usual CT case: slope 1, intercept -1024) stays integer, in the
    stored type if the rescaled values fit it, otherwise in the narrowest signed type that holds
    them; anything fractional becomes float32.
    """
    stored_type = np.result_type(*[s.dtype for s in stored])
    whole = stored_type.kind in "iu" and all(float(v).is_integer() for v in slopes + intercepts)
    if not whole:
        volume = np.empty((len(stored),) + stored[0].shape, dtype=np.float32)
        for index, (pixels, slope, intercept) in enumerate(
            zip(stored, slopes, intercepts, strict=True)
        ):
            volume[index] = pixels.astype(np.float64) * slope + intercept
        return volume

    # The rescaled range follows from each slice's extremes, so the output type can be chosen
    # before any voxel is converted.
    ends = [
        value * int(slope) + int(intercept)
        for pixels, slope, intercept in zip(stored, slopes, intercepts, strict=True)
        for value in (int(pixels.min()), int(pixels.max()))
    ]
    low, high = min(ends), max(ends)
    candidates = (stored_type, np.dtype(np.int16), np.dtype(np.int32), np.dtype(np.int64))
    output_type = next(c for c in candidates if np.iinfo(c).min <= low and high <= np.iinfo(c).max)
    volume = np.empty((len(stored),) + stored[0].shape, dtype=output_type)
    for index, (pixels, slope, intercept) in enumerate(
        zip(stored, slopes, intercepts, strict=True)
    ):
        volume[index] = pixels.astype(np.int64) * int(slope) + int(intercept)
    return volume
