"""One registry of readers, meshes and volumes alike, that ``load_mesh`` and ``load_volume``
dispatch on.

A ``Reader`` says which file names it takes, the function that reads them (``module:function``
under ``stipple.io``, imported on first use, so rendering a mesh never imports pydicom), the
package that function needs (named in the error when it is missing), and what the format
records itself: its grid (so ``--shape`` / ``--dtype`` would contradict it) and its voxel
spacing. A new format is one entry here and one module.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import InputError
from .base import one_line


@dataclass(frozen=True)
class Reader:
    name: str                      # as messages name it: "NRRD", "PLY"
    kind: str                      # "mesh" or "volume"
    extensions: tuple[str, ...]    # lower case, with the dot; "" for a folder
    function: str                  # "module:function" in stipple.io: (path, ReadOptions) -> data
    package: str | None = None     # the pip package the function needs (None: stipple's own)
    own_grid: bool = True          # the file records its grid size and voxel type
    own_spacing: bool = True       # the file records its voxel size (volumes)
    magic: Callable[[bytes], bool] | None = None  # recognises the file's first 132 bytes
    folder: bool = False           # reads a folder rather than a file

    def module(self):
        """The format's module, imported now."""
        module_name = self.function.partition(":")[0]
        try:
            return importlib.import_module(f"stipple.io.{module_name}")
        except ImportError as exc:
            package = self.package or exc.name or "a library"
            raise InputError(f"reading {self.name} files needs the {package!r} package "
                             f"(pip install {package}): {one_line(exc)}") from None

    def load(self) -> Callable[..., Any]:
        """The read function: ``(path, ReadOptions) -> Volume`` for volumes; for meshes, a
        trimesh.Trimesh or ``MeshArrays``, or None where a reader of its own leaves the file
        to trimesh (an ASCII PLY, say)."""
        return getattr(self.module(), self.function.partition(":")[2])


READERS: tuple[Reader, ...] = (
    Reader("OBJ", "mesh", (".obj",), "mesh:read_mesh_file", "trimesh"),
    # binary PLY and STL are read by stipple itself; the rest of them by trimesh
    Reader("PLY", "mesh", (".ply",), "ply_format:read_ply", "trimesh"),
    Reader("STL", "mesh", (".stl",), "stl_format:read_stl", "trimesh"),
    Reader("OFF", "mesh", (".off",), "mesh:read_mesh_file", "trimesh"),
    Reader("glTF", "mesh", (".gltf", ".glb"), "mesh:read_mesh_file", "trimesh"),
    Reader("NRRD", "volume", (".nrrd", ".nhdr"), "nrrd_format:read_nrrd", "pynrrd",
           magic=lambda head: head.startswith(b"NRRD000")),
    Reader("NIfTI", "volume", (".nii", ".nii.gz"), "nifti_format:read_nifti", "nibabel"),
    Reader("DICOM", "volume", (".dcm", ".dicom"), "dicom_format:read_series_of_file",
           "pydicom", magic=lambda head: head[128:132] == b"DICM"),
    Reader("DICOM folder", "volume", (), "dicom_format:read_series_folder", "pydicom",
           folder=True),
    Reader("NumPy", "volume", (".npy", ".npz"), "numpy_format:read_numpy",
           own_spacing=False),
    Reader("raw", "volume", (".raw", ".bin"), "raw_format:read_raw", own_grid=False,
           own_spacing=False),
)


def readers(kind: str) -> tuple[Reader, ...]:
    return tuple(r for r in READERS if r.kind == kind)


def extensions(kind: str) -> tuple[str, ...]:
    """Every extension of ``kind``'s readers, in the order they are listed to the user."""
    return tuple(e for r in readers(kind) for e in r.extensions)


def by_extension(path: Path, kind: str) -> Reader | None:
    """The reader whose extension ends the file's name (the longest, so ``.nii.gz`` is NIfTI)."""
    name = path.name.lower()
    matches = [(len(e), r) for r in readers(kind) for e in r.extensions if name.endswith(e)]
    return max(matches, key=lambda m: m[0])[1] if matches else None


def by_magic(path: Path, kind: str) -> Reader | None:
    """The reader that recognises the file's first bytes (scanners write DICOM slices with no
    extension, a NRRD may be renamed)."""
    try:
        with open(path, "rb") as stream:
            head = stream.read(132)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {one_line(exc)}") from None
    return next((r for r in readers(kind) if r.magic is not None and r.magic(head)), None)


def folder_reader(kind: str) -> Reader | None:
    return next((r for r in readers(kind) if r.folder), None)


def headerless_reader(kind: str) -> Reader | None:
    """The reader for files that record nothing of themselves (raw voxels)."""
    return next((r for r in readers(kind) if not r.own_grid), None)
