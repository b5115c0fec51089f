"""Animations: turntables and camera paths of a mesh or a volume, as frames in Python or as an
MP4, WebM, GIF or folder of PNG frames.

``animate(source, style, **overrides)`` returns an ``Animation``: iterate it for the frames
(``StippleImage``), or ``save`` it. One renderer draws every frame, re-framed with
``Renderer.set_camera``: the mesh, the noise and the volume are uploaded once.
``AnimationOptions`` holds the parameters of the camera's motion; like ``Style`` its fields
carry the CLI's help and parsers, so ``stipple animate`` builds its flags from them.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterator

from ..camera import Camera
from ..errors import UsageError
from ..image import StippleImage
from ..progress import Progress
from ..render import MeshScene, Scene, check_dpi, resolve
from ..style import Style
from .frames import Timings, check_workers, draw_frames, write_frames
from .output import check_output, open_output
from .options import DEFAULT_FRAMES, DEFAULT_ORBIT, AnimationOptions, animation_fields
from .path import View, keyframe_views, load_path, turntable


def camera_views(options: AnimationOptions, camera: Camera, light) -> list[View]:
    """Every frame's camera and light for ``options``, starting from ``camera`` (its view,
    zoom, up and projection) and the style's ``light``."""
    if options.path is not None:
        return keyframe_views(load_path(options.path), camera, light, options.fps,
                              options.frames, options.light_follows)
    return turntable(camera, light, options.frames or DEFAULT_FRAMES,
                     orbit=DEFAULT_ORBIT if options.orbit is None else options.orbit,
                     elevation_to=options.elevation_to, zoom_to=options.zoom_to,
                     light_follows=options.light_follows)


# -- what is drawn -----------------------------------------------------------------------------

VOLUME_LOADING = ("shape", "dtype", "endian", "spacing", "series", "downsample")


def scene_kind(source: Any) -> str:
    """``mesh`` or ``volume``, from a file's format or an object's type, without loading it."""
    from ..io.mesh import MESH_SUFFIXES, MeshData

    if isinstance(source, (str, os.PathLike)):
        return "mesh" if Path(source).suffix.lower() in MESH_SUFFIXES else "volume"
    if isinstance(source, MeshData) or isinstance(source, (tuple, list)):
        return "mesh"
    try:
        import trimesh
        if isinstance(source, (trimesh.Trimesh, trimesh.Scene)):
            return "mesh"
    except ImportError:  # pragma: no cover - a dependency
        pass
    return "volume"


def default_camera(kind: str) -> Camera:
    """Meshes are seen with y up; volumes in their LPS patient frame with z (superior) up."""
    return Camera(up="z") if kind == "volume" else Camera()


def load_scene(source: Any, kind: str | None = None, volume_options=None, *,
               max_memory: Any = None, **loading: Any) -> Scene:
    """A Scene from a mesh or volume file path, or an object ``render`` or ``render_volume``
    takes; ``loading`` holds the volume loaders' ``shape``, ``dtype``, ``endian``, ``spacing``,
    ``series`` and ``downsample``; ``max_memory`` the memory budget files are checked against
    (``stipple.limits``)."""
    from ..io.mesh import load_mesh

    kind = kind or scene_kind(source)
    if kind == "mesh":
        given = sorted(k for k, v in loading.items()
                       if v not in (None, False) and k != "endian")
        if given or loading.get("endian", "little") != "little":
            raise UsageError(f"{given[0] if given else 'endian'} describes volume files; "
                             f"{source} is a mesh")
        return MeshScene(load_mesh(source, max_memory=max_memory))
    from ..volume import VolumeScene, as_field

    return VolumeScene(as_field(source, max_memory=max_memory, **loading), volume_options)


# -- the API -----------------------------------------------------------------------------------

class Animation:
    """The frames of a camera path over one scene: iterate for ``StippleImage`` frames (drawn
    as they are asked for), or ``save`` to a video or a folder of PNG frames. The input is
    loaded on first use (``scene``), after ``save`` has checked that the output can be
    written."""

    def __init__(self, source: Any, style: Style, views: list[View], fps: float,
                 dpi: float | None = None, *, kind: str | None = None, volume_options=None,
                 loading: dict[str, Any] | None = None, max_memory: Any = None):
        self.source, self.style, self.views, self.fps, self.dpi = source, style, views, fps, dpi
        self.kind = kind or scene_kind(source)
        self.volume_options, self.loading = volume_options, dict(loading or {})
        self.max_memory = max_memory
        self._scene: Scene | None = None

    @property
    def scene(self) -> Scene:
        if self._scene is None:
            self._scene = load_scene(self.source, self.kind, self.volume_options,
                                     max_memory=self.max_memory, **self.loading)
        return self._scene

    def __len__(self) -> int:
        return len(self.views)

    def __iter__(self) -> Iterator[StippleImage]:
        for frame in draw_frames(self.scene, self.style, self.views, self.dpi):
            yield frame.image

    @property
    def size(self) -> tuple[int, int]:
        return self.views[0].camera.size

    def save(self, path: str | os.PathLike, *, workers: int = 1, depth: bool = False,
             progress: bool | Progress | None = False, ray=None) -> Timings:
        """Write ``.mp4``, ``.webm``, ``.gif`` or a folder of PNG frames (by ``path``), with
        ``workers`` processes drawing, or actors on a Ray cluster (``ray``: a
        ``stipple.cluster.RayOptions``); ``depth`` also writes each frame's depth map (frame
        folders); ``progress`` as for ``render`` (a bar with frames per second and the time
        left). Returns where the time went. Nothing is left at ``path`` on failure."""
        kind = check_output(path, self.size, self.style.transparent)
        path = Path(path)
        if depth and kind != "frames":
            raise UsageError("--depth writes depth maps beside PNG frames: give a folder")
        workers = check_workers(workers)
        scene = self.scene
        sink = open_output(path, kind, self.size, self.fps, len(self.views), depth=depth)
        meta = {"fps": self.fps, "size": list(self.size), "count": len(self.views)}
        return write_frames(scene, self.style, self.views, sink, meta=meta, dpi=self.dpi,
                            workers=workers, depth=depth, progress=progress, ray=ray)


def split_animation_overrides(overrides: dict[str, Any]):
    """(AnimationOptions fields, VolumeOptions fields, volume loading keywords, the rest)."""
    from ..volume import volume_fields

    groups: tuple[dict, dict, dict, dict] = ({}, {}, {}, {})
    animation, volume = set(animation_fields()), set(volume_fields())
    for key, value in overrides.items():
        index = (0 if key in animation else 1 if key in volume
                 else 2 if key in VOLUME_LOADING else 3)
        groups[index][key] = value
    return groups


def animate(source: Any, style: Style | str | None = None, camera: Camera | None = None, *,
            dpi: float | None = None, options: AnimationOptions | None = None,
            max_memory: Any = None, **overrides: Any) -> Animation:
    """An animation of a mesh or a volume (a file path, or any object ``render`` or
    ``render_volume`` takes). Keyword overrides set AnimationOptions fields (``frames``,
    ``orbit``, ``path``, ...), VolumeOptions fields, the volume loaders' ``shape``/``dtype``/
    ``endian``/``spacing``/``series``, and Style or Camera fields::

        for image in stipple.animate("bunny.ply", frames=36, size=(400, 300)):
            ...
        stipple.animate("ct.nrrd", ranges=["300:"], orbit=90).save("ct.mp4")

    The options are checked when it is called, the input is loaded on first use, and frames
    are drawn as they are asked for."""
    motion, volume_changes, loading, rest = split_animation_overrides(overrides)
    options = (options or AnimationOptions()).replace(**motion)
    kind = scene_kind(source)
    if kind == "mesh" and volume_changes:
        raise UsageError(f"{sorted(volume_changes)[0]!r} is a volume option; the input is a "
                         "mesh")
    style, camera = resolve(style, camera if camera is not None else default_camera(kind),
                            **rest)
    check_dpi(dpi)
    views = camera_views(options, camera, style.light)
    volume_options = None
    if kind == "volume":
        from ..volume import VolumeOptions

        volume_options = VolumeOptions().replace(**volume_changes)
    elif any(v not in (None, False) for k, v in loading.items() if k != "endian"):
        given = sorted(k for k, v in loading.items()
                       if v not in (None, False) and k != "endian")
        raise UsageError(f"{given[0]!r} describes volume files; the input is a mesh")
    return Animation(source, style, views, options.fps, dpi, kind=kind,
                     volume_options=volume_options, loading=loading, max_memory=max_memory)


__all__ = ["Animation", "AnimationOptions", "animate", "animation_fields", "camera_views",
           "load_scene", "scene_kind"]
