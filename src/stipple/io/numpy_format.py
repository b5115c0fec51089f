"""NumPy arrays saved with ``np.save`` (``.npy``) or ``np.savez`` (``.npz``), indexed [z, y, x].

These files carry no geometry: the voxel size comes from the caller's ``spacing``, applied by
``load_volume``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.lib.npyio import NpzFile

from stipple.errors import InputError
from stipple.io.base import ReadOptions, Volume, one_line

# In an archive of several arrays, the volume is the one saved under one of these names.
_VOLUME_NAMES = ("volume", "data")


def read_numpy(path: Path, options: ReadOptions = ReadOptions()) -> Volume:
    source = str(path)
    try:
        # Pickles can run arbitrary code on load, so object arrays are refused outright.
        # np.load goes by the file's magic bytes, not its name: an .npy that is really a zip
        # archive still works.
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
