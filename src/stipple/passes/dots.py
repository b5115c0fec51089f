"""Round dots (``--dots round``): the G-buffer becomes discs on the page.

The scene pass (surface or volume) leaves the shade, the normal and the depth of every pixel
it drew. Four passes at the screen's scale follow:

0. ``search`` (full resolution, where the scene drew): at the pixels around the projection of
   each point of the object-space set chosen for the tone, that point's position and priority
   (shaders/dots/search.glsl, shaders/lib/dots.glsl), in a target of dot records;
1. ``compact`` (tile resolution): the records of each tile of ``tile`` × ``tile`` pixels,
   the four most needed kept, packed and sorted (shaders/lib/dot_tiles.glsl), and the tiles
   that hold any marked in a tile-resolution depth buffer;
2. ``thin`` (tile resolution, ``THIN_ROUNDS`` greedy rounds and a last one, only on the marked
   tiles): a pick in priority order among the twice as many dots proposed as the tone needs:
   a dot is kept where every more needed dot within its thinning distance is dropped. This
   evens the spacing out and undoes the squashing of object-fixed points on surfaces seen at
   a slant;
3. ``fill`` (full resolution, where the scene drew): the picture: each pixel within the radius
   of a kept centre is ink, the rest the paper the shade asks for.

Tiles are a dot diameter wide (plus one pixel for anti-aliased edges), so a pixel needs only
four tiles to find every dot that reaches it. The tile size is a compile-time define, so every
loop in the shaders has a fixed length: a software rasteriser pays for a loop of changing
length several times over. All four read only textures a WebGL2 viewer has (integer textures,
texelFetch) and draw one full-screen triangle each.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import moderngl
import numpy as np

from ..gpu import units
from ..gpu.programs import column_major, program, set_uniforms
from .fullscreen import FullscreenTriangle
from .gbuffer import GBuffer
from .shading import TONE_DEFINES, pixel_world
from .silhouette_pass import view_uniforms

EMPTY = 0xFFFFFFFF
BORDER = 2            # empty tiles around the grid (shaders/lib/dot_tiles.glsl)
THIN_ROUNDS = 3       # greedy rounds before the last one
TILE_ROOM = 0.7       # of the four dots a tile holds, the share proposals may fill on average


def tile_size(dot_pixels: float, analytic: bool) -> int:
    """Pixels per tile side: a dot diameter, and one pixel for an anti-aliased edge."""
    return max(int(math.ceil(dot_pixels + (1.0 if analytic else 0.0))), 1)


def tile_capacity(tile: int) -> float:
    """Dots per pixel the tiles hold with room to spare (``u_dot_capacity``)."""
    return 4 * TILE_ROOM / (tile * tile)


class Picture(NamedTuple):
    """The targets the passes after the dots work on: the finished picture in place of the
    G-buffer's colour, beside the G-buffer's normal and depth."""

    colour: object
    normal: object
    depth: object


class DotPasses:
    """search -> compact -> thin -> fill for discs of ``dot_pixels`` diameter on a target of
    ``size``."""

    def __init__(self, ctx, size: tuple[int, int], dot_pixels: float, density, *,
                 analytic: bool, three_tone: bool, thinned: bool = True,
                 search_defines: dict | None = None):
        """``density``: the tone calibration's texture (stipple/calibration.py); ``thinned``
        False draws the dots as they fall (white noise), without the thinning rounds;
        ``search_defines``: the style's (passes/shading.py style_defines), for the search."""
        self.thinned = thinned
        self.ctx, self.size = ctx, size
        self.density = density
        self.dot_pixels = float(dot_pixels)
        self.tile = tile_size(dot_pixels, analytic)
        self.tiles = (-(-size[0] // self.tile), -(-size[1] // self.tile))
        bordered = (self.tiles[0] + 2 * BORDER, self.tiles[1] + 2 * BORDER)
        self.empty_tiles = EMPTY.to_bytes(4, "little") * (bordered[0] * bordered[1] * 4)
        self.ping = ctx.texture(bordered, 4, dtype="u4")
        self.pong = ctx.texture(bordered, 4, dtype="u4")
        self.picture = ctx.texture(size, 4, dtype="f1")
        # the colour target's layout with each pixel's dot record (dots/search.glsl)
        self.records = ctx.texture(size, 4, dtype="f1")
        for texture in (self.ping, self.pong, self.picture, self.records):
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.targets = {}  # framebuffers, made once
        # Which tiles hold a dot, as the compaction's depth (0, and 1 where none): the thinning
        # rounds are depth-tested against it, so they shade only those (shaders/dots/compact.glsl).
        self.tile_depth = ctx.depth_renderbuffer(bordered)
        self.tile_depth_clear = ctx.framebuffer(depth_attachment=self.tile_depth)
        self.compact_target = ctx.framebuffer(color_attachments=[self.ping],
                                              depth_attachment=self.tile_depth)
        for texture in (self.ping, self.pong):
            target = ctx.framebuffer(color_attachments=[texture],
                                     depth_attachment=self.tile_depth)
            target.depth_mask = False
            self.targets[("round", id(texture))] = target
        self.search_defines = {**(search_defines or {}), "FULLSCREEN_FAR": True}
        defines = {"DOT_TILE": self.tile, "TONE_THREE": three_tone,
                   "DOTS_UNTHINNED": not thinned,
                   **{name: self.search_defines.get(name) for name in TONE_DEFINES}}
        self.search = program(ctx, "dots/search.glsl", self.search_defines)
        self.search_close = None  # the close-up variant, made on first use
        self.compact = program(ctx, "dots/compact.glsl", defines)
        self.thin = program(ctx, "dots/thin.glsl", defines)
        self.thin_last = program(ctx, "dots/thin.glsl", {**defines, "THIN_LAST": True})
        self.fill = program(ctx, "dots/fill.glsl", {**defines, "AA_ANALYTIC": analytic,
                                                    "FULLSCREEN_FAR": True})
        self.triangles = {id(p): FullscreenTriangle(ctx, p)
                          for p in (self.search, self.compact, self.thin, self.thin_last,
                                    self.fill)}
        self.result = self.ping  # the tiles the fill reads: where the last round wrote
        self.fill_defines = {**defines, "AA_ANALYTIC": analytic, "FULLSCREEN_FAR": True}
        self.ids = None  # read_ids' target, made on first use
        self.floor = None  # render_floor's program, made on first use

    def tile_box(self, box: tuple[int, int, int, int] | None) -> tuple[int, int, int, int]:
        """The texels of the tiles holding the pixels of ``box`` (x, y, width, height), one
        tile around, in the bordered tile textures."""
        if box is None:
            return (BORDER, BORDER, *self.tiles)
        x0, y0 = max(box[0] // self.tile - 1, 0), max(box[1] // self.tile - 1, 0)
        x1 = min(-(-(box[0] + box[2]) // self.tile) + 1, self.tiles[0])
        y1 = min(-(-(box[1] + box[3]) // self.tile) + 1, self.tiles[1])
        return (x0 + BORDER, y0 + BORDER, max(x1 - x0, 0), max(y1 - y0, 0))

    def _draw(self, prog, framebuffer, box, values: dict, inputs: dict) -> None:
        ctx = self.ctx
        framebuffer.use()
        ctx.scissor = box
        for name, (texture, unit) in inputs.items():
            texture.use(unit)
            values[name] = unit
        set_uniforms(prog, values)
        self.triangles[id(prog)].render()
        ctx.scissor = None

    def _pixel_values(self, framing) -> dict:
        """What shaders/lib/view_position.glsl needs to place a pixel's surface point and ray,
        and lib/dot_tone.glsl the object units it spans."""
        return {"u_target_size": tuple(float(v) for v in self.size),
                "u_pixel_world": pixel_world(framing.projection, self.size[1]),
                **view_uniforms(framing.projection)}

    def _tone_values(self) -> dict:
        self.density.use(units.DOT_DENSITY)
        return {"u_dot_diameter": self.dot_pixels, "t_dot_density": units.DOT_DENSITY}

    def search_program(self, close_up: bool):
        """The search, or for a view that may come closer than the point set's cells suit
        (render.py close_up) its variant that blends in finer copies of the set."""
        if not close_up:
            return self.search
        if self.search_close is None:
            self.search_close = program(self.ctx, "dots/search.glsl",
                                        {**self.search_defines, "DOT_FINER_COPIES": True})
            self.triangles[id(self.search_close)] = FullscreenTriangle(self.ctx,
                                                                       self.search_close)
        return self.search_close

    def render_search(self, search, gbuffer: GBuffer, framing, box=None) -> None:
        """The dot records, where the scene drew, by ``search`` (search_program). The point
        set, the calibration and the view's uniforms of the search (passes/shading.py
        bind_dots) are bound by the caller."""
        gbuffer.normal.use(units.NORMAL)
        # cleared whole: the compaction reads a pixel beyond the box's tiles
        self._draw_depth_tested(
            search, self.fill_target(gbuffer, self.records, "search"), gbuffer, box,
            (0.0, 0.0, 0.0, 0.0), {
                "t_normal": units.NORMAL,
                "u_camera_to_object": column_major(np.linalg.inv(framing.model_view)),
                "u_view_to_object": column_major(framing.model_view[:3, :3].T),
                **self._pixel_values(framing)})

    def render_compact(self, gbuffer: GBuffer, framing, cell: float, box=None) -> None:
        """Each tile's dots from the search's records; ``framing`` the search's, for each
        tile's ray, and ``cell`` its finest cells (passes/shading.py DotScale), for the
        tone's level phase."""
        ctx = self.ctx
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        # Every tile outside the box must read as empty to the passes after, and be marked
        # empty. Written, not cleared: moderngl clears an integer target with a float's bits
        # (0xFFFFFFFF arrives as 0x4F800000, which reads as an undecided dot and blocks its
        # neighbours).
        for texture in (self.ping, self.pong):
            texture.write(self.empty_tiles)
        ctx.scissor = None
        self.tile_depth_clear.clear(depth=1.0)
        # the depth test on, passing all, so that the compaction's depth is written
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "1"
        try:
            self._draw(self.compact, self.compact_target, self.tile_box(box),
                       {**self._tone_values(), **self._pixel_values(framing),
                        "u_cell": float(cell)},
                       {"t_colour": (self.records, units.SOURCE),
                        "t_normal": (gbuffer.normal, units.NORMAL)})
        finally:
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST)

    def render_thin(self, box=None) -> None:
        """The thinning rounds, ping-ponging between the two tile targets."""
        ctx = self.ctx
        tiles = self.tile_box(box)
        source, target = self.ping, self.pong
        # only the tiles holding a dot (the compaction's depth 0; the triangle lies at 0.5)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = ">"
        try:
            for round_index in range(THIN_ROUNDS + 1 if self.thinned else 0):
                prog = self.thin_last if round_index == THIN_ROUNDS else self.thin
                self._draw(prog, self.targets[("round", id(target))], tiles,
                           self._tone_values(), {"t_tiles": (source, units.DOT_TILES)})
                source, target = target, source
        finally:
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST)
        self.result = source

    def fill_target(self, gbuffer: GBuffer, texture=None, key: str = "fill"):
        """A target for ``texture`` (the picture by default) with the scene's depth, tested
        but not written; one per depth buffer, made once."""
        key = (key, id(gbuffer.depth))
        if key not in self.targets:
            target = self.ctx.framebuffer(color_attachments=[texture or self.picture],
                                          depth_attachment=gbuffer.depth)
            target.depth_mask = False
            self.targets[key] = target
        return self.targets[key]

    def _draw_depth_tested(self, prog, target, gbuffer: GBuffer, box, clear, values: dict):
        """``prog`` (the search, the fill or its DOT_IDS variant) into ``target``, cleared to
        ``clear``, only where the scene drew (the depth test lets a software rasteriser skip
        bare paper before shading it), reading the scene's colour as ``t_colour``, the tiles
        and the calibration."""
        ctx = self.ctx
        target.use()
        ctx.scissor = None
        target.clear(*clear)
        ctx.disable(moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = ">"
        try:
            ctx.scissor = box
            self.density.use(units.DOT_DENSITY)
            gbuffer.colour.use(units.SOURCE)
            self.result.use(units.DOT_TILES)
            set_uniforms(prog, {"u_dot_diameter": self.dot_pixels,
                                "t_dot_density": units.DOT_DENSITY,
                                "t_colour": units.SOURCE, "t_tiles": units.DOT_TILES, **values})
            self.triangles[id(prog)].render()
        finally:
            ctx.scissor = None
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST)

    def render_fill(self, gbuffer: GBuffer, box=None) -> None:
        """The picture, drawn only where the scene drew; dots end at the outline."""
        self._draw_depth_tested(self.fill, self.fill_target(gbuffer), gbuffer, box,
                                (1.0, 1.0, 1.0, 0.0), {})

    def render_floor(self, gbuffer: GBuffer, box=None) -> None:
        """The benchmark's pass floor (shaders/post/pass_floor.glsl): a pass that only copies
        the scene's colour, drawn as the search and the fill are, into the search's records
        (which the next search writes again). Made on first use: a render never pays for it."""
        if self.floor is None:
            self.floor = program(self.ctx, "post/pass_floor.glsl", {"FULLSCREEN_FAR": True})
            self.triangles[id(self.floor)] = FullscreenTriangle(self.ctx, self.floor)
        self._draw_depth_tested(self.floor, self.fill_target(gbuffer, self.records, "search"),
                                gbuffer, box, (0.0, 0.0, 0.0, 0.0), {})

    def finished(self, gbuffer: GBuffer) -> Picture:
        """The picture with the G-buffer's geometry, for the silhouettes and resolves."""
        return Picture(self.picture, gbuffer.normal, gbuffer.depth)

    def read_tiles(self):
        """The dots of the last thinning, (tiles_y, tiles_x, 4) uint32 packed as in
        shaders/lib/dot_tiles.glsl."""
        raw = self.result.read()
        bordered = np.frombuffer(raw, dtype=np.uint32).reshape(
            self.tiles[1] + 2 * BORDER, self.tiles[0] + 2 * BORDER, 4)
        return bordered[BORDER:-BORDER, BORDER:-BORDER]

    def read_ids(self, gbuffer: GBuffer, box=None):
        """Which kept dots the picture shows at each pixel: the fill's DOT_IDS variant drawn
        with the same tiles and depth test, read back as (height, width, 4) uint32, bottom row
        first: up to three ids (tile index * 4 + slot + 1, tiles row by row as
        ``read_tiles`` gives them; 0 none), then the paper under them (1 white, 2 grey,
        3 solid ink; 0 where the scene drew nothing). Made on first use: a raster render
        never pays for it."""
        if self.ids is None:
            self.ids = self.ctx.texture(self.size, 4, dtype="u4")
            self.ids.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self.id_program = program(self.ctx, "dots/fill.glsl",
                                      {**self.fill_defines, "DOT_IDS": True})
            self.triangles[id(self.id_program)] = FullscreenTriangle(self.ctx, self.id_program)
        self._draw_depth_tested(self.id_program, self.fill_target(gbuffer, self.ids, "ids"),
                                gbuffer, box, (0.0, 0.0, 0.0, 0.0),
                                {"u_dot_tiles_x": self.tiles[0]})
        return np.frombuffer(self.ids.read(), dtype=np.uint32).reshape(
            self.size[1], self.size[0], 4)

    def release(self) -> None:
        for obj in (*self.triangles.values(), *self.targets.values(), self.compact_target,
                    self.tile_depth_clear, self.tile_depth, self.ping, self.pong,
                    self.picture, self.records):
            obj.release()
        if self.ids is not None:
            self.ids.release()
