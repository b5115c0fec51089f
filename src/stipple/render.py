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
import dataclasses
import math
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
from .passes.dots import tile_capacity, tile_size
from .passes.gbuffer import GBuffer
from .passes.shading import (DENSEST_SPACING, FINER_COPIES_FROM, FINEST_CELL_PIXELS, DotScale,
                             bind_dots, pixel_world, round_dots, screen_texel_uniforms,
                             style_defines)
from .passes.surface_pass import SurfacePass
from .progress import Progress, progress_for
from .style import DOT_PIXELS_RANGE, Style, aa_mode, load_style, style_fields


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


def dot_pixels_for(style: Style, dpi: float | None) -> float:
    """``--dot-size`` in output pixels, refused outside 1 to 64 pixels."""
    pixels = length_to_pixels(style.dot_size, dpi, "--dot-size")
    lo, hi = DOT_PIXELS_RANGE
    if not lo <= pixels <= hi:
        raise UsageError(f"--dot-size must be {lo:g} to {hi:g} pixels, got {pixels:g} pixels")
    return pixels


def check_round_dot_modes(style: Style) -> None:
    """Round dots are discs on the page: the modes that anti-alias the texel test inside it do
    not apply to them."""
    aa, _count = aa_mode(style.aa)
    if aa in ("msaa", "tangent"):
        raise UsageError(f"--aa {style.aa} cannot anti-alias round dots: use --aa analytic "
                         "(smooth disc edges) or ssaa:K, or --dots texel")
    if style.noise_scale is not None:
        raise UsageError("--noise-scale sets texel dots: give --dot-size for round dots, or "
                         "--dots texel")


ZOOM_IN_ROOM = 2.0  # the default framing's finest cells still suit views this much closer


def dot_cell(framing, centre: np.ndarray, radius: float, height: int,
             dot_pixels: float) -> float:
    """The object units of the point set's finest cells (level 0, shaders/lib/dots.glsl) for
    the default ``framing`` and dots ``dot_pixels`` wide: the power of two (over the set's
    CELLS) at or below the finest spacing the search draws (FINEST_CELL_PIXELS, or
    DENSEST_SPACING of a diameter for large dots) at the nearest depth the object reaches
    there, over ZOOM_IN_ROOM. No finer: finer cells would only shrink the period of the set,
    which light tones, drawn from its coarse levels, would show as a repeating pattern.
    Farther parts, lighter tones and views from farther away use the coarser levels; views
    closer than ZOOM_IN_ROOM blend in copies of the set at 1/2, 1/4, ... of its scale
    (shaders/lib/dots.glsl)."""
    from .pointset import CELLS

    world = nearest_pixel_world(framing, centre, radius, height) * densest_spacing(dot_pixels)
    return float(2.0 ** np.floor(np.log2(world / ZOOM_IN_ROOM * CELLS)) / CELLS)


def densest_spacing(dot_pixels: float) -> float:
    """The finest spacing the round-dot search draws, in pixels (shaders/lib/dots.glsl)."""
    return max(FINEST_CELL_PIXELS, DENSEST_SPACING * dot_pixels)


def nearest_pixel_world(framing, centre: np.ndarray, radius: float, height: int) -> float:
    """The object units a pixel spans at the nearest depth the bounding sphere reaches (from
    its centre's depth, so whichever way the view turns): the smallest of any pixel's."""
    base, per_depth = pixel_world(framing.projection, height)
    depth = -(framing.model_view @ np.append(np.asarray(centre, dtype=np.float64), 1.0))[2]
    return base + per_depth * max(depth - radius, framing.near)


def octaves_closer(cell: float, pixel_world: float, dot_pixels: float) -> float:
    """How many octaves of scale a pixel spanning ``pixel_world`` is closer than level-0 cells
    of ``cell`` suit: from FINER_COPIES_FROM of the densest spacing on (above 0), the search
    blends in finer copies of the point set, the fraction telling how far the finer one has
    come in (shaders/lib/dot_tone.glsl octaves_closer, unclamped)."""
    return float(np.log2(cell / (FINER_COPIES_FROM * densest_spacing(dot_pixels)
                                 * pixel_world)))


def close_up(framing, centre: np.ndarray, radius: float, height: int, dot_pixels: float,
             cell: float) -> bool:
    """Whether a pixel of ``framing`` may be close enough for the search to blend in finer
    copies of the point set (octaves_closer above 0 at the nearest depth): then its close-up
    variant runs (DOT_FINER_COPIES, shaders/lib/dots.glsl), which draws exactly the same dots
    wherever no pixel is."""
    world = nearest_pixel_world(framing, centre, radius, height)
    return octaves_closer(cell, world, dot_pixels) > 0.0


def guard_pixels(dot_pixels: float, analytic: bool, room: int | None = None) -> int:
    """Round dots: the G-buffer pixels drawn beyond each edge of the picture and cropped when it
    is read, so that the dots just outside the frame are there as they would be on a larger
    picture: those centred there still reach into it, and they still thin the dots just
    inside (without them the outermost rows lack the part of every disc centred outside, and
    the rows within a thinning distance inside hold more dots than the middle). Three tiles:
    the thinning looks two tiles around each dot, and the guard's own dots then see most of
    their neighbours. Rounded up to whole tiles and whole 2x2 pixel quads, so the tiles and
    the quads (whose derivatives the search takes) fall on the picture where they would
    without it. At most ``room`` pixels, in the same steps."""
    tile = tile_size(dot_pixels, analytic)
    step = tile * 2 // math.gcd(tile, 2)
    guard = -(-3 * tile // step) * step
    if room is not None:
        guard = min(guard, max(room, 0) // step * step)
    return guard


def guarded(framing, size: tuple[int, int], guard: int):
    """``framing`` of a picture of ``size`` pixels widened by ``guard`` pixels beyond each edge:
    the projection of the larger target that holds the same picture in its middle."""
    if guard == 0:
        return framing
    widen = np.diag([size[0] / (size[0] + 2.0 * guard), size[1] / (size[1] + 2.0 * guard),
                     1.0, 1.0])
    return dataclasses.replace(framing, projection=widen @ framing.projection)


def noise_scale_for(style: Style, pixels_per_unit: float, dpi: float | None) -> float:
    """Texture periods per object unit, so one texel spans ``dot_size`` pixels at the default
    framing, or ``noise_scale`` texels span the object."""
    if style.noise_scale is not None:
        texels_per_unit = style.noise_scale
    else:
        texels_per_unit = pixels_per_unit / dot_pixels_for(style, dpi)
    return texels_per_unit / style.noise_res


class PostPasses(NamedTuple):
    msaa: Any       # MultisampleResolve or None
    dots: Any       # DotPasses or None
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
        # the picture in G-buffer pixels; render_size adds the round dots' guard band around it
        self.picture_size = (camera.size[0] * self.scale, camera.size[1] * self.scale)
        if self.scale > 1:
            check_supersampled_size(camera.size, self.scale)
        if samples:
            check_multisampling(samples)
        self.line_pixels = (length_to_pixels(style.line_width, dpi, "--line-width")
                            if style.silhouettes else 0.0)
        self.round_dots = round_dots(style)
        self.dot_pixels = 0.0  # round dots: the diameter in G-buffer pixels
        self.dot_cell = 0.0    # round dots: the object units of the finest cells
        if self.round_dots:
            check_round_dot_modes(style)
            self.dot_pixels = self._round_dot_pixels(camera)
            # The cell scale is that of the default framing, whatever the view: the same dots
            # for the same object in every picture, and as set_camera moves the view the same
            # points stay (screen scaling) or every dot stays (object scaling).
            reference = frame(camera.replace(zoom=1.0), self.centre, self.radius)
            self.dot_cell = dot_cell(reference, self.centre, self.radius, self.picture_size[1],
                                     dot_pixels_for(style, self.dpi) * self.scale)
        # texel dots of one size on the page (--dots texel --dot-scaling screen)
        self.screen_texels = (style.dots == "texel" and style.dot_scaling == "screen"
                              and style.noise_scale is None and style.tone != "plain")
        self.texel_pixels = 0.0
        if self.screen_texels:
            if self.aa_kind in ("tangent", "analytic"):
                raise UsageError(f"--aa {style.aa} filters texel dots at one scale: give "
                                 "--dot-scaling object with it, or use --dots round")
            self.texel_pixels = dot_pixels_for(style, dpi) * self.scale
        # the guard of the dots at the default framing, whatever the zoom, so that a viewer
        # drawing the same style makes the same one (object-scaled dots change size with it)
        # (a picture near the driver's largest target gets what room is left)
        self.guard = (guard_pixels(dot_pixels_for(style, dpi) * self.scale,
                                   self.aa_kind == "analytic",
                                   room=(_size_limit() - max(self.picture_size)) // 2)
                      if self.round_dots else 0)
        self.render_size = (self.picture_size[0] + 2 * self.guard,
                            self.picture_size[1] + 2 * self.guard)
        self.gbuffer = GBuffer(self.ctx, self.render_size, samples=samples,
                               precise_depth=self.round_dots)
        self.released = False

    @property
    def gbuffer_framing(self):
        """The output picture's framing widened over the guard band: what every pass that
        draws the G-buffer projects with (``framing`` stays the picture's own)."""
        return guarded(self.framing, self.picture_size, self.guard)

    def _round_dot_pixels(self, camera: Camera) -> float:
        """The round dots' diameter in G-buffer pixels: ``--dot-size``, or with
        ``--dot-scaling object`` the size it has at the default framing, times the zoom."""
        output_pixels = dot_pixels_for(self.style, self.dpi)
        if self.style.dot_scaling == "object":
            output_pixels *= camera.zoom
            if not output_pixels * self.scale >= 1.0:
                raise UsageError(f"--dot-scaling object at --zoom {camera.zoom:g} makes the dots "
                                 "smaller than a pixel")
        return output_pixels * self.scale

    def set_camera(self, camera: Camera) -> None:
        """Frame the scene for ``camera`` from the next draw on. The picture size is that of
        the G-buffer and cannot change; everything else (view, zoom, up, projection) can."""
        if camera == self.camera:
            return
        if camera.size != self.camera.size:
            raise UsageError(f"a renderer draws at {self.camera.size[0]}x"
                             f"{self.camera.size[1]}: make a new one for "
                             f"{camera.size[0]}x{camera.size[1]}")
        if self.round_dots and self.style.dot_scaling == "object":
            dot_pixels = self._round_dot_pixels(camera)
            if dot_pixels != self.dot_pixels:  # dots of another size: other tiles, other tables
                self.dot_pixels = dot_pixels
                self._release_post()
                self.__dict__.pop("dot_table", None)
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

        from .passes.dots import DotPasses

        style = self.style
        samples = self.gbuffer.samples
        msaa = dots = silhouette = ssaa = None
        if samples:
            msaa = MultisampleResolve(self.ctx, samples, self.render_size, style.transparent,
                                      style.silhouettes)
        if self.round_dots:
            dots = DotPasses(self.ctx, self.render_size, self.dot_pixels,
                             self.dot_density_texture(),
                             analytic=aa_mode(style.aa)[0] == "analytic",
                             three_tone=style.tone == "three-tone",
                             thinned=style.noise == "blue",
                             search_defines=style_defines(style))
        if style.silhouettes:
            # scene passes that put the view depth in the normal's alpha save a fetch per tap
            from_texture = not getattr(self.scene_pass(), "writes_view_depth", False)
            silhouette = SilhouettePass(self.ctx, style, self.render_size,
                                        self.line_pixels * self.scale,
                                        depth_from_texture=from_texture)
        if self.scale > 1:
            ssaa = SupersampleResolve(self.ctx, self.scale, self.camera.size, style.transparent,
                                      offset=self.guard)
        return PostPasses(msaa, dots, silhouette, ssaa)

    @cached_property
    def dot_table(self):
        """Round dots: the tone calibration of the point set in use for this dot size
        (stipple/calibration.py); assign another table before drawing to measure one."""
        from .calibration import density_table

        return density_table(self.style.noise, self.style.seed, self.dot_pixels)

    def dot_density_texture(self):
        from .calibration import density_texture

        return density_texture(self.ctx, self.dot_table)

    @abc.abstractmethod
    def scene_pass(self):
        """The pass that fills the G-buffer (``render(gbuffer, framing, noise_scale, light)``)."""

    def object_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """An object-space box holding everything the scene pass draws: by default the cube
        around the bounding sphere; subclasses may give a tighter one."""
        return self.centre - self.radius, self.centre + self.radius

    def screen_box(self, margin: int = 0, scale: int = 1) -> tuple[int, int, int, int] | None:
        """The G-buffer pixels (x, y, width, height) the object can cover, grown by ``margin``,
        or with ``scale`` the output pixels holding them (the guard band left out): post
        passes that have nothing to do on bare paper are scissored to it. None where the box
        reaches behind the camera (then the whole picture)."""
        lo, hi = (np.asarray(v, dtype=np.float64) for v in self.object_bounds())
        framing = self.gbuffer_framing
        clip = box_corners(lo, hi) @ (framing.projection @ framing.model_view).T
        if (clip[:, 3] <= 1e-9).any():
            return None
        ndc = clip[:, :2] / clip[:, 3:4]
        size = np.array(self.render_size, dtype=np.float64)
        pixels = (ndc * 0.5 + 0.5) * size
        if scale > 1:
            pixels = (pixels - self.guard) / scale
            margin = margin / scale
            size = np.array(self.camera.size, dtype=np.float64)
        x0, y0 = np.floor(np.maximum(pixels.min(axis=0) - margin, 0)).astype(int)
        x1, y1 = np.ceil(np.minimum(pixels.max(axis=0) + margin, size)).astype(int)
        if x1 <= x0 or y1 <= y0:
            return (0, 0, 0, 0)
        return int(x0), int(y0), int(x1 - x0), int(y1 - y0)

    def passes(self) -> list[tuple[str, Callable[[], None], float]]:
        """The frame as (pass name, run it, megapixels it writes), in order: ``draw`` runs them,
        the benchmark times them one by one."""
        return self._stages

    def pass_floor(self) -> tuple[Callable[[], None], float] | None:
        """The benchmark's floor of a full-resolution pass in this view (passes/dots.py
        render_floor), to run after a draw: (run it, megapixels it writes), or None for a style
        without round dots."""
        dots = self.post.dots
        if dots is None:
            return None
        box = self.screen_box(margin=1)
        return (lambda: dots.render_floor(self.gbuffer, box)), _megapixels(box, self.render_size)

    @cached_property
    def _stages(self) -> list[tuple[str, Callable[[], None], float]]:
        # made on the first draw of a view; set_camera drops it
        msaa, dots, silhouette, ssaa = self.post
        stages = [("scene", self._scene, _megapixels(None, self.render_size))]
        # Post passes are scissored to the object's box on screen: bare paper needs no work.
        if msaa is not None:
            box = self.screen_box(margin=1)
            stages.append(("msaa_resolve", lambda box=box: msaa.render(self.gbuffer, box),
                           _megapixels(box, self.render_size)))
        if dots is not None:
            box = self.screen_box(margin=1)
            tiles = dots.tile_box(box)
            tile_megapixels = tiles[2] * tiles[3] * dots.tile ** 2 / 1e6
            stages += [
                ("dots_search", lambda box=box: self._search_dots(box),
                 _megapixels(box, self.render_size)),
                ("dots_compact",
                 lambda box=box: dots.render_compact(self.gbuffer, self.gbuffer_framing,
                                                     self.dot_cell, box),
                 tile_megapixels),
                ("dots_thin", lambda box=box: dots.render_thin(box), tile_megapixels),
                ("dots_fill", lambda box=box: dots.render_fill(self.gbuffer, box),
                 _megapixels(box, self.render_size)),
            ]
        if silhouette is not None:
            gbuffer = msaa.target if msaa is not None else self.gbuffer
            if dots is not None:
                gbuffer = dots.finished(self.gbuffer)
            box = self.screen_box(margin=sum(silhouette.reach) + 1)
            stages.append(("silhouettes",
                           lambda box=box: silhouette.render(gbuffer, self.gbuffer_framing,
                                                             box),
                           _megapixels(box, self.render_size)))
        if ssaa is not None:
            line_margin = sum(silhouette.reach) if silhouette is not None else 0
            box = self.screen_box(margin=line_margin + self.scale, scale=self.scale)
            colour = dots.picture if dots is not None else self.gbuffer.colour
            stages.append(("ssaa_resolve",
                           lambda box=box: ssaa.render(colour, box),
                           _megapixels(box, self.camera.size)))
        return stages

    def _scene(self) -> None:
        scene = self.scene_pass()
        # the programs that stipple a pixel: the scene pass's one, or for a volume drawn by
        # bricks also the pass that finishes its rays
        programs = getattr(scene, "stippling_programs", None)
        if programs is None:
            programs = [scene.program] if getattr(scene, "program", None) is not None else []
        for program in programs:
            # tangent-plane anti-aliasing builds its disc in object space (lib/stipple.glsl)
            view_to_object = self.framing.model_view[:3, :3].T
            set_uniforms(program, {"u_view_to_object": column_major(view_to_object)})
            if self.screen_texels:
                set_uniforms(program, screen_texel_uniforms(
                    self.gbuffer_framing, self.render_size, self.texel_pixels))
        with per_sample_shading(self.ctx, self.aa_kind == "msaa"):
            scene.render(self.gbuffer, self.gbuffer_framing, self.noise_scale, self.light)

    def _search_dots(self, box) -> None:
        dots = self.post.dots
        scale = DotScale(self.dot_pixels, self.dot_cell)
        framing = self.gbuffer_framing
        search = dots.search_program(close_up(framing, self.centre, self.radius,
                                              self.render_size[1], self.dot_pixels,
                                              self.dot_cell))
        bind_dots(self.ctx, search, self.style, framing, self.render_size, scale,
                  tile_capacity(dots.tile), self.dot_density_texture())
        dots.render_search(search, self.gbuffer, framing, box)

    def report_progress(self, progress: Callable[[int, int], None] | None) -> None:
        """Have the scene pass call ``progress(done, total)`` as it draws, where it can split
        its work (the volume pass does); others ignore it."""

    def draw(self) -> None:
        """Run every pass; the picture stays on the GPU until ``read``."""
        for _name, run, _megapixels in self.passes():
            run()

    def output_texture(self):
        """The RGBA8 texture holding the finished picture (paper brightness, coverage)."""
        msaa, dots, _silhouette, ssaa = self.post
        if ssaa is not None:
            return ssaa.output
        if dots is not None:
            return dots.picture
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
        if (width, height) == self.render_size:
            rgba = self.crop_guard(rgba)
        grey = rgba[..., 0]
        if self.style.transparent:
            return StippleImage(np.dstack([grey, rgba[..., 3]]), self.dpi)
        return StippleImage(grey, self.dpi)

    def crop_guard(self, pixels: np.ndarray) -> np.ndarray:
        """The picture's own pixels of an array of the G-buffer's (rows first): the guard band
        (``guard_pixels``) cut off."""
        g = self.guard
        if g == 0:
            return pixels
        return pixels[g:pixels.shape[0] - g, g:pixels.shape[1] - g]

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
        values = self.crop_guard(values)
        if self.scale > 1:
            values = values[self.scale // 2::self.scale, self.scale // 2::self.scale]
        return np.ascontiguousarray(values[::-1])

    def release(self) -> None:
        """Release the GPU objects (once; a second call does nothing)."""
        if self.released:
            return
        self.released = True
        self._release()

    def _release_post(self) -> None:
        """Release the post passes, if they were made; the next draw makes them anew."""
        for post in self.__dict__.pop("post", ()):
            if post is not None:
                post.release()
        self.__dict__.pop("_stages", None)

    def _release(self) -> None:
        self._release_post()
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
         progress: bool | Progress | None = None, vector: bool = False):
    """One picture of ``scene``: check, make the renderer, draw, read back, release.
    ``progress`` as for ``render``; a scene pass that can say how far it is (volumes) reports
    to it as the draw goes. ``vector``: a ``stipple.vector.VectorDrawing`` of the same draw
    instead of the picture alone."""
    check_dpi(dpi)
    if vector:
        from .vector import check_vector_style
        check_vector_style(style)
    with progress_for(progress) as shown:
        with scene.renderer(style, camera, dpi) as renderer:
            with shown.task("rendering") as task:
                renderer.report_progress(task if shown.enabled else None)
                renderer.draw()
                if not vector:
                    return renderer.read()
            with shown.task("tracing the vector drawing"):
                from .vector import vector_drawing
                return vector_drawing(renderer)


def render(mesh: Any, style: Style | str | None = None, camera: Camera | None = None, *,
           dpi: float | None = None, progress: bool | Progress | None = None,
           max_memory: Any = None, vector: bool = False, **overrides: Any):
    """Render ``mesh`` (a path, a trimesh.Trimesh, (vertices, faces) or MeshData) as a stipple
    drawing. ``style`` is a preset name, a style file or a Style; keyword overrides set single
    Style or Camera fields, e.g. ``render("bunny.ply", "charcoal", gamma=2.7, size=(800, 600))``.
    ``progress`` (default: when stderr is a terminal) shows the load and the render on stderr
    when they take more than a couple of seconds (``stipple.progress``); ``max_memory``
    (bytes, or ``"4G"``) replaces the memory budget a mesh file is checked against before it
    is read (``stipple.limits``). ``vector=True`` returns a ``stipple.vector.VectorDrawing``
    (the visible dots as circles, the lines as paths, ``.save("x.svg")`` or ``.pdf``; its
    ``image`` the picture) instead of a ``StippleImage``; it needs round dots.
    """
    style, camera = resolve(style, camera, **overrides)
    check_dpi(dpi)
    if vector:
        from .vector import check_vector_style
        check_vector_style(style)  # before the mesh is loaded
    with progress_for(progress) as shown:
        data = load_mesh(mesh, max_memory=max_memory, progress=shown)
        return draw(MeshScene(data), style, camera, dpi, progress=shown, vector=vector)
