"""NumPy arrays saved with ``np.save`` (``.npy``) or ``np.savez`` (``.npz``), indexed [z, y, x].

These files carry no geometry: the voxel size comes from the caller's ``spacing``, applied by
``load_volume``.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
from numpy.lib.npyio import NpzFile

from stipple.errors import InputError
from stipple.io.base import ReadOptions, Volume, one_line
from stipple.limits import check_volume

# In an archive of several arrays, the volume is the one saved under one of these names.
_VOLUME_NAMES = ("volume", "data")


def read_numpy(path: Path, options: ReadOptions = ReadOptions()) -> Volume:
    source = str(path)
    try:
        # Pickles can run arbitrary code on load, so object arrays are refused outright.
        # np.load goes by the file's magic bytes, not its name: an .npy that is really a zip
        # archive still works.
        _check_announced(path, options)
        loaded = np.load(path, allow_pickle=False)
        if isinstance(loaded, NpzFile):
            with loaded:
                data = _pick_array(loaded, source)
        else:
            data = loaded
    except InputError:
        raise
    except Exception as exc:  # numpy raises ValueError, OSError, EOFError, zipfile errors, ...
        raise InputError(f"{source}: cannot read NumPy file: {one_line(exc)}") from exc
    return Volume(data=data, spacing=(1.0, 1.0, 1.0), source=source)


def _pick_array(archive: NpzFile, source: str) -> np.ndarray:
    names = list(archive.files)
    if len(names) == 1:
        return archive[names[0]]
    for name in _VOLUME_NAMES:
        if name in names:
            return archive[name]
    listed = ", ".join(names) if names else "none"
    raise InputError(
        f"{source}: the .npz holds {len(names)} arrays ({listed}); save the volume as the only "
        "array or name it 'volume' or 'data'"
    )


def _array_header(stream) -> tuple[tuple[int, ...], np.dtype]:
    """The shape and dtype an .npy stream announces, read without reading the array."""
    version = np.lib.format.read_magic(stream)
    if version == (1, 0):
        shape, _fortran, dtype = np.lib.format.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, _fortran, dtype = np.lib.format.read_array_header_2_0(stream)
    else:  # 3.0: utf-8 field names; the same header otherwise
        shape, _fortran, dtype = np.lib.format._read_array_header(stream, version)
    return tuple(int(n) for n in shape), dtype


def _check_announced(path: Path, options: ReadOptions) -> None:
    """Every array's announced size must fit in the file (or the archive member) and in
    memory, before numpy allocates for it."""
    with open(path, "rb") as stream:
        zipped = stream.read(4) == b"PK\x03\x04"
        if not zipped:
            stream.seek(0)
            shape, dtype = _array_header(stream)
            _check(shape, dtype, path.stat().st_size - stream.tell(), str(path), options)
            return
    with zipfile.ZipFile(path) as archive:
        for member in archive.infolist():
            if not member.filename.endswith(".npy"):
                continue
            with archive.open(member) as stream:
                shape, dtype = _array_header(stream)
                # the archive's directory gives the member's size as stored
                _check(shape, dtype, member.file_size, f"{path} ({member.filename})", options)


def _check(shape, dtype: np.dtype, file_bytes: int, source: str, options: ReadOptions) -> None:
    if dtype.hasobject:
        raise InputError(f"{source}: cannot read NumPy file: the array holds Python objects "
                         "(a pickle), which are not loaded, since loading them could run code")
    if not shape:
        return  # a scalar: reported as not 3D
    check_volume(shape, max(dtype.itemsize, 1), source, options.max_memory, file_bytes,
                 kind="NumPy file")
