"""NIfTI-1/2 volumes (``.nii``, ``.nii.gz``), read with nibabel."""

from __future__ import annotations

from pathlib import Path

import nibabel
import numpy as np

from stipple.errors import InputError
from stipple.io.base import ReadOptions, Volume, one_line
from stipple.limits import check_volume

# NIfTI world coordinates are RAS; flipping the first two axes gives DICOM's LPS.
_RAS_TO_LPS = np.diag([-1.0, -1.0, 1.0, 1.0])


def read_nifti(path: Path, options: ReadOptions = ReadOptions()) -> Volume:
    source = str(path)
    try:
        image = nibabel.load(source)
        _check_announced(image, path, options)
        # dataobj keeps the stored dtype unless the header asks for scl_slope/scl_inter
        # scaling, where nibabel returns floats; get_fdata() would always give float64.
        data = np.asarray(image.dataobj)
        affine = np.asarray(image.affine, dtype=np.float64)
    except InputError:
        raise
    except Exception as exc:  # nibabel, gzip and zlib raise many kinds for a bad file
        raise InputError(f"{source}: cannot read NIfTI: {one_line(exc)}") from exc

    # A single volume is often saved as [x, y, z, 1] (time or vector axis of length one).
    while data.ndim > 3 and data.shape[-1] == 1:
        data = data[..., 0]
    if data.ndim == 4:
        raise InputError(
            f"{source}: a 4D NIfTI series of {data.shape[3]} volumes; stipple draws one 3D volume "
            "(extract one, e.g. with fslroi)"
        )
    if data.ndim != 3:
        return Volume(data=data, spacing=(1.0, 1.0, 1.0), source=source)

    lps = _RAS_TO_LPS @ affine
    axis_vectors = lps[:3, :3]
    spacing = np.linalg.norm(axis_vectors, axis=0)
    if np.any(spacing == 0):
        raise InputError(f"{source}: the NIfTI affine has a zero-length voxel axis")
    return Volume(
        # nibabel indexes [x, y, z]; the transpose makes x the fastest axis in memory.
        data=np.ascontiguousarray(data.transpose(2, 1, 0)),
        spacing=tuple(spacing),  # type: ignore[arg-type]
        origin=tuple(lps[:3, 3]),  # type: ignore[arg-type]
        direction=axis_vectors / spacing,
        source=source,
    )


def _check_announced(image, path: Path, options: ReadOptions) -> None:
    """The voxels the header announces must fit in the file (uncompressed) and in memory,
    before nibabel reads them; scaled data arrives as float64."""
    header = image.header
    shape = tuple(int(n) for n in header.get_data_shape())
    if not shape or min(shape) <= 0:
        raise InputError(f"{path}: the NIfTI header gives no voxels (shape {shape})")
    itemsize = header.get_data_dtype().itemsize
    slope, _inter = header.get_slope_inter()
    if slope is not None and slope != 1:
        itemsize = max(itemsize, 8)
    file_bytes = None
    if not path.name.lower().endswith(".gz"):
        offset = int(header.get("vox_offset", 0)) if "vox_offset" in header else 0
        file_bytes = max(path.stat().st_size - offset, 0)
        # the file holds the stored type, not the scaled one
        check_volume(shape, header.get_data_dtype().itemsize, str(path), None, file_bytes,
                     kind="NIfTI")
    check_volume(shape, itemsize, str(path), options.max_memory, kind="NIfTI")
