"""Readers, one module per format family, behind ``load_mesh`` and ``load_volume``, which
dispatch on one registry of readers (``stipple.io.formats``)."""

from .mesh import MESH_SUFFIXES, MeshData, load_mesh, mesh_from_arrays

__all__ = ["MESH_SUFFIXES", "MeshData", "load_mesh", "mesh_from_arrays", "load_volume", "Volume",
           "from_array", "list_dicom_series"]


def __getattr__(name):
    # Volume readers pull in pynrrd, nibabel and pydicom: load them only when asked for.
    if name in ("load_volume", "Volume", "from_array", "list_dicom_series"):
        from . import volume
        return getattr(volume, name)
    raise AttributeError(name)
