"""A ``VectorDrawing`` from a renderer that has drawn: what the picture shows, read from the
renderer itself.

- Dots: the fill pass's DOT_IDS variant (shaders/dots/fill.glsl, ``DotPasses.read_ids``)
  writes, at every pixel the picture inks, which kept dots cover it, under the same depth test
  as the picture. The dots found there are the visible ones, their centres read from the tile
  texture (``DotPasses.read_tiles``); the pixels found for a dot over the pixels of its whole
  disc are the share the raster shows. A dot shown whole is written whole; one the outline
  cuts is clipped to the object's outline when at least half of it shows, left out otherwise
  (a plotter, which cannot clip, draws no dot whose centre lies on bare paper).
- Paper: the same pass says where the paper under the dots is three-tone's grey or solid ink;
  those regions' outlines are traced (marching squares) and filled.
- Lines: the silhouette pass drawn once more, into a target of its own, gives the line pixels;
  their skeleton is traced into polylines, joined end to end (vpype), simplified, and pieces
  shorter than ``MIN_LINE_LENGTH`` dropped.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import UsageError
from ..style import Style
from .drawing import DotLayer, VectorDrawing
from .trace import polyline_length, region_outlines, simplify, skeleton_paths, smooth

MIN_VISIBLE = 0.5      # dots cut by the outline: the least share of the disc written
LINE_SMOOTHING = 1.5   # traced lines: Gaussian along the line, in target pixels
LINE_TOLERANCE = 0.25  # output pixels a simplified line may leave the smoothed one by
OUTLINE_TOLERANCE = 0.75
MERGE_TOLERANCE = 1.5  # output pixels between line ends that are joined


def min_line_length(line_width: float) -> float:
    """Traced pieces shorter than this (output pixels) are specks, not lines: three pixels,
    or twice the line width."""
    return max(3.0, 2.0 * line_width)


# The paper classes of the DOT_IDS target's fourth channel: brightness of each non-white one.
PAPER_FILLS = {2: 0.5, 3: 0.0}


def check_vector_style(style: Style) -> None:
    """A vector drawing writes round dots: the other tones have none to write."""
    if style.tone == "plain":
        raise UsageError("--tone plain has no dots: an SVG or PDF holds the dots of --tone "
                         "stipple or three-tone (write .png for the plain shade)")
    if style.dots != "round":
        raise UsageError("--dots texel cannot be written as SVG or PDF: texel dots are cells "
                         "of a noise texture, not dots with a centre; use --dots round, or "
                         "write .png")


def dot_coverage(centres: np.ndarray, radius: float, analytic: bool,
                 drawn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each disc, its pixels by the fill's own test (a pixel centre within the radius;
    analytic: within the radius and half a pixel), and how many of them the scene drew on,
    which are those the picture shows it on. ``centres`` (n, 2) in target pixels, y up as
    gl_FragCoord has them; ``drawn`` H×W bool, bottom row first; pixels off the target count
    as hidden."""
    height, width = drawn.shape
    reach = radius + (0.5 if analytic else 0.0)
    span = int(np.ceil(reach)) + 1
    offsets = np.arange(-span, span + 1)
    base = np.floor(centres).astype(np.int64)
    whole = np.zeros(len(centres), dtype=np.int64)
    shown = np.zeros(len(centres), dtype=np.int64)
    columns = base[:, 0:1] + offsets[None, :]
    between_x = columns + 0.5 - centres[:, 0:1]
    for dy in offsets:
        rows = base[:, 1] + dy
        between_y = rows + 0.5 - centres[:, 1]
        distance2 = between_x ** 2 + between_y[:, None] ** 2
        inside = (np.sqrt(distance2) < reach) if analytic else (distance2 < radius * radius)
        on_target = ((rows >= 0) & (rows < height))[:, None] & (columns >= 0) & (columns < width)
        hit = np.zeros_like(inside)
        hit[on_target] = drawn[np.broadcast_to(rows[:, None], columns.shape)[on_target],
                               columns[on_target]]
        whole += inside.sum(axis=1)
        shown += (inside & hit).sum(axis=1)
    return whole, shown


def decode_dots(ids: np.ndarray, tiles: np.ndarray, tile: int) -> tuple[np.ndarray, np.ndarray]:
    """Centres (n, 2) in target pixels, y up, and the grey flags of the dots ``ids``
    (1-based, as the DOT_IDS target holds them)."""
    index = ids.astype(np.int64) - 1
    slot = index % 4
    tile_index = index // 4
    tile_y, tile_x = np.divmod(tile_index, tiles.shape[1])
    packed = tiles[tile_y, tile_x, slot].astype(np.int64)
    x = (packed >> 2) & 127
    y = (packed >> 9) & 127
    centres = np.column_stack([(tile_x + (x + 0.5) / 128.0) * tile,
                               (tile_y + (y + 0.5) / 128.0) * tile])
    return centres, ((packed >> 23) & 1).astype(bool)


def read_dots(renderer, ids: np.ndarray) -> tuple[DotLayer, DotLayer]:
    """The visible dots, black and grey, in output pixels, y down, from the DOT_IDS target
    ``ids`` (top row first, the guard band included): every dot found there, with the share
    of its disc that lies where the scene drew (the picture shows a disc wherever the scene
    drew; a pixel holds three ids at most, so the ids alone would undercount discs where four
    overlap). Of the dots in the guard band beyond the page, those whose discs reach onto the
    page are kept, as the picture shows them; the viewBox ends them at its edge."""
    dots = renderer.post.dots
    found = np.unique(ids[..., :3])
    found = found[found > 0]
    centres, grey = decode_dots(found, dots.read_tiles(), dots.tile)
    whole, shown = dot_coverage(centres, dots.dot_pixels / 2.0,
                                bool(dots.fill_defines["AA_ANALYTIC"]),
                                ids[::-1, :, 3] > 0)
    visible = shown / np.maximum(whole, 1)
    scale, guard = renderer.scale, renderer.guard
    page = np.column_stack([(centres[:, 0] - guard) / scale,
                            (dots.size[1] - guard - centres[:, 1]) / scale])
    width, height = renderer.camera.size
    reach = dots.dot_pixels / 2.0 / scale
    on_page = ((page[:, 0] > -reach) & (page[:, 0] < width + reach)
               & (page[:, 1] > -reach) & (page[:, 1] < height + reach))
    kept = (visible >= MIN_VISIBLE) & on_page
    layers = []
    for ink in (~grey, grey):
        chosen = kept & ink
        layers.append(DotLayer(page[chosen], visible[chosen], visible[chosen] < 1.0))
    return layers[0], layers[1]


def _to_page(polylines, scale: int) -> list[np.ndarray]:
    """Target pixels (row 0 at the top, as numpy has the picture) to output pixels."""
    return [np.asarray(p, dtype=np.float64) / scale for p in polylines]


def read_line_mask(renderer) -> np.ndarray | None:
    """The pixels the silhouette pass draws lines on (H×W bool, top row first), or None
    without silhouettes: the pass drawn into a cleared target of its own, with the scene's
    normal and depth."""
    from ..passes.dots import Picture

    silhouette = renderer.post.silhouette
    if silhouette is None or renderer.style.line_darkness == 0.0:
        return None
    ctx = renderer.ctx
    mask = ctx.texture(renderer.render_size, 4, dtype="f1")
    mask.filter = (moderngl.NEAREST, moderngl.NEAREST)
    target = ctx.framebuffer(color_attachments=[mask])
    try:
        target.use()
        ctx.scissor = None
        target.clear(1.0, 1.0, 1.0, 0.0)
        gbuffer = renderer.gbuffer
        box = renderer.screen_box(margin=sum(silhouette.reach) + 1)
        silhouette.render(Picture(mask, gbuffer.normal, gbuffer.depth), renderer.gbuffer_framing,
                          box)
        width, height = renderer.render_size
        rgba = np.frombuffer(mask.read(alignment=1), dtype=np.uint8).reshape(height, width, 4)
        return renderer.crop_guard(rgba[::-1, :, 3] > 127)
    finally:
        silhouette.forget_target(mask)
        target.release()
        mask.release()


def trace_lines(mask: np.ndarray, scale: int, line_width: float) -> tuple[np.ndarray, ...]:
    """Line pixels (target pixels) to polylines in output pixels: traced, joined, smoothed,
    simplified, specks dropped."""
    from .order import merge_lines

    traced = _to_page(skeleton_paths(mask), scale)
    merged = merge_lines(traced, MERGE_TOLERANCE)
    shortest = min_line_length(line_width)
    return tuple(simplify(smooth(line, LINE_SMOOTHING), LINE_TOLERANCE) for line in merged
                 if polyline_length(line) >= shortest)


def trace_regions(mask: np.ndarray, scale: int) -> tuple[np.ndarray, ...]:
    return tuple(simplify(outline, OUTLINE_TOLERANCE)
                 for outline in _to_page(region_outlines(mask), scale))


def vector_drawing(renderer) -> VectorDrawing:
    """The drawing ``renderer`` has just drawn (``draw`` has run), as geometry."""
    check_vector_style(renderer.style)
    dots = renderer.post.dots
    ids = dots.read_ids(renderer.gbuffer, renderer.screen_box(margin=1))[::-1]
    black, grey = read_dots(renderer, ids)
    scale = renderer.scale
    paper = renderer.crop_guard(ids[..., 3])
    fills = {brightness: trace_regions(paper == code, scale)
             for code, brightness in PAPER_FILLS.items() if (paper == code).any()}
    outline = trace_regions(paper > 0, scale) if (black.clipped.any() or grey.clipped.any()) \
        else ()
    line_mask = read_line_mask(renderer)
    lines = () if line_mask is None else trace_lines(line_mask, scale, renderer.line_pixels)
    return VectorDrawing(
        size=renderer.camera.size, dpi=renderer.dpi, dot_diameter=dots.dot_pixels / scale,
        black=black, grey=grey, lines=lines, line_width=renderer.line_pixels,
        line_grey=1.0 - renderer.style.line_darkness, fills=fills, outline=outline,
        image=renderer.read())
