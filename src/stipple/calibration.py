"""The tone calibration of round dots: how many dots per disc area draw a given share of ink.

Discs overlap, more as they get denser; the thinning drops some, more on surfaces seen at a
slant; small discs are rasterised to whole pixels. So the ink of ``lambda`` dots per disc area is
not ``1 - exp(-lambda)`` nor anything else in closed form. It is measured instead, on the very
point set in use: flat quads at several tilts and scales are drawn through the real pipeline
with a table that asks every pixel for the same ``lambda``, the ink is measured, and the curve
is inverted. The result maps (ink wanted, tilt |n . v|) to the ``lambda`` the shader aims for
(shaders/lib/dot_tone.glsl, ``dots_per_area``), at ``PHASES`` phases of the point set's levels
within an octave of scale: the levels repeat every octave, but the share of a level's points a
tone takes runs from an eighth to all over it, and dense tones of small dots drew up to 0.035
more or less ink with the phase when one table served them all.

Close-ups (past the finest cells, where the search blends in copies of the set at 1/2, 1/4, ...
of its scale) have ``CLOSE_PHASES`` tables of their own, at phases of the blend within its
octave: there the ink of a tone swings with how far the finer copy has blended in, by up to
0.03 over a fifth of an octave at dense tones, which a table over all phases left in the
picture. Everything a close-up draws repeats from one octave to the next (the copies are the
same set at scales a power of two apart), so one octave measured serves them all.

Each table is measured at zooms whose phases are its own, so the shader's interpolation between
two phases reads what was measured at each; and the curves are inverted with a monotone cubic
in log lambda, which follows the bend of the ink curve between the measured lambdas (a chord
there put dense tones up to 0.015 dark).

A table depends on the dot size only through rasterisation, so it is measured for a few sizes
(``SIZES``) and interpolated in log size between them. Tables are cached on disk beside the
point sets; those of the default set ship prebuilt.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from importlib import resources

import numpy as np

from .pointset import VERSION as POINTSET_VERSION
from .pointset import cache_folder, write_cache

COVER_STEPS = 65            # ink 0..1
# |n . v| of the table's rows, 0 to 1; the first is measured at 0.12 (edge-on draws nothing)
TILTS = np.array([0.12, 0.25, 0.5, 0.75, 1.0])
LAMBDAS = np.geomspace(0.01, 6.0, 32)
SIZES = (2.0, 3.0, 4.0, 6.0, 9.0, 14.0)  # dot diameters measured; larger ones use the last
ZOOMS = (1.0, 2 ** 0.25, 2 ** 0.5, 2 ** 0.75)  # an octave of scale: every level phase
PHASES = len(ZOOMS)  # the level phases of a table, 0, 1/PHASES, ...: one per zoom measured
# close-ups: zooms over an octave past the finest cells (the search blends in a finer copy from
# zoom 1.7 to 3.4 of a quad's default framing on, as the cells fall), one per phase of the blend
CLOSE_PHASES = 8
CLOSE_ZOOMS = tuple(4.0 * 2.0 ** (k / CLOSE_PHASES) for k in range(CLOSE_PHASES))
VERSION = 10  # bumped with any change to the dot passes that changes the ink they draw


def level_phase(cell: float, pixel_world: float) -> float:
    """Where within an octave of scale level-0 cells of ``cell`` object units fall on pixels
    spanning ``pixel_world``, 0..1 (shaders/lib/dot_tone.glsl level_phase)."""
    return float(np.log2(cell / pixel_world) % 1.0)


def table_shape() -> tuple[int, int]:
    """A table's rows (PHASES blocks of the TILTS, one for each level phase, then CLOSE_PHASES
    blocks, one for each phase of a close-up's blend) and columns (the covers)."""
    return (PHASES + CLOSE_PHASES) * len(TILTS), COVER_STEPS


def constant_table(lam: float) -> np.ndarray:
    """A table that asks for ``lam`` dots per disc area whatever the tone: for measuring."""
    return np.full(table_shape(), lam, dtype=np.float32)


def _tilted_quad(tilt: float):
    """A square facing the camera turned so that |n . v| = ``tilt`` (about a generic axis, so
    the point set's axes meet it at no special angle)."""
    from .io.mesh import mesh_from_arrays

    angle = np.arccos(np.clip(tilt, 0.0, 1.0))
    axis = np.array([0.83, 0.56, 0.0]) / np.linalg.norm([0.83, 0.56, 0.0])
    across = np.array([-axis[1], axis[0], 0.0])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rotation = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    # long enough across the tilt axis to fill the view once foreshortened
    stretch = 1.0 / max(tilt, 0.1)
    corners = np.array([s * axis + t * stretch * across
                        for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    return mesh_from_arrays(corners @ rotation.T, np.array([[0, 1, 2], [0, 2, 3]]),
                            source="calibration quad")


def measure_ink(kind: str, seed: int, dot_pixels: float, *, size: int | None = None,
                lambdas=LAMBDAS, tilts=TILTS, zooms=ZOOMS, close: bool = False,
                **style) -> tuple[np.ndarray, np.ndarray]:
    """([tilt, zoom, lambda] the ink drawn on flat quads when every pixel asks for ``lambda``
    dots per disc area, [tilt, zoom] the phase of each), over ``zooms`` (an octave of scale,
    equally spaced in log zoom): the level phase, or with ``close`` (zooms past the finest
    cells) the phase of the close-up's blend. The zooms are scaled down together by less than
    their spacing, so that the phases fall on 0, 1/n, 2/n, ... for n zooms."""
    from .camera import Camera, frame
    from .metrics import ink_fraction
    from .passes.shading import pixel_world
    from .render import SurfaceRenderer, dot_cell, octaves_closer, resolve

    # room for a few thousand dots of the densest tone: each phase's table rests on one render
    side = size or int(min(max(48 * dot_pixels, 256), 768))
    margin = int(side * 0.12) + int(np.ceil(dot_pixels))  # the quad's middle
    ink = np.zeros((len(tilts), len(zooms), len(lambdas)))
    phases = np.zeros((len(tilts), len(zooms)))

    def quad_renderer(mesh, fill: float, zoom: float, lam: float):
        camera = Camera(size=(side, side), projection="ortho", zoom=zoom * fill)
        chosen, camera = resolve(None, camera, dots="round", noise=kind, seed=seed,
                                 dot_size=dot_pixels, tone="stipple", ambient=0.5,
                                 diffuse=0.0, silhouettes=False, **style)
        renderer = SurfaceRenderer(mesh, chosen, camera)
        # the cells of a quad filling the view at the octave's start, as those of any object
        # at its default framing (not of the long quad's far larger bounding sphere, which
        # would put every tilt beyond the cells' range)
        reference = frame(camera.replace(zoom=fill), renderer.centre, renderer.radius)
        renderer.dot_cell = dot_cell(reference, renderer.centre, renderer.radius,
                                     renderer.picture_size[1], renderer.dot_pixels)
        renderer.dot_table = constant_table(float(lam))
        return renderer

    def phase(renderer) -> float:
        world, _ = pixel_world(renderer.gbuffer_framing.projection, renderer.render_size[1])
        if close:  # how far a close-up's finer copy has blended in
            return octaves_closer(renderer.dot_cell, world, dot_pixels) % 1.0
        return level_phase(renderer.dot_cell, world)

    for i, tilt in enumerate(tilts):
        mesh = _tilted_quad(float(tilt))
        # the framing fits the long quad's bounding sphere; the quad looks square: fill with it
        fill = 1.25 * np.sqrt(1.0 + 1.0 / max(float(tilt), 0.1) ** 2)
        probe = quad_renderer(mesh, fill, zooms[0], 1.0)
        try:
            first = phase(probe)
        finally:
            probe.release()
        count = len(zooms)
        shift = 2.0 ** (-((first * count) % 1.0) / count)
        for k, zoom in enumerate(zooms):
            for j, lam in enumerate(lambdas):
                renderer = quad_renderer(mesh, fill, zoom * shift, lam)
                try:
                    renderer.draw()
                    picture = np.asarray(renderer.read())
                    phases[i, k] = phase(renderer)
                finally:
                    renderer.release()
                region = np.zeros(picture.shape, bool)
                region[margin:-margin, margin:-margin] = True
                ink[i, k, j] = ink_fraction(picture, region)
    return ink, phases


def invert(ink: np.ndarray, lambdas=LAMBDAS) -> np.ndarray:
    """[row, cover]: for each row of ``ink`` [row, lambda], the lambda whose measured ink is
    each cover of 0..1: the measured curve made monotone and interpolated by a monotone cubic
    in log lambda (towards no ink linearly, to none at none; held at the last lambda above the
    most ink measured)."""
    from scipy.interpolate import PchipInterpolator

    cover = np.linspace(0.0, 1.0, COVER_STEPS)
    log_lambdas = np.log(np.asarray(lambdas, dtype=np.float64))
    table = np.empty((ink.shape[0], COVER_STEPS), dtype=np.float32)
    for i, row in enumerate(ink):
        rising = np.maximum.accumulate(row)
        rising = rising + np.arange(len(rising)) * 1e-9  # strictly increasing
        lam = np.where(cover < rising[0], lambdas[0] * cover / max(rising[0], 1e-9),
                       lambdas[-1])
        inside = (cover >= rising[0]) & (cover <= rising[-1])
        lam[inside] = np.exp(PchipInterpolator(rising, log_lambdas)(cover[inside]))
        table[i] = lam
    return table


def _phase_tables(ink: np.ndarray, phases: np.ndarray) -> np.ndarray:
    """[phase, tilt, cover] from ``measure_ink``'s measurements: each zoom's curves inverted,
    then placed at the phases 0, 1/n, ... (where the zooms were measured, to rounding; the
    interpolation around the octave only takes up that rounding)."""
    count = phases.shape[1]
    grid = np.arange(count) / count
    tables = np.empty((count, ink.shape[0], COVER_STEPS), dtype=np.float32)
    for i in range(ink.shape[0]):
        per_zoom = invert(ink[i])  # [zoom, cover]
        for c in range(COVER_STEPS):
            tables[:, i, c] = np.interp(grid, phases[i], per_zoom[:, c], period=1.0)
    return tables


def calibrate(kind: str, seed: int, dot_pixels: float) -> np.ndarray:
    """The table of ``measure_ink``'s measurements: PHASES level phases, then CLOSE_PHASES
    phases of a close-up's blend (table_shape)."""
    level = _phase_tables(*measure_ink(kind, seed, dot_pixels))
    close = _phase_tables(*measure_ink(kind, seed, dot_pixels, zooms=CLOSE_ZOOMS, close=True))
    return np.concatenate([level, close]).reshape(table_shape())


def _file_name(kind: str, seed: int, dot_pixels: float) -> str:
    return (f"calibration-v{VERSION}-p{POINTSET_VERSION}-{kind}-{seed}-"
            f"d{dot_pixels:g}.npy")


@lru_cache(maxsize=32)
def measured_table(kind: str, seed: int, dot_pixels: float) -> np.ndarray:
    """The table of one of the ``SIZES``: prebuilt, cached, or measured now (half a minute for
    small dots to two minutes for the largest on llvmpipe, said on stderr) and cached."""
    name = _file_name(kind, seed, dot_pixels)
    prebuilt = resources.files("stipple").joinpath("data", name)
    if prebuilt.is_file():
        with resources.as_file(prebuilt) as path:
            return np.load(path)
    cached = cache_folder() / name
    try:
        table = np.load(cached)
        if table.shape == table_shape():
            return table
    except (OSError, ValueError):
        pass
    if sys.stderr.isatty():
        print(f"stipple: calibrating the tone of {kind} point set {seed} for "
              f"{dot_pixels:g}-pixel dots (once)", file=sys.stderr)
    table = calibrate(kind, seed, dot_pixels)
    write_cache(cached, lambda handle: np.save(handle, table))
    return table


def density_table(kind: str, seed: int, dot_pixels: float) -> np.ndarray:
    """The table for dots of ``dot_pixels`` (in the pixels they are drawn at): the measured
    sizes either side, interpolated in log size."""
    sizes = np.asarray(SIZES)
    d = float(np.clip(dot_pixels, sizes[0], sizes[-1]))
    upper = int(np.searchsorted(sizes, d))
    if upper == 0 or sizes[upper] == d:
        return measured_table(kind, seed, float(sizes[upper]))
    lower = upper - 1
    weight = (np.log(d) - np.log(sizes[lower])) / (np.log(sizes[upper]) - np.log(sizes[lower]))
    return ((1 - weight) * measured_table(kind, seed, float(sizes[lower]))
            + weight * measured_table(kind, seed, float(sizes[upper]))).astype(np.float32)


def density_texture(ctx, table: np.ndarray):
    """The table as a linearly filtered R32F texture, uploaded once per context and table."""
    import moderngl

    from .gpu.context import context_cache

    cache = context_cache(ctx, "dot densities")
    key = table.tobytes()
    texture = cache.get(key)
    if texture is None:
        table = np.ascontiguousarray(table, dtype=np.float32)
        texture = ctx.texture((table.shape[1], table.shape[0]), 1, table.tobytes(), dtype="f4")
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = False
        if len(cache) > 64:  # measuring makes many; keep the cache small
            for old in list(cache)[:32]:
                cache.pop(old).release()
        cache[key] = texture
    return texture
