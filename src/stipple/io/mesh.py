"""Triangle meshes through trimesh: OBJ, PLY, STL, OFF, glTF/GLB (scenes are flattened).

Whatever the file, the renderer gets a ``MeshData``: float32 positions scaled uniformly into the
unit cube (the paper's object coordinates, which index the noise), unit normals, and triangles.
"""

from __future__ import annotations

import io as _io
import logging
import math
import os
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from . import formats
from .base import ReadOptions
from .mesh_headers import check_mesh_file

MESH_SUFFIXES = formats.extensions("mesh")


@dataclass(frozen=True)
class MeshData:
    positions: np.ndarray  # (V, 3) float32, in the unit cube, aspect kept
    normals: np.ndarray    # (V, 3) float32, unit length
    indices: np.ndarray    # (F, 3) uint32
    centre: np.ndarray     # bounding sphere of the positions
    radius: float
    scale: float           # file units per unit-cube unit
    source: str = ""

    @property
    def triangle_count(self) -> int:
        return int(len(self.indices))


def _trimesh():
    import trimesh
    return trimesh


def load_mesh(source: Any, *, flat: bool = False, max_memory: Any = None) -> MeshData:
    """A path, a ``trimesh.Trimesh`` / ``trimesh.Scene``, a ``(vertices, faces)`` pair, or a
    ``MeshData`` (returned as it is unless ``flat`` asks for face normals).

    A file whose header announces more than the file or memory holds is refused before it is
    read (``stipple.limits``; ``max_memory``, e.g. ``"4G"``, replaces the memory budget)."""
    if isinstance(source, MeshData):
        return source if not flat else _flatten(source)
    trimesh = _trimesh()
    if isinstance(source, (str, os.PathLike)):
        mesh = _read(Path(source), max_memory)
        where = str(source)
    elif isinstance(source, trimesh.Scene):
        mesh = _concatenate_scene(source, "scene")
        where = "scene"
    elif isinstance(source, trimesh.Trimesh):
        mesh, where = source, "mesh"
    elif isinstance(source, (tuple, list)) and len(source) == 2:
        return mesh_from_arrays(source[0], source[1], flat=flat)
    else:
        raise InputError(f"cannot render {type(source).__name__}: give a mesh file path, a "
                         "trimesh.Trimesh or (vertices, faces) arrays")
    return _to_mesh_data(np.asarray(mesh.vertices), np.asarray(mesh.faces), where, flat,
                         source_mesh=mesh)


def mesh_from_arrays(vertices: Any, faces: Any, *, flat: bool = False,
                     source: str = "arrays") -> MeshData:
    try:
        vertices = np.asarray(vertices, dtype=np.float64)
        faces = np.asarray(faces)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{source}: vertices and faces must be numeric arrays ({exc})") from None
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InputError(f"{source}: vertices must have shape (V, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or (faces.size and faces.dtype.kind not in "iu"):
        raise InputError(f"{source}: faces must be integer triangles of shape (F, 3), "
                         f"got {faces.shape} {faces.dtype}")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise InputError(f"{source}: a face refers to a vertex that does not exist")
    return _to_mesh_data(vertices, faces, source, flat)


def _read(path: Path, max_memory: Any = None):
    if not path.exists():
        raise InputError(f"file not found: {path}")
    if path.is_dir():
        raise InputError(f"{path} is a folder, not a mesh file")
    reader = formats.by_extension(path, "mesh")
    if reader is None:
        raise InputError(f"unknown mesh format {path.suffix.lower() or '(no suffix)'!r} for "
                         f"{path} (known: {' '.join(s[1:] for s in MESH_SUFFIXES)})")
    return reader.load()(path, ReadOptions(max_memory=max_memory))


def read_mesh_file(path: Path, options: ReadOptions = ReadOptions()):
    """A mesh file through trimesh, as one ``trimesh.Trimesh`` (scenes flattened), once its
    header's counts are known to fit in the file and in memory."""
    suffix = path.suffix.lower()
    try:
        check_mesh_file(path, formats.by_extension(path, "mesh").name, options.max_memory)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    trimesh = _trimesh()
    try:
        with warnings.catch_warnings(), _quiet_logger("trimesh"), np.errstate(all="ignore"):
            # trimesh logs what it tries and fails (with tracebacks): the error below says it
            warnings.simplefilter("ignore")
            loaded = trimesh.load(str(path), force=None, process=False)
    except Exception as exc:  # every reader raises its own kinds; all mean a broken file
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"cannot read {path}: corrupt or truncated {suffix[1:].upper()} "
                         f"file ({detail})") from None
    if isinstance(loaded, trimesh.Scene):
        return _concatenate_scene(loaded, str(path))
    if not isinstance(loaded, trimesh.Trimesh):
        raise InputError(f"{path} holds no triangles (a {type(loaded).__name__})")
    return loaded


@contextmanager
def _quiet_logger(name: str):
    """Nothing from ``name`` or its children (whose level is the parent's) reaches stderr."""
    logger = logging.getLogger(name)
    level = logger.level
    logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        logger.setLevel(level)


def _concatenate_scene(scene, where: str):
    """Bake every node's transform and merge, so a glTF scene renders as it is laid out."""
    trimesh = _trimesh()
    meshes = [g for g in scene.dump() if isinstance(g, trimesh.Trimesh) and len(g.faces)]
    if not meshes:
        raise InputError(f"{where} holds no triangle meshes")
    return trimesh.util.concatenate(meshes)


def _to_mesh_data(vertices: np.ndarray, faces: np.ndarray, where: str, flat: bool,
                  source_mesh=None) -> MeshData:
    if len(vertices) == 0 or len(faces) == 0:
        raise InputError(f"{where}: the mesh is empty (no triangles)")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise InputError(f"{where}: {bad} vertices have NaN or infinite coordinates")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise InputError(f"{where}: not a triangle mesh in 3D (vertices {vertices.shape}, "
                         f"faces {faces.shape}): corrupt file?")
    if faces.dtype.kind not in "iu" or faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"{where}: a face refers to a vertex that does not exist (corrupt "
                         "file?)")
    used = vertices[np.unique(faces)]
    lo, hi = used.min(axis=0), used.max(axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float((hi - lo).max())
    if not math.isfinite(extent) or extent > float(np.finfo(np.float32).max):
        raise InputError(f"{where}: vertex coordinates span more than a float can hold "
                         f"({float(np.abs(used).max()):.3g}): corrupt file?")
    if not extent > 0:
        raise InputError(f"{where}: the mesh is degenerate (all its vertices are one point)")

    trimesh = _trimesh()
    # Merging duplicate corners (STL stores every triangle on its own) gives smooth normals;
    # trimesh keeps normals a file provides and computes angle-weighted ones otherwise.
    mesh = source_mesh if source_mesh is not None else trimesh.Trimesh(vertices, faces,
                                                                       process=False)
    with warnings.catch_warnings(), _quiet_logger("trimesh"), np.errstate(all="ignore"):
        # trimesh's merging casts and divides; on odd but finite data that only warns
        warnings.simplefilter("ignore")
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True, validate=False,
                               vertex_normals=_file_normals(mesh))
        areas = mesh.area_faces
        normals = np.asarray(mesh.vertex_normals, dtype=np.float64)
        face_normals = np.asarray(mesh.face_normals) if flat else None
    if not len(mesh.faces) or not (areas > 0).any():
        raise InputError(f"{where}: the mesh is degenerate (its triangles have no area)")
    unit_positions = (np.asarray(mesh.vertices) - lo) / extent
    normals = np.where(np.isfinite(normals), normals, 0.0)
    indices = np.asarray(mesh.faces, dtype=np.uint32)
    centre, radius = _bounding_sphere(unit_positions)
    data = MeshData(unit_positions.astype(np.float32), _unit(normals), indices, centre, radius,
                    extent, where)
    return _flatten(data, face_normals) if flat else data


def _file_normals(mesh):
    cached = getattr(mesh, "_cache", None)
    if cached is not None and "vertex_normals" in getattr(cached, "cache", {}):
        normals = np.asarray(mesh.vertex_normals)
        if normals.shape == mesh.vertices.shape and np.isfinite(normals).all():
            return normals
    return None


def _unit(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    return (vectors / np.where(length > 0, length, 1.0)).astype(np.float32)


def _bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """A tight sphere about the box centre: tighter than half the box diagonal, and stable."""
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
    return centre.astype(np.float64), max(radius, 1e-6)


def _flatten(data: MeshData, face_normals: np.ndarray | None = None) -> MeshData:
    """Split every triangle's corners so each carries its face's normal (flat shading)."""
    corners = data.positions[data.indices.reshape(-1)]
    if face_normals is None:
        tri = corners.reshape(-1, 3, 3).astype(np.float64)
        face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.repeat(_unit(np.asarray(face_normals, dtype=np.float64)), 3, axis=0)
    indices = np.arange(len(corners), dtype=np.uint32).reshape(-1, 3)
    return MeshData(corners, normals, indices, data.centre, data.radius, data.scale, data.source)


def bunny() -> MeshData:
    """The built-in Stanford bunny (see stipple/data/NOTICE.md)."""
    from importlib import resources
    raw = resources.files("stipple").joinpath("data", "bunny.npz").read_bytes()
    with np.load(_io.BytesIO(raw)) as archive:
        vertices = archive["vertices"].astype(np.float64)
        faces = archive["faces"].astype(np.int64)
    return mesh_from_arrays(vertices, faces, source="built-in bunny")
