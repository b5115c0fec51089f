"""The Python API for surfaces: ``render(mesh, style=..., **overrides)``.

The flow is one way: load -> normalise -> style and camera -> noise -> passes -> image. Each step
is a function or an object you can use alone. A ``Scene`` (``MeshScene`` here, ``VolumeScene``
in ``stipple.volume``) is loaded data that can make its ``Renderer``; ``draw`` is the one path
from a scene, a style and a camera to a picture that ``render``, ``render_volume``, the demo
and the bench share. A renderer keeps the GPU objects of one scene, and ``set_camera`` re-frames
it without uploading anything again, so re-drawing (the benchmark, an animation) costs only the
passes.
"""

from __future__ import annotations

import abc
from functools import cached_property
from typing import Any, Callable, NamedTuple, Protocol

import numpy as np

from .camera import Camera, box_corners, camera_fields, frame
from .errors import GPUError, UsageError
from .gpu.context import capabilities, get_context, per_sample_shading
from .gpu.programs import column_major, set_uniforms
from .image import StippleImage
from .io.mesh import MeshData, load_mesh
from .options import length_to_pixels
from .passes.gbuffer import GBuffer
from .passes.surface_pass import SurfacePass
from .progress import Progress, progress_for
from .style import Style, aa_mode, load_style, style_fields


def resolve(style: Style | str | None = None, camera: Camera | None = None,
            **overrides: Any) -> tuple[Style, Camera]:
    """A style (preset name, file path or Style) and a camera with keyword overrides applied.

    Overrides name Style or Camera fields (``gamma=2.0``, ``size=(800, 600)``).
    """
    style = load_style(style)
    camera = camera if camera is not None else Camera()
    style_keys, camera_keys = set(style_fields()), set(camera_fields())
    unknown = sorted(set(overrides) - style_keys - camera_keys)
    if unknown:
        raise UsageError(f"unknown parameter {unknown[0]!r}")
    style_changes = {k: v for k, v in overrides.items() if k in style_keys}
    camera_changes = {k: v for k, v in overrides.items() if k in camera_keys}
    if style_changes:
        style = style.replace(**style_changes)
    if camera_changes:
        camera = camera.replace(**camera_changes)
    return style, camera


def _size_limit() -> int:
    """The most pixels a side a render target may have on this driver."""
    caps = capabilities()
    return min(caps.max_texture_size, caps.max_renderbuffer_size)


def check_size(size: tuple[int, int]) -> None:
    limit = _size_limit()
    if max(size) > limit:
        raise UsageError(f"--size {size[0]}x{size[1]} is beyond the driver's maximum of "
                         f"{limit} pixels a side")


def _megapixels(box: tuple[int, int, int, int] | None, size: tuple[int, int]) -> float:
    width, height = (box[2], box[3]) if box is not None else size
    return width * height / 1e6


def check_supersampled_size(size: tuple[int, int], factor: int) -> None:
    """``--aa ssaa:K`` renders K times larger: refuse, with what to do instead, when that is
    beyond the driver."""
    limit = _size_limit()
    width, height = size[0] * factor, size[1] * factor
    if max(width, height) > limit:
        largest = limit // factor
        raise UsageError(f"--aa ssaa:{factor} at {size[0]}x{size[1]} needs a {width}x{height} "
                         f"buffer, beyond the driver's maximum of {limit} pixels a side: keep "
                         f"--size within {largest} pixels a side, or use a smaller K, "
                         "msaa, tangent or analytic")


def check_multisampling(samples: int) -> None:
    """``--aa msaa:K`` needs K samples on every G-buffer format and per-sample shading; without
    the latter MSAA shades once per pixel and leaves stipples two-valued, so it is refused."""
    # imported here, at call time, so that a test can stand in for the driver
    from .gpu.context import per_sample_shading_available

    info = get_context().info
    limit = min(int(info.get(key, 0) or capabilities().max_samples) for key in (
        "GL_MAX_SAMPLES", "GL_MAX_COLOR_TEXTURE_SAMPLES", "GL_MAX_DEPTH_TEXTURE_SAMPLES"))
    if samples > limit:
        raise GPUError(f"--aa msaa:{samples}: this driver allows at most {limit} samples "
                       f"per pixel")
    if not per_sample_shading_available():
        raise GPUError(f"--aa msaa:{samples} needs per-sample shading (OpenGL 4.0 or "
                       "GL_ARB_sample_shading), which this driver lacks: MSAA alone shades "
                       "once per pixel and leaves stipples black and white; use ssaa:K instead")


def check_dpi(dpi: float | None) -> None:
    if dpi is not None and not (dpi > 0):
        raise UsageError(f"--dpi must be positive, got {dpi}")


def noise_scale_for(style: Style, pixels_per_unit: float, dpi: float | None) -> float:
    """Texture periods per object unit, so one texel spans ``dot_size`` pixels at the default
    framing, or ``noise_scale`` texels span the object."""
    if style.noise_scale is not None:
        texels_per_unit = style.noise_scale
    else:
        dot_pixels = length_to_pixels(style.dot_size, dpi, "--dot-size")
        texels_per_unit = pixels_per_unit / dot_pixels
    return texels_per_unit / style.noise_res


class PostPasses(NamedTuple):
    msaa: Any       # MultisampleResolve or None
    silhouette: Any  # SilhouettePass or None
    ssaa: Any       # SupersampleResolve or None


class Renderer(abc.ABC):
    """Views of one scene: a scene pass fills the G-buffer, post passes finish the picture.

    Subclasses (surfaces here, volumes in ``stipple.volume``) provide ``scene_pass`` and the
    bounding sphere; everything after the G-buffer (silhouettes, anti-aliasing resolve,
    read-back) is shared, so both kinds of scene get the same look. ``set_camera`` and
    ``set_light`` change the view between draws; what depends on the view (the framing, the
    screen boxes the post passes are scissored to, the order a surface's cells are drawn in)
    is redone on the next draw, and only when the view has changed; nothing is uploaded again.
    A renderer is a context manager: leaving the ``with`` block releases its GPU objects.
    """

    def __init__(self, style: Style, camera: Camera, centre: np.ndarray, radius: float,
                 dpi: float | None = None):
        self.ctx = get_context()
        check_size(camera.size)
        self.style, self.camera, self.dpi = style, camera, dpi
        self.centre, self.radius = np.asarray(centre, dtype=np.float64), float(radius)
        # The framing and the noise scale are those of the output picture, so a G-buffer K
        # times larger (ssaa) keeps dot sizes and line widths in output pixels.
        self.framing = frame(camera, self.centre, self.radius)
        self.noise_scale = noise_scale_for(style, self.framing.pixels_per_unit, dpi)
        self.light: tuple[float, ...] | None = None  # None: the style's
        self.aa_kind, self.aa_count = aa_mode(style.aa)
        self.scale = self.aa_count if self.aa_kind == "ssaa" else 1
        samples = self.aa_count if self.aa_kind == "msaa" else 0
        self.render_size = (camera.size[0] * self.scale, camera.size[1] * self.scale)
        if self.scale > 1:
            check_supersampled_size(camera.size, self.scale)
        if samples:
            check_multisampling(samples)
        self.line_pixels = (length_to_pixels(style.line_width, dpi, "--line-width")
                            if style.silhouettes else 0.0)
        self.gbuffer = GBuffer(self.ctx, self.render_size, samples=samples)
        self.released = False

    def set_camera(self, camera: Camera) -> None:
        """Frame the scene for ``camera`` from the next draw on. The picture size is that of
        the G-buffer and cannot change; everything else (view, zoom, up, projection) can."""
        if camera == self.camera:
            return
        if camera.size != self.camera.size:
            raise UsageError(f"a renderer draws at {self.camera.size[0]}x"
                             f"{self.camera.size[1]}: make a new one for "
                             f"{camera.size[0]}x{camera.size[1]}")
        self.camera = camera
        self.framing = frame(camera, self.centre, self.radius)
        self.noise_scale = noise_scale_for(self.style, self.framing.pixels_per_unit, self.dpi)
        self.__dict__.pop("_stages", None)  # the screen boxes belong to the old view

    def set_light(self, light: tuple[float, float, float] | None) -> None:
        """The camera-space light direction from the next draw on (None: the style's)."""
        self.light = None if light is None else tuple(float(v) for v in light)

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> bool:
        self.release()
        return False

    @cached_property
    def post(self) -> PostPasses:
        """The passes after the scene pass, made on first use (the subclass has made its scene
        pass by then): msaa resolve -> silhouettes -> ssaa resolve, each only where the style
        asks for it."""
        from .passes.resolve_pass import MultisampleResolve, SupersampleResolve
        from .passes.silhouette_pass import SilhouettePass

        style = self.style
        samples = self.gbuffer.samples
        msaa = silhouette = ssaa = None
        if samples:
            msaa = MultisampleResolve(self.ctx, samples, self.render_size, style.transparent,
                                      style.silhouettes)
        if style.silhouettes:
            # scene passes that put the view depth in the normal's alpha save a fetch per tap
            from_texture = not getattr(self.scene_pass(), "writes_view_depth", False)
            silhouette = SilhouettePass(self.ctx, style, self.render_size,
                                        self.line_pixels * self.scale,
                                        depth_from_texture=from_texture)
        if self.scale > 1:
            ssaa = SupersampleResolve(self.ctx, self.scale, self.camera.size, style.transparent)
        return PostPasses(msaa, silhouette, ssaa)

    @abc.abstractmethod
    def scene_pass(self):
        """The pass that fills the G-buffer (``render(gbuffer, framing, noise_scale, light)``)."""

    def object_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """An object-space box holding everything the scene pass draws: by default the cube
        around the bounding sphere; subclasses may give a tighter one."""
        return self.centre - self.radius, self.centre + self.radius

    def screen_box(self, margin: int = 0, scale: int = 1) -> tuple[int, int, int, int] | None:
        """The G-buffer pixels (x, y, width, height) the object can cover, grown by ``margin``,
        or with ``scale`` the output pixels holding them: post passes that have nothing to do
        on bare paper are scissored to it. None where the box reaches behind the camera (then
        the whole picture)."""
        lo, hi = (np.asarray(v, dtype=np.float64) for v in self.object_bounds())
        clip = box_corners(lo, hi) @ (self.framing.projection @ self.framing.model_view).T
        if (clip[:, 3] <= 1e-9).any():
            return None
        ndc = clip[:, :2] / clip[:, 3:4]
        size = np.array(self.render_size, dtype=np.float64)
        pixels = (ndc * 0.5 + 0.5) * size
        x0, y0 = np.floor((np.maximum(pixels.min(axis=0) - margin, 0)) / scale).astype(int)
        x1, y1 = np.ceil(np.minimum(pixels.max(axis=0) + margin, size) / scale).astype(int)
        if x1 <= x0 or y1 <= y0:
            return (0, 0, 0, 0)
        return int(x0), int(y0), int(x1 - x0), int(y1 - y0)

    def passes(self) -> list[tuple[str, Callable[[], None], float]]:
        """The frame as (pass name, run it, megapixels it writes), in order: ``draw`` runs them,
        the benchmark times them one by one."""
        return self._stages

    @cached_property
    def _stages(self) -> list[tuple[str, Callable[[], None], float]]:
        # made on the first draw of a view; set_camera drops it
        msaa, silhouette, ssaa = self.post
        stages = [("scene", self._scene, _megapixels(None, self.render_size))]
        # Post passes are scissored to the object's box on screen: bare paper needs no work.
        if msaa is not None:
            box = self.screen_box(margin=1)
            stages.append(("msaa_resolve", lambda box=box: msaa.render(self.gbuffer, box),
                           _megapixels(box, self.render_size)))
        if silhouette is not None:
            gbuffer = msaa.target if msaa is not None else self.gbuffer
            box = self.screen_box(margin=sum(silhouette.reach) + 1)
            stages.append(("silhouettes",
                           lambda box=box: silhouette.render(gbuffer, self.framing, box),
                           _megapixels(box, self.render_size)))
        if ssaa is not None:
            line_margin = sum(silhouette.reach) if silhouette is not None else 0
            box = self.screen_box(margin=line_margin + self.scale, scale=self.scale)
            stages.append(("ssaa_resolve",
                           lambda box=box: ssaa.render(self.gbuffer.colour, box),
                           _megapixels(box, self.camera.size)))
        return stages

    def _scene(self) -> None:
        scene = self.scene_pass()
        program = getattr(scene, "program", None)
        if program is not None:
            # tangent-plane anti-aliasing builds its disc in object space (lib/stipple.glsl)
            view_to_object = self.framing.model_view[:3, :3].T
            set_uniforms(program, {"u_view_to_object": column_major(view_to_object)})
        with per_sample_shading(self.ctx, self.aa_kind == "msaa"):
            scene.render(self.gbuffer, self.framing, self.noise_scale, self.light)

    def report_progress(self, progress: Callable[[int, int], None] | None) -> None:
        """Have the scene pass call ``progress(done, total)`` as it draws, where it can split
        its work (the volume pass does); others ignore it."""

    def draw(self) -> None:
        """Run every pass; the picture stays on the GPU until ``read``."""
        for _name, run, _megapixels in self.passes():
            run()

    def output_texture(self):
        """The RGBA8 texture holding the finished picture (paper brightness, coverage)."""
        msaa, _silhouette, ssaa = self.post
        if ssaa is not None:
            return ssaa.output
        if msaa is not None:
            return msaa.target.colour
        return self.gbuffer.colour

    def finish(self) -> None:
        self.ctx.finish()

    def read(self) -> StippleImage:
        texture = self.output_texture()
        width, height = texture.size
        raw = texture.read(alignment=1)
        rgba = np.frombuffer(raw, dtype=np.uint8).reshape(height, width, 4)[::-1]
        grey = rgba[..., 0]
        if self.style.transparent:
            return StippleImage(np.dstack([grey, rgba[..., 3]]), self.dpi)
        return StippleImage(grey, self.dpi)

    def read_depth(self) -> np.ndarray:
        """The depth buffer of the last draw at the output size, H×W float32 window depth
        (0 near, 1 far and on bare paper), top row first: what ``stipple.metrics`` reprojects
        with. With ``ssaa`` the sample nearest each output pixel's centre."""
        msaa = self.post.msaa
        if msaa is not None and not msaa.geometry:
            raise UsageError("depth maps of --aa msaa:K are resolved only with --silhouettes")
        depth = (msaa.target if msaa is not None else self.gbuffer).depth
        width, height = depth.size
        values = np.frombuffer(depth.read(alignment=1), dtype=np.float32).reshape(height, width)
        if self.scale > 1:
            values = values[self.scale // 2::self.scale, self.scale // 2::self.scale]
        return np.ascontiguousarray(values[::-1])

    def release(self) -> None:
        """Release the GPU objects (once; a second call does nothing)."""
        if self.released:
            return
        self.released = True
        self._release()

    def _release(self) -> None:
        for post in self.__dict__.get("post", ()):  # only if they were made
            if post is not None:
                post.release()
        self.gbuffer.release()


class SurfaceRenderer(Renderer):
    """A triangle mesh drawn by the surface pass."""

    def __init__(self, mesh: MeshData, style: Style, camera: Camera, dpi: float | None = None):
        if style.flat:
            mesh = load_mesh(mesh, flat=True)
        super().__init__(style, camera, mesh.centre, mesh.radius, dpi)
        self.mesh = mesh
        self.surface = SurfacePass(self.ctx, mesh, style)

    def scene_pass(self):
        return self.surface

    @cached_property
    def _mesh_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        # once: a dense mesh takes milliseconds
        return self.mesh.positions.min(axis=0), self.mesh.positions.max(axis=0)

    def object_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._mesh_bounds

    def _release(self) -> None:
        self.surface.release()
        super()._release()


class Scene(Protocol):
    """Data ready to draw: a mesh (``MeshScene``) or a volume (``stipple.volume.VolumeScene``).
    It knows the camera it is seen with by default and makes the renderer that draws it."""

    def default_camera(self) -> Camera: ...

    def renderer(self, style: Style, camera: Camera, dpi: float | None = None) -> Renderer: ...


class MeshScene:
    """A loaded triangle mesh (``MeshData``)."""

    def __init__(self, mesh: MeshData):
        self.mesh = mesh

    def default_camera(self) -> Camera:
        return Camera()

    def renderer(self, style: Style, camera: Camera, dpi: float | None = None) -> Renderer:
        return SurfaceRenderer(self.mesh, style, camera, dpi)


def draw(scene: Scene, style: Style, camera: Camera, dpi: float | None = None, *,
         progress: bool | Progress | None = None) -> StippleImage:
    """One picture of ``scene``: check, make the renderer, draw, read back, release.
    ``progress`` as for ``render``; a scene pass that can say how far it is (volumes) reports
    to it as the draw goes."""
    check_dpi(dpi)
    with progress_for(progress) as shown:
        with scene.renderer(style, camera, dpi) as renderer:
            with shown.task("rendering") as task:
                renderer.report_progress(task if shown.enabled else None)
                renderer.draw()
                return renderer.read()


def render(mesh: Any, style: Style | str | None = None, camera: Camera | None = None, *,
           dpi: float | None = None, progress: bool | Progress | None = None,
           max_memory: Any = None, **overrides: Any) -> StippleImage:
    """Render ``mesh`` (a path, a trimesh.Trimesh, (vertices, faces) or MeshData) as a stipple
    drawing. ``style`` is a preset name, a style file or a Style; keyword overrides set single
    Style or Camera fields, e.g. ``render("bunny.ply", "charcoal", gamma=2.7, size=(800, 600))``.
    ``progress`` (default: when stderr is a terminal) shows the load and the render on stderr
    when they take more than a couple of seconds (``stipple.progress``); ``max_memory``
    (bytes, or ``"4G"``) replaces the memory budget a mesh file is checked against before it
    is read (``stipple.limits``).
    """
    style, camera = resolve(style, camera, **overrides)
    check_dpi(dpi)
    with progress_for(progress) as shown:
        data = load_mesh(mesh, max_memory=max_memory, progress=shown)
        return draw(MeshScene(data), style, camera, dpi, progress=shown)
