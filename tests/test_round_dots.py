"""Round dots (issue 7): discs of one size on the page, evenly spaced, fixed to the object, at
any distance, with the tone of the shade. Renders are small spheres and flat quads at constant
shade (ambient = shade, no diffuse term), measured with stipple.metrics."""

from __future__ import annotations

import numpy as np
import pytest

import stipple
from stipple import metrics
from conftest import PAPER, interior, quad_mesh, sphere_mesh


def constant(shade: float, **overrides):
    """Style overrides for a constant shade over the whole object."""
    return dict(ambient=shade, diffuse=0.0, transparent=True, **overrides)


def picture(mesh, size=400, **overrides):
    """(brightness 0..1, the object's mask) of a transparent render."""
    pixels = np.asarray(stipple.render(mesh, size=(size, size), **overrides))
    return pixels[..., 0].astype(np.float64) / 255.0, pixels[..., 1] > 0


def tilted_quad(degrees: float):
    """A unit square turned about y by ``degrees`` from facing the camera."""
    vertices, faces = quad_mesh()
    a = np.radians(degrees)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (vertices - 0.5) @ turn.T, faces


def disc_area(diameter: float) -> float:
    return np.pi * diameter * diameter / 4


@pytest.fixture(scope="module")
def sphere():
    return sphere_mesh(5)


# -- shape -----------------------------------------------------------------------------------

def test_large_dots_are_round_discs_of_the_size_asked_for(gl, sphere):
    brightness, mask = picture(sphere, 480, **constant(0.8, dot_size=12))
    dots = metrics.dot_components(brightness, interior(mask, 14))
    single = dots.single(disc_area(12))
    assert single.sum() > 60
    assert np.median(dots.roundness[single]) <= 1.10
    areas = dots.areas[single]
    assert areas.std() / areas.mean() <= 0.2
    assert abs(np.median(areas) / disc_area(12) - 1) <= 0.2


def test_dots_stay_round_on_the_page_where_the_surface_turns_away(gl):
    """A surface at 70 degrees squashes anything drawn on it threefold; the dots are discs on
    the page, so they keep their shape."""
    brightness, mask = picture(tilted_quad(70), 480, **constant(0.8, dot_size=12,
                                                                projection="ortho", zoom=2.5))
    dots = metrics.dot_components(brightness, interior(mask, 14))
    single = dots.single(disc_area(12))
    assert single.sum() > 30
    assert np.median(dots.roundness[single]) <= 1.10
    assert abs(np.median(dots.areas[single]) / disc_area(12) - 1) <= 0.2


# -- spacing ---------------------------------------------------------------------------------

@pytest.mark.parametrize("mesh_name", ["sphere", "quad"])
def test_small_dots_at_a_light_tone_lie_apart_and_evenly(gl, sphere, mesh_name):
    mesh = sphere if mesh_name == "sphere" else tilted_quad(0)
    extra = {} if mesh_name == "sphere" else dict(zoom=1.4)
    brightness, mask = picture(mesh, 400, **constant(0.8, dot_size=4, **extra))
    region = interior(mask, 8)
    assert abs(metrics.ink_fraction(brightness, region) - 0.2) <= 0.03
    dots = metrics.dot_components(brightness, region)
    assert dots.single_ink_fraction(disc_area(4)) >= 0.9
    single = dots.single(disc_area(4))
    assert metrics.nearest_neighbour_cv(dots.centres[single]) <= 0.3


def test_blue_dots_put_far_less_power_at_low_frequencies_than_white_dots(gl):
    """The radial spectrum of blue-noise dots is low below the dots' own spacing; random dots of
    the same size and tone put as much power there as anywhere (measured ratio: about 0.2)."""
    powers = {}
    for noise in ("blue", "white"):
        brightness, mask = picture(tilted_quad(0), 400,
                                   **constant(0.8, dot_size=4, noise=noise, zoom=1.4))
        spacing = 0.75 / np.sqrt(0.22 / disc_area(4))  # the spacing the tone asks for
        powers[noise] = metrics.low_frequency_power(brightness, interior(mask, 8),
                                                    below=0.35 / spacing)
    assert powers["blue"] < 0.35 * powers["white"], powers


# -- tone ------------------------------------------------------------------------------------

@pytest.mark.parametrize("shade", [0.1, 0.3, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("options", [dict(), dict(noise="white"), dict(tone="three-tone")],
                         ids=["blue", "white", "three-tone"])
def test_the_tone_holds_on_a_sphere(gl, sphere, shade, options):
    """The mean brightness over constant shade I is I within 0.02: for black dots the ink
    fraction is 1 - I; three-tone mixes paper, grey and black to the same mean."""
    brightness, mask = picture(sphere, 320, **constant(shade, **options))
    region = interior(mask, 6)
    assert abs(brightness[region].mean() - shade) <= 0.02


@pytest.mark.parametrize("dot_size", [2, 3, 6, 12])
def test_the_tone_holds_at_every_dot_size(gl, sphere, dot_size):
    """Also towards the outline of the perspective view, where the surface's tilt to its own
    rays (which the calibration is measured at) is less than its tilt to the optical axis:
    taking the latter left 12 px dots at I = 0.5 0.022 short of the tone."""
    for shade in (0.2, 0.5, 0.8):
        brightness, mask = picture(sphere, 480, **constant(shade, dot_size=dot_size))
        region = interior(mask, dot_size + 4)
        assert abs(brightness[region].mean() - shade) <= 0.02, (dot_size, shade)


def test_dark_tones_of_small_dots_hold_at_every_phase_of_the_levels(gl, sphere):
    """An orthographic sphere takes one phase of the point set's levels all over; six scales
    over an octave take six. The share of a level's points the darkest tones draw runs from an
    eighth to all over the octave, so the calibration keeps tables for four phases
    (calibration.py): with one table for all of them, 3 px dots at I = 0.1 to 0.3 were off by
    up to 0.035 (measured: 0.016 now, measured at the tables' own phases; 0.022 at phases a
    little off them)."""
    for zoom in np.geomspace(0.9, 1.8, 7)[:-1]:
        for shade in (0.1, 0.2, 0.3):
            brightness, mask = picture(sphere, 400, **constant(shade, dot_size=3,
                                                                zoom=float(zoom),
                                                                projection="ortho"))
            error = brightness[interior(mask, 8)].mean() - shade
            assert abs(error) <= 0.02, (zoom, shade, error)


def test_blue_dots_give_the_tone_more_evenly_than_white_dots(gl, sphere):
    errors = {}
    for noise in ("blue", "white"):
        brightness, mask = picture(sphere, 400, **constant(0.7, noise=noise))
        errors[noise] = metrics.lowpass_tone_error(brightness, 0.7, interior(mask, 8), sigma=1.5)
    assert errors["blue"] <= 0.7 * errors["white"], errors


def test_three_tone_draws_grey_dots_on_paper_and_black_dots_on_grey(gl, sphere):
    light, mask = picture(sphere, 320, **constant(0.75, tone="three-tone"))
    dark, _ = picture(sphere, 320, **constant(0.25, tone="three-tone"))
    region = interior(mask, 6)
    def share(values, level):
        return np.isclose(values, level, atol=0.01).mean()

    assert share(light[region], 0.5) + share(light[region], 1.0) == 1.0
    assert share(dark[region], 0.0) + share(dark[region], 0.5) == 1.0
    # half the light half is grey dots, half the dark half black dots on the grey
    assert abs(share(light[region], 0.5) - 0.5) < 0.05
    assert abs(share(dark[region], 0.0) - 0.5) < 0.05


# -- constant size at any distance -----------------------------------------------------------

def test_dots_keep_their_size_and_the_tone_as_the_object_shrinks(gl):
    from stipple.io.mesh import bunny

    areas, inks = [], []
    for zoom in (1.0, 0.5, 0.25, 0.125):
        brightness, mask = picture(bunny(), 800, **constant(0.8, dot_size=4, zoom=zoom))
        region = interior(mask, 6)
        dots = metrics.dot_components(brightness, region)
        single = dots.single(disc_area(4))
        assert single.sum() > 12, zoom
        areas.append(np.median(dots.areas[single]))
        inks.append(metrics.ink_fraction(brightness, region))
    assert max(areas) / min(areas) <= 1.15 and min(areas) / max(areas) >= 0.85, areas
    assert max(inks) - min(inks) <= 0.03, inks


def test_with_object_scaling_dots_shrink_with_the_object(gl):
    from stipple.io.mesh import bunny

    areas = []
    for zoom in (1.0, 0.5):
        brightness, mask = picture(bunny(), 640, **constant(0.7, dot_size=8, zoom=zoom,
                                                            dot_scaling="object"))
        dots = metrics.dot_components(brightness, interior(mask, 10))
        areas.append(np.median(dots.areas[dots.single(disc_area(8 * zoom))]))
    # the paper's behaviour: a quarter of the area at half the zoom
    assert 0.18 <= areas[1] / areas[0] <= 0.35, areas


def test_object_scaling_keeps_the_same_dots_at_every_zoom(gl, sphere):
    """The dots are the object's own: zooming in by two doubles every distance between them."""
    from scipy.spatial import cKDTree

    centres = []
    for zoom in (1.0, 2.0):
        brightness, mask = picture(sphere, 400, **constant(0.85, dot_size=5 / zoom * zoom,
                                                           zoom=zoom, dot_scaling="object",
                                                           projection="ortho"))
        dots = metrics.dot_components(brightness, interior(mask, 6))
        centres.append((dots.centres - 200.0) / zoom)
    distance, _ = cKDTree(centres[1]).query(centres[0][np.hypot(*centres[0].T) < 80])
    assert np.median(distance) < 0.5


# -- in motion ---------------------------------------------------------------------------------

def frames_of(mesh, cameras, **overrides):
    """(pictures, depths, framings) of ``mesh`` seen through each of ``cameras`` in turn."""
    from stipple.render import MeshScene, resolve

    style, camera = resolve(None, cameras[0], **overrides)
    pictures, depths, framings = [], [], []
    with MeshScene(stipple.load_mesh(mesh)).renderer(style, camera) as renderer:
        for view in cameras:
            renderer.set_camera(view)
            renderer.draw()
            pictures.append(np.asarray(renderer.read()))
            depths.append(renderer.read_depth())
            framings.append(renderer.framing)
    return pictures, depths, framings


@pytest.mark.parametrize("view", [(20.0, 10.0), (50.0, 25.0), (110.0, -15.0), (200.0, 40.0)])
def test_dots_follow_a_turn_where_screen_halftones_do_not(gl, sphere, view):
    """Under a 1 degree turn of an orthographic sphere, the ink of the round dots lands on ink
    after the known motion; ordered dithering and error diffusion of the same shade images,
    which are tied to the screen, score about what a fresh pattern would."""
    from stipple.camera import Camera
    from stipple.halftone import bayer, floyd_steinberg

    azimuth, elevation = view
    cameras = [Camera(size=(320, 240), projection="ortho", view=(turned, elevation))
               for turned in (azimuth, azimuth + 1.0)]
    (a, b), (depth_a, depth_b), (framing_a, framing_b) = frames_of(sphere, cameras)
    (shade_a, shade_b), _, _ = frames_of(sphere, cameras, tone="plain")
    table = {"round dots": (a, b)}
    for name, halftone in (("Bayer", bayer), ("Floyd-Steinberg", floyd_steinberg)):
        table[name] = [np.where(depth < 1.0, halftone(shade / 255.0), 255).astype(np.uint8)
                       for shade, depth in ((shade_a, depth_a), (shade_b, depth_b))]
    scores = {}
    for name, (first, second) in table.items():
        scores[name] = (
            metrics.coherence(first, second, depth_a, framing_a, framing_b, depth_b=depth_b),
            metrics.chance_coherence(first, second, depth_a, framing_a, framing_b,
                                     depth_b=depth_b))
    print("\n1 degree turn, orthographic sphere: coherence (chance)")
    for name, (score, chance) in scores.items():
        print(f"  {name:16s} {score:.3f} ({chance:.3f})")
    # measured at (20, 10): round dots 0.897 (chance 0.665), Bayer 0.766 (0.664),
    # Floyd-Steinberg 0.694 (0.669): the ordered dither's small cells keep some ink in place
    # under a small motion. Round dots over the four views: 0.866 to 0.897 (0.852 to 0.876
    # when the thinning decided only the first dot of each tile, and centres were kept to an
    # eighth of a pixel).
    gain = {name: score - chance for name, (score, chance) in scores.items()}
    assert scores["round dots"][0] >= 0.85
    assert gain["round dots"] >= 1.5 * gain["Bayer"], gain
    assert abs(gain["Floyd-Steinberg"]) < 0.05, gain


def test_a_zoom_changes_the_blurred_picture_less_than_the_papers_dots(gl):
    """Zooming out from 1 to 1/8, eight pairs of frames 1 per cent apart: following the
    object, the blurred picture of the round dots (anti-aliased, as an animation draws them)
    changes less from frame to frame than that of the paper's texel dots, which the pixels
    resample every frame. (Measured: 0.62 times, 0.82 when the thinning decided only the first
    dot of each tile; dots that come and go as the object shrinks make up most of the rest.)"""
    from stipple.camera import Camera
    from stipple.io.mesh import bunny

    zooms = np.geomspace(1.0, 0.125, 8)
    flickers = {}
    for name, overrides in (("round", dict(aa="analytic")), ("texel", PAPER)):
        values = []
        for zoom in zooms:  # eight short runs of two frames, 1 per cent apart
            cameras = [Camera(size=(480, 360), projection="ortho", zoom=z)
                       for z in (zoom, zoom * 0.99)]
            pictures, depths, framings = frames_of(bunny(), cameras, ambient=0.6, diffuse=0.0,
                                                   **overrides)
            values.append(metrics.flicker(pictures, 1.5, depths=depths, framings=framings))
        flickers[name] = float(np.mean(values))
    print(f"\nzoom flicker (sigma 1.5 px, following the object): {flickers}")
    assert flickers["round"] <= 0.7 * flickers["texel"], flickers


@pytest.mark.parametrize("dot_size", [4, 12])
def test_the_tone_holds_in_close_ups(gl, dot_size):
    """Closer than the point set's cells are sized for (render.py ZOOM_IN_ROOM), the search
    blends in copies of the set at 1/2, 1/4, ... of its scale (lib/dots.glsl): six zooms over
    one octave take six phases of that blend, and two more lie octaves on. (A thicker slab
    made up for the missing points before: up to 0.1 too much ink at zoom 5 to 7, and 0.57
    short at zoom 16 and I = 0.2 with 4 px dots. One table over all phases for close-ups left
    up to 0.029 at dense tones, where the ink swings with the blend; the close-up phase tables
    of calibration.py hold it to 0.012 with 4 px dots and 0.017 with 12 px, against 0.028 and
    0.029.)"""
    for zoom in (*np.geomspace(4.0, 8.0, 7)[:-1], 13.0, 24.0):
        for shade in (0.1, 0.3, 0.5, 0.7, 0.9):
            brightness, mask = picture(tilted_quad(30), 400,
                                       **constant(shade, dot_size=dot_size, zoom=float(zoom),
                                                  projection="ortho"))
            region = interior(mask, dot_size + 4)
            error = brightness[region].mean() - shade
            assert abs(error) <= 0.02, (zoom, shade, error)


def test_only_close_ups_run_the_search_that_blends_in_finer_copies(gl, monkeypatch):
    """The search's close-up variant (DOT_FINER_COPIES) runs only where some pixel may be that
    close (render.py close_up), as its second walk costs llvmpipe a third of the search in
    every view; wherever no pixel is, it must draw exactly the plain search's dots, or a zoom
    that switches from one to the other would change them."""
    import importlib

    from stipple.camera import Camera
    from stipple.io.mesh import bunny
    from stipple.render import MeshScene, resolve

    render_module = importlib.import_module("stipple.render")  # stipple.render is a function

    def close_up_and_picture(zoom):
        style, camera = resolve(None, Camera(size=(320, 240), zoom=zoom))
        with MeshScene(bunny()).renderer(style, camera) as renderer:
            renderer.draw()
            needed = render_module.close_up(renderer.gbuffer_framing, renderer.centre,
                                            renderer.radius, renderer.render_size[1],
                                            renderer.dot_pixels, renderer.dot_cell)
            return needed, np.asarray(renderer.read())

    assert close_up_and_picture(4.0)[0]
    plain_needed, plain = close_up_and_picture(1.5)
    assert not plain_needed
    monkeypatch.setattr(render_module, "close_up", lambda *args: True)
    _, forced = close_up_and_picture(1.5)
    assert np.array_equal(plain, forced)


def test_close_ups_blend_the_finer_copy_in_without_a_pop(gl):
    """Over an octave of zooming in, 3 per cent a frame, the dots of the coarser copy leave and
    those of the finer one arrive in rank order: no frame changes the blurred picture much
    more than the others (measured: the largest change 1.18 times the median; switching from
    one copy to the next at the octave's middle gives 3.2 times there)."""
    from stipple.camera import Camera

    cameras = [Camera(size=(240, 240), projection="ortho", zoom=3.0 * 1.03 ** k)
               for k in range(25)]
    pictures, depths, framings = frames_of(tilted_quad(30), cameras, ambient=0.6,
                                           diffuse=0.0, aa="analytic", dot_size=4)
    changes = np.array([metrics.flicker(pictures[k:k + 2], 1.5, depths=depths[k:k + 2],
                                        framings=framings[k:k + 2])
                        for k in range(len(pictures) - 1)])
    assert changes.max() <= 1.6 * np.median(changes), changes


# -- the mesh and the volume paths, and the passes after ---------------------------------------

def test_volumes_get_round_dots_in_iso_and_dvr(gl):
    from stipple.volume import render_volume

    y, x = np.mgrid[:48, :48] / 47.0 - 0.5
    z = np.linspace(-0.5, 0.5, 48)[:, None, None]
    ball = (np.sqrt(x * x + y * y + z * z) < 0.4).astype(np.float32) * 1000
    for mode in ("iso", "dvr"):
        pixels = np.asarray(render_volume(ball, mode=mode, size=(320, 320), ranges=["500:"],
                                          ambient=0.8, diffuse=0.0, transparent=True,
                                          dot_size=6, smooth=1.0))
        region = interior(pixels[..., 1] > 0, 10)
        dots = metrics.dot_components(pixels[..., 0], region)
        single = dots.single(disc_area(6))
        assert single.sum() > 20, mode
        assert np.median(dots.roundness[single]) <= 1.15, mode


@pytest.mark.parametrize("dot_size, shade", [(4, 0.8), (6, 0.9)])
def test_an_object_that_fills_the_frame_keeps_its_dots_along_the_frame_edges(gl, dot_size,
                                                                             shade):
    """The thinning looks two tiles around each dot, past the frame's edge into the empty
    tiles around the grid: those must read as empty, not as dots that block their neighbours
    (an integer target cleared with a float's bits did, and left strips along the right and
    top edges of a close-up with 0.7 to 0.8 of the ink). A quad filling the frame has as much
    ink in each strip two dots wide along the edges as in its middle."""
    brightness, _ = picture(tilted_quad(0), 400, **constant(shade, zoom=3, dot_size=dot_size))
    middle = 1.0 - brightness[100:300, 100:300].mean()
    width = 2 * dot_size
    strips = {"left": brightness[:, :width], "right": brightness[:, -width:],
              "top": brightness[:width], "bottom": brightness[-width:]}
    ink = {edge: round(1.0 - strip.mean(), 3) for edge, strip in strips.items()}
    assert abs(middle - (1.0 - shade)) <= 0.02
    assert all(value >= 0.85 * middle for value in ink.values()), (middle, ink)


@pytest.mark.parametrize("dot_size, shade, options", [
    (3, 0.7, {}), (4, 0.8, {}), (12, 0.7, {}), (4, 0.6, {"tone": "three-tone"}),
    (4, 0.8, {"aa": "ssaa:2"})], ids=["3px", "4px", "12px", "three-tone", "ssaa"])
def test_a_close_up_is_the_middle_of_a_larger_picture(gl, dot_size, shade, options):
    """Along the frame's edges a picture has the dots it would have as the middle of a larger
    one: the dots centred just outside still reach in, and still thin the dots just inside
    (the renderer draws a guard band beyond the frame and crops it). An orthographic view
    widened by k pixels each side holds the same view in its middle; with the same cells of
    the point set, the two pictures agree there pixel for pixel. (Without the guard band
    about 6 per cent of the pixels in the strips two dots wide along the edges differ.)"""
    from stipple.render import MeshScene, resolve
    from stipple.camera import Camera

    def draw(size, zoom, cell=None):
        style, camera = resolve(None, Camera(size=(size, size), projection="ortho", zoom=zoom),
                                **constant(shade, dot_size=dot_size, **options))
        with MeshScene(stipple.load_mesh(tilted_quad(30))).renderer(style, camera) as renderer:
            if cell is not None:
                renderer.dot_cell = cell  # the small picture's cells, not the larger one's own
            renderer.draw()
            return np.asarray(renderer.read())[..., 0], renderer.dot_cell

    side, k = 240, 6 * dot_size
    small, cell = draw(side, 3.0)
    large, _ = draw(side + 2 * k, 3.0 * side / (side + 2 * k), cell)
    differ = small != large[k:k + side, k:k + side]
    strips = np.zeros_like(differ)
    width = 2 * dot_size
    strips[:width] = strips[-width:] = strips[:, :width] = strips[:, -width:] = True
    assert (1.0 - small / 255.0)[~strips].mean() == pytest.approx(1.0 - shade, abs=0.03)
    assert differ[strips].mean() <= 0.002, differ[strips].mean()
    assert differ[~strips].mean() <= 0.001


def test_the_guard_band_keeps_the_tiles_in_place_and_fits_the_driver(gl, sphere):
    """Whole tiles and whole 2x2 quads, three tiles at least, and no wider than the room the
    driver's largest target leaves: a picture as wide as that is still drawn."""
    from stipple.passes.dots import tile_size
    from stipple.render import _size_limit, guard_pixels

    for dot_pixels in (1.0, 2.5, 3.0, 4.0, 7.0, 12.0, 64.0):
        for analytic in (False, True):
            tile = tile_size(dot_pixels, analytic)
            guard = guard_pixels(dot_pixels, analytic)
            assert guard % tile == 0 and guard % 2 == 0 and 3 * tile <= guard < 3 * tile + 2 * tile
            narrow = guard_pixels(dot_pixels, analytic, room=guard - 1)
            assert narrow <= guard - 1 and narrow % tile == 0 and narrow % 2 == 0
    limit = _size_limit()
    pixels = np.asarray(stipple.render(sphere, size=(limit, 16), dot_size=4))
    assert pixels.shape == (16, limit)


def test_round_dots_are_deterministic(gl, sphere):
    a = np.asarray(stipple.render(sphere, size=(200, 200)))
    b = np.asarray(stipple.render(sphere, size=(200, 200)))
    c = np.asarray(stipple.render(sphere, size=(200, 200), seed=1))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_analytic_aa_gives_grey_disc_edges_and_keeps_the_tone(gl, sphere):
    brightness, mask = picture(sphere, 320, **constant(0.7, aa="analytic", dot_size=5))
    region = interior(mask, 8)
    grey = (brightness[region] > 0.05) & (brightness[region] < 0.95)
    assert grey.mean() > 0.05
    assert abs(brightness[region].mean() - 0.7) <= 0.02


def test_supersampling_keeps_the_dot_size_in_output_pixels(gl, sphere):
    brightness, mask = picture(sphere, 320, **constant(0.85, aa="ssaa:2", dot_size=8))
    dots = metrics.dot_components(brightness, interior(mask, 10))
    single = dots.single(disc_area(8))
    assert abs(np.median(dots.areas[single]) / disc_area(8) - 1) <= 0.25


# -- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("flags", [
    ["--dots", "square"], ["--noise", "pink"], ["--dot-scaling", "page"],
    ["--dot-size", "0.5"], ["--dot-size", "65"], ["--aa", "msaa:4"], ["--aa", "tangent:8"],
    ["--noise-scale", "40"],
])
def test_bad_round_dot_options_are_one_line_errors(tmp_path, flags):
    import subprocess
    import sys

    mesh = tmp_path / "tetrahedron.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    output = tmp_path / "out.png"
    result = subprocess.run([sys.executable, "-m", "stipple", "render", str(mesh), "-o",
                             str(output), *flags], capture_output=True, text=True)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("error: ")
    assert not output.exists()


# -- the benchmark's pass floor ----------------------------------------------------------------

def test_the_bench_pass_floor_copies_the_scene_where_it_drew_and_clears_the_rest(gl):
    """``stipple bench`` reports the dot passes beside the floor of a full-resolution pass
    (Renderer.pass_floor): it must do the pixel work the search and the fill do, no more and
    no less, or their times less its would not be their own work. So it reads and writes
    every pixel the scene drew, and only those, and the rest is the cleared target; a style
    without round dots has none."""
    from stipple.camera import Camera
    from stipple.io.mesh import bunny
    from stipple.render import MeshScene, resolve

    size = (160, 120)
    style, camera = resolve(None, Camera(size=size))
    with MeshScene(bunny()).renderer(style, camera) as renderer:
        renderer.draw()
        gbuffer = renderer.gbuffer
        width, height = renderer.render_size  # the frame and the guard band around it
        normal = np.frombuffer(gbuffer.normal.read(),
                               np.float32 if gbuffer.normal.dtype == "f4" else np.float16)
        drawn = normal.reshape(height, width, 4)[..., 3] != 0  # the view depth, 0 on paper
        # paper given a colour of its own, which a pass drawn there too would copy
        scene = np.frombuffer(gbuffer.colour.read(), np.uint8).reshape(height, width, 4).copy()
        scene[~drawn] = 7
        gbuffer.colour.write(scene.tobytes())
        run, megapixels = renderer.pass_floor()
        run()
        renderer.finish()
        copied = np.frombuffer(renderer.post.dots.records.read(), np.uint8)
    copied = copied.reshape(height, width, 4)
    assert 0.1 < drawn.mean() < 0.9
    assert np.array_equal(copied[drawn], scene[drawn])
    assert not copied[~drawn].any()
    assert drawn.sum() / 1e6 <= megapixels <= width * height / 1e6

    plain, camera = resolve("paper", Camera(size=size))
    with MeshScene(bunny()).renderer(plain, camera) as renderer:
        renderer.draw()
        assert renderer.pass_floor() is None
