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
from functools import cached_property
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from ..progress import Progress
from . import formats, mesh_arrays
from .base import MeshArrays, ReadOptions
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
    # whether the triangles bound solids seen from outside, where known in advance; None:
    # found out by ``encloses`` when first asked
    solid: bool | None = None

    @property
    def triangle_count(self) -> int:
        return int(len(self.indices))

    @cached_property
    def encloses(self) -> bool:
        """Whether the triangles bound solids seen from outside (mesh_arrays.encloses), so
        that back faces never show and the scene pass culls them (passes/surface_pass.py; the
        viewer too, told by stipple view). Checked when a scene pass is made or the mesh is
        served, not on loading: about 0.02 s for the bunny, 0.3 s for a million triangles."""
        if self.solid is not None:
            return self.solid
        return mesh_arrays.encloses(self.positions, self.indices)


def _trimesh():
    import trimesh
    return trimesh


def load_mesh(source: Any, *, flat: bool = False, max_memory: Any = None,
              progress: Progress | None = None) -> MeshData:
    """A path, a ``trimesh.Trimesh`` / ``trimesh.Scene``, a ``(vertices, faces)`` pair, or a
    ``MeshData`` (returned as it is unless ``flat`` asks for face normals).

    A file whose header announces more than the file or memory holds is refused before it is
    read (``stipple.limits``; ``max_memory``, e.g. ``"4G"``, replaces the memory budget).
    ``progress`` (a ``stipple.progress.Progress``), where given, shows the read (in bytes,
    for binary PLY and STL) and the preparation.
    """
    if isinstance(source, MeshData):
        return source if not flat else _flatten(source)
    if isinstance(source, (tuple, list)) and len(source) == 2:
        with _task(progress, "preparing the mesh") as task:
            return mesh_from_arrays(source[0], source[1], flat=flat, progress=task)
    if isinstance(source, (str, os.PathLike)):
        with _task(progress, f"loading {source}") as task:
            loaded = _read(Path(source), max_memory, task)
        where = str(source)
    else:
        trimesh = _trimesh()
        if isinstance(source, trimesh.Scene):
            loaded, where = _concatenate_scene(source, "scene"), "scene"
        elif isinstance(source, trimesh.Trimesh):
            loaded, where = source, "mesh"
        else:
            raise InputError(f"cannot render {type(source).__name__}: give a mesh file path, a "
                             "trimesh.Trimesh or (vertices, faces) arrays")
    if isinstance(loaded, MeshArrays):
        vertices, faces, normals = loaded.vertices, loaded.faces, loaded.normals
    else:
        vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
        normals = _file_normals(loaded)
    del loaded
    with _task(progress, "preparing the mesh") as task:
        return prepare_mesh(vertices, faces, where, flat, normals=normals, progress=task)


@contextmanager
def _task(progress: Progress | None, description: str):
    """A line of ``progress`` for one step (its ``update(done, total)`` the callback), or None
    without a display."""
    if progress is None or not progress.enabled:
        yield None
        return
    with progress.task(description) as task:
        yield task.update


def mesh_from_arrays(vertices: Any, faces: Any, *, flat: bool = False,
                     source: str = "arrays",
                     progress: Callable[[float, float], None] | None = None) -> MeshData:
    """float32 (or float64) vertices and integer faces; float32 vertices and 32-bit faces are
    used without a copy of their own."""
    try:
        vertices = np.asarray(vertices)
        if vertices.dtype.kind not in "f":
            vertices = vertices.astype(np.float64)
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
    return prepare_mesh(vertices, faces, source, flat, progress=progress)


def _read(path: Path, max_memory: Any = None,
          progress: Callable[[float, float], None] | None = None):
    """A trimesh.Trimesh, or the ``MeshArrays`` of a format stipple reads itself. A reader of
    its own returns None for files it leaves to trimesh (ASCII PLY, polygons)."""
    if not path.exists():
        raise InputError(f"file not found: {path}")
    if path.is_dir():
        raise InputError(f"{path} is a folder, not a mesh file")
    reader = formats.by_extension(path, "mesh")
    if reader is None:
        raise InputError(f"unknown mesh format {path.suffix.lower() or '(no suffix)'!r} for "
                         f"{path} (known: {' '.join(s[1:] for s in MESH_SUFFIXES)})")
    options = ReadOptions(max_memory=max_memory, progress=progress)
    loaded = reader.load()(path, options)
    return loaded if loaded is not None else read_mesh_file(path, options)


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


def prepare_mesh(vertices: np.ndarray, faces: np.ndarray, where: str, flat: bool = False,
                 normals: np.ndarray | None = None,
                 progress: Callable[[float, float], None] | None = None) -> MeshData:
    """Check the arrays and make them ready to draw (``stipple.io.mesh_arrays``): positions in
    the unit cube and unit normals in float32 (the file's own ``normals`` where it has them,
    else angle-weighted smooth normals over merged corners), uint32 indices, the bounding
    sphere. Every pass goes a chunk at a time: no float64 copy of the mesh is made."""
    if len(vertices) == 0 or len(faces) == 0:
        raise InputError(f"{where}: the mesh is empty (no triangles)")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise InputError(f"{where}: not a triangle mesh in 3D (vertices {vertices.shape}, "
                         f"faces {faces.shape}): corrupt file?")
    bad = mesh_arrays.all_finite(vertices)
    if bad:
        raise InputError(f"{where}: {bad} vertices have NaN or infinite coordinates")
    if faces.dtype.kind not in "iu" or faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"{where}: a face refers to a vertex that does not exist (corrupt "
                         "file?)")
    report = _stages(progress)
    used = mesh_arrays.referenced(faces, len(vertices))
    lo, hi = mesh_arrays.bounds(vertices, used)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float((hi - lo).max())
    if not math.isfinite(extent) or extent > float(np.finfo(np.float32).max):
        largest = float(max(np.abs(lo).max(), np.abs(hi).max()))
        raise InputError(f"{where}: vertex coordinates span more than a float can hold "
                         f"({largest:.3g}): corrupt file?")
    if not extent > 0:
        raise InputError(f"{where}: the mesh is degenerate (all its vertices are one point)")
    if normals is not None and (normals.shape != vertices.shape
                                or mesh_arrays.all_finite(normals)):
        normals = None  # normals the file gets wrong: computed instead
    indices = mesh_arrays.as_indices(faces)
    if used.all():
        positions = mesh_arrays.to_unit_cube(vertices, lo, extent)
    else:  # vertices no triangle uses are left out
        positions = mesh_arrays.to_unit_cube(vertices, lo, extent, used)
        indices = mesh_arrays.compact(indices, used)
        if normals is not None:
            normals = normals[used]
    del used
    report(0.1)
    if normals is not None:
        normals = mesh_arrays.normalise(np.array(normals, dtype=np.float32))
        has_area = mesh_arrays.has_area(positions, indices)
    else:
        # corners stored once per triangle (STL) are joined, so normals are smooth across them
        merged = mesh_arrays.merge_duplicates(positions, indices)
        if merged is not None:
            positions, indices = merged
        report(0.3)
        normals, has_area = mesh_arrays.smooth_normals(
            positions, indices, report=lambda done: report(0.3 + 0.6 * done))
    if not has_area:
        raise InputError(f"{where}: the mesh is degenerate (its triangles have no area)")
    centre, radius = mesh_arrays.bounding_sphere(positions)
    report(1.0)
    data = MeshData(positions, normals, indices, centre, radius, extent, where)
    return _flatten(data) if flat else data


def _stages(progress: Callable[[float, float], None] | None) -> Callable[[float], None]:
    """``progress`` as a function of the fraction done (a no-op without one)."""
    if progress is None:
        return lambda done: None
    return lambda done: progress(done, 1.0)


def _file_normals(mesh):
    cached = getattr(mesh, "_cache", None)
    if cached is not None and "vertex_normals" in getattr(cached, "cache", {}):
        normals = np.asarray(mesh.vertex_normals)
        if normals.shape == mesh.vertices.shape and np.isfinite(normals).all():
            return normals
    return None


def _flatten(data: MeshData) -> MeshData:
    """Split every triangle's corners so each carries its face's normal (flat shading)."""
    corners = data.positions[data.indices.reshape(-1)]
    normals = np.repeat(mesh_arrays.face_normals(data.positions, data.indices), 3, axis=0)
    indices = np.arange(len(corners), dtype=np.uint32).reshape(-1, 3)
    # the same surface with its corners split: it encloses what the shared corners did (and
    # the check joins the corners again where that is not yet known)
    return MeshData(corners, normals, indices, data.centre, data.radius, data.scale, data.source,
                    data.solid)


def bunny() -> MeshData:
    """The built-in Stanford bunny (see stipple/data/NOTICE.md)."""
    from importlib import resources
    raw = resources.files("stipple").joinpath("data", "bunny.npz").read_bytes()
    with np.load(_io.BytesIO(raw)) as archive:
        vertices = archive["vertices"].astype(np.float64)
        faces = archive["faces"].astype(np.int64)
    return mesh_from_arrays(vertices, faces, source="built-in bunny")
