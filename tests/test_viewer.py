"""The WebGL2 viewer in headless Chromium (llvmpipe through ANGLE), and ``stipple view``.

The pictures are read from the page's output target (paper brightness and coverage) and
measured as the other image tests measure: ink fraction over the model, line pixels along the
outline, dot components; and against ``stipple.render`` for the same style, camera, seed and
size. The viewer must be built (``make test`` builds it).
"""

from __future__ import annotations

import base64
import http.client
import io
import json
import signal
import subprocess
import threading
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

import stipple
from stipple.gpu.programs import build_source
from stipple import metrics
from stipple.io.mesh import bunny
from stipple.passes.dots import tile_size
from stipple.passes.shading import TONE_DEFINES, style_defines
from stipple.viewer.scene import decode

from conftest import PAPER
from viewer_browser import STIPPLE, ViewerPage, built_viewer, chromium, stipple_view

SIZE = (480, 360)


@pytest.fixture(scope="module", autouse=True)
def viewer_is_built():
    if not (built_viewer() / "index.html").is_file():
        pytest.fail("the viewer is not built: run `make viewer` (make test does)")


@pytest.fixture(scope="module")
def browser():
    with chromium() as context:
        yield context


@pytest.fixture(scope="module")
def bunny_url():
    with stipple_view() as (_process, url):
        yield url


@pytest.fixture
def page(browser, bunny_url):
    viewer = ViewerPage(browser, bunny_url, SIZE)
    yield viewer
    viewer.page.close()


@pytest.fixture(scope="module")
def bunny_ply(tmp_path_factory) -> Path:
    """The built-in bunny as a PLY file, for what must go through files on both sides."""
    import trimesh

    mesh = bunny()
    path = tmp_path_factory.mktemp("bunny") / "bunny.ply"
    trimesh.Trimesh(mesh.positions, mesh.indices, process=False).export(path)
    return path


def ink_fraction(grey: np.ndarray, coverage: np.ndarray) -> float:
    return float((grey[coverage > 0] < 128).mean())


def outline(coverage: np.ndarray) -> np.ndarray:
    """Pixels of the model just inside its outer silhouette."""
    covered = coverage > 0
    return covered & ~ndimage.binary_erosion(covered, iterations=1)


def drop_file(page: ViewerPage, name: str, content: bytes) -> None:
    opened = page.js("() => window.stipple.viewer.filesOpened")
    page.js("""([name, data]) => {
        const bytes = Uint8Array.from(atob(data), (c) => c.charCodeAt(0));
        const transfer = new DataTransfer();
        transfer.items.add(new File([bytes], name));
        window.dispatchEvent(new DragEvent("drop", { dataTransfer: transfer, bubbles: true }));
    }""", [name, base64.b64encode(content).decode()])
    page.page.wait_for_function("n => window.stipple.viewer.filesOpened > n", arg=opened,
                                timeout=60_000)
    page.wait_drawn()


# -- the page -------------------------------------------------------------------------------

def test_page_loads_without_errors_and_draws_the_bunny_in_stipples(page):
    assert page.errors == []
    assert "bunny" in page.js("() => document.getElementById('status').textContent")
    grey, coverage = page.picture()
    assert grey.shape == (SIZE[1], SIZE[0])
    covered = coverage > 0
    assert 0.15 < covered.mean() < 0.6
    assert set(np.unique(grey[covered])) <= {0, 255}  # black dots on white, nothing between
    assert 0.2 < ink_fraction(grey, coverage) < 0.7
    # round dots of the default size, not solid areas: the dots are discs of --dot-size, and in
    # the light tones (under 30% ink seen from a distance) most of the ink lies in single dots
    style = stipple.Style()
    assert style.dots == "round"
    disc = np.pi * (style.dot_size / 2) ** 2
    inside = ndimage.binary_erosion(covered, iterations=4)
    dots = metrics.dot_components(grey, inside)
    assert len(dots.areas) > 200
    assert np.median(dots.areas) == pytest.approx(disc, rel=0.2)
    ink = (grey < 128).astype(float)
    light = ndimage.binary_opening(inside & (ndimage.gaussian_filter(ink, 4) < 0.3), iterations=3)
    light_dots = metrics.dot_components(grey, light)
    assert light_dots.single(disc).mean() > 0.8 and light_dots.single_ink_fraction(disc) > 0.5
    assert (grey[~covered] == 255).all()  # paper around the model


def test_the_frame_time_readout_names_its_clock(page):
    for azimuth in (10, 20, 30):
        page.set_camera(view=[azimuth, 0])
        page.wait_drawn()
    page.page.wait_for_function("document.getElementById('readout').textContent !== ''",
                                timeout=30_000)
    text = page.js("() => document.getElementById('readout').textContent")
    assert "ms a frame" in text and ("timer query" in text or "wall clock" in text)


def compiled_programs(page: ViewerPage) -> set[tuple[str, str]]:
    """The (vertex, fragment) sources the page's programs were compiled from. three.js names
    every RawShaderMaterial program by two defines after the version line; beside those the
    driver gets Python's build_source byte for byte."""
    def without_names(source):
        lines = source.split("\n")
        assert lines[1].startswith("#define SHADER_TYPE ")
        assert lines[2].startswith("#define SHADER_NAME ")
        return "\n".join(lines[:1] + lines[3:])

    return {(without_names(p["vertex"]), without_names(p["fragment"]))
            for p in page.js("() => window.stipple.programSources()")}


def python_program(name: str, defines: dict) -> tuple[str, str]:
    return tuple(build_source(name, stage, "webgl2", defines) for stage in ("vertex", "fragment"))


def test_the_page_compiles_the_shaders_python_builds(page):
    page.set_style(**PAPER, silhouettes=True, aa="tangent:8", lighting="gamma", gamma=2.0)
    page.wait_drawn()
    compiled = compiled_programs(page)
    style = stipple.Style(**PAPER, silhouettes=True, aa="tangent:8", lighting="gamma", gamma=2.0)
    assert python_program("surface/surface.glsl", style_defines(style)) in compiled
    silhouette_defines = {"DEPTH_FROM_TEXTURE": False, "DIAGONAL_REACH": False}
    assert python_program("post/silhouette.glsl", silhouette_defines) in compiled


@pytest.mark.parametrize("overrides", [{}, {"tone": "three-tone", "aa": "analytic",
                                            "noise": "white", "dot_size": 4.5}])
def test_the_page_compiles_the_round_dot_passes_python_builds(page, overrides):
    """The scene pass, the dot search and the three dot passes after it (passes/dots.py
    DotPasses: the tile a dot diameter wide, plus a pixel for analytic edges), from the very
    sources Python uses."""
    page.set_style(**overrides)
    page.wait_drawn()
    compiled = compiled_programs(page)
    style = stipple.Style(**overrides)
    assert style_defines(style)["DOTS_ROUND"]
    assert python_program("surface/surface.glsl", style_defines(style)) in compiled
    assert python_program("dots/search.glsl", {**style_defines(style),
                                               "FULLSCREEN_FAR": True}) in compiled
    analytic = style.aa == "analytic"
    defines = {"DOT_TILE": tile_size(float(style.dot_size), analytic),
               "TONE_THREE": style.tone == "three-tone", "DOTS_UNTHINNED": style.noise == "white",
               **{name: style_defines(style)[name] for name in TONE_DEFINES}}
    assert python_program("dots/compact.glsl", defines) in compiled
    assert python_program("dots/fill.glsl", {**defines, "AA_ANALYTIC": analytic,
                                             "FULLSCREEN_FAR": True}) in compiled
    thinned = {python_program("dots/thin.glsl", defines),
               python_program("dots/thin.glsl", {**defines, "THIN_LAST": True})}
    # white noise is drawn as it falls: no thinning round runs, none is compiled
    assert (thinned <= compiled) == (style.noise == "blue")


# -- controls change the picture the expected way --------------------------------------------

def test_higher_alpha_draws_more_ink(page):
    page.set_style(lighting="gamma", gamma=1.0, ambient=0.0, diffuse=1.0)
    light = ink_fraction(*page.picture())
    page.set_style(gamma=3.0)
    dark = ink_fraction(*page.picture())
    assert dark > light + 0.1


def test_larger_dot_size_draws_fewer_larger_dots(page):
    def dots(size):
        page.set_style(dot_size=size)
        grey, coverage = page.picture()
        ink = (grey < 128) & ndimage.binary_erosion(coverage > 0, iterations=3)
        labels, count = ndimage.label(ink)
        return count, ink.sum() / count

    fine_count, fine_area = dots(1.5)
    coarse_count, coarse_area = dots(4.5)
    assert coarse_count < fine_count / 2
    assert coarse_area > 3 * fine_area


def test_silhouettes_draw_the_outline_and_switching_them_off_removes_it(page):
    page.set_style(silhouettes=True)
    grey, coverage = page.picture()
    ring = outline(coverage)
    assert (grey[ring] < 128).mean() > 0.9
    page.set_style(silhouettes=False)
    grey_off, coverage_off = page.picture()
    assert (grey_off[outline(coverage_off)] < 128).mean() < 0.75
    lines = (grey < 128) & (grey_off >= 128)
    assert lines.sum() > ring.sum() * 0.8  # the line pixels are those the pass added
    page.set_style(silhouettes=True, line_darkness=0.0)
    grey_light, _ = page.picture()
    assert ((grey_light < 128) & (grey_off >= 128)).sum() == 0


# -- files ------------------------------------------------------------------------------------

def mesh_bytes(kind: str) -> bytes:
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    if kind == "off":
        lines = ["OFF", f"{len(sphere.vertices)} {len(sphere.faces)} 0"]
        lines += [" ".join(f"{v:.6f}" for v in vertex) for vertex in sphere.vertices]
        lines += ["3 " + " ".join(str(i) for i in face) for face in sphere.faces]
        return ("\n".join(lines) + "\n").encode()
    content = sphere.export(file_type=kind)
    return content.encode() if isinstance(content, str) else content


@pytest.mark.parametrize("kind", ["obj", "ply", "stl", "off", "glb"])
def test_a_dropped_mesh_replaces_the_model(page, kind):
    drop_file(page, f"sphere.{kind}", mesh_bytes(kind))
    assert page.message == ""
    assert page.js("() => window.stipple.viewer.scene.data.indices.length / 3") == 1280
    grey, coverage = page.picture()
    covered = coverage > 0
    # a sphere: a round disc in the middle of the picture
    ys, xs = np.nonzero(covered)
    width, height = np.ptp(xs) + 1, np.ptp(ys) + 1
    assert abs(width - height) <= 3
    assert covered.sum() == pytest.approx(np.pi * width * height / 4, rel=0.05)
    assert 0.1 < ink_fraction(grey, coverage) < 0.8
    assert page.errors == []


def test_the_served_bunny_is_drawn_with_back_faces_culled_and_a_dropped_mesh_two_sided(page):
    """stipple view found the bunny closed (MeshData.encloses), so the viewer culls its back
    faces (three.js FrontSide, 0); a dropped mesh is not checked in the browser and is drawn
    two-sided (DoubleSide, 2). Parity with stipple render, which draws two-sided, is tested
    above for the culled bunny."""
    side = "() => window.stipple.viewer.scenePass.material.side"
    assert page.js("() => window.stipple.viewer.scene.data.encloses") is True
    assert page.js(side) == 0
    drop_file(page, "sphere.obj", mesh_bytes("obj"))
    page.picture()
    assert page.js("() => window.stipple.viewer.scene.data.encloses") is False
    assert page.js(side) == 2


def test_a_dropped_garbage_file_shows_the_error_and_keeps_the_model(page):
    before, before_coverage = page.picture()
    drop_file(page, "broken.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2")
    assert "broken.ply" in page.message
    page.page.wait_for_selector("#message:not([hidden])")
    assert page.js("() => window.stipple.viewer.scene.data.name") == "built-in bunny"
    after, after_coverage = page.picture()
    assert np.array_equal(before, after) and np.array_equal(before_coverage, after_coverage)
    drop_file(page, "notes.txt", b"hello")
    assert "unknown format" in page.message


def test_a_dropped_nrrd_volume_is_ray_cast(page, tmp_path):
    import nrrd

    z, y, x = np.mgrid[-1:1:40j, -1:1:40j, -1:1:40j]
    ball = (1000 * np.exp(-3 * (x**2 + y**2 + z**2))).astype(np.int16)
    nrrd.write(str(tmp_path / "ball.nrrd"), ball.transpose(2, 1, 0), {"space": "LPS"},
               index_order="F")
    drop_file(page, "ball.nrrd", (tmp_path / "ball.nrrd").read_bytes())
    assert page.message == ""
    assert page.js("() => window.stipple.viewer.scene.data.kind") == "volume"
    grey, coverage = page.picture()
    covered = coverage > 0
    ys, xs = np.nonzero(covered)
    assert abs((np.ptp(xs) + 1) - (np.ptp(ys) + 1)) <= 4  # the iso surface of a ball: a disc
    assert 0.1 < ink_fraction(grey, coverage) < 0.8


def test_a_dropped_style_file_sets_the_style_and_a_bad_one_is_refused(page):
    preset = Path(stipple.__file__).parent / "presets" / "charcoal.toml"
    drop_file(page, "charcoal.toml", preset.read_bytes())
    style = page.js("() => window.stipple.viewer.style")
    assert style == {**stipple.load_style("charcoal").to_dict(), "noise_scale": None,
                     "light": [-1.0, 1.0, 1.0]} | {"light": style["light"]}
    charcoal = stipple.load_style("charcoal")
    assert (style["gamma"], style["aa"], style["silhouettes"]) == (
        charcoal.gamma, charcoal.aa, charcoal.silhouettes) != (None, stipple.Style().aa, False)
    drop_file(page, "bad.toml", b"gamma = 'high'\n")
    assert "gamma" in page.message
    assert page.js("() => window.stipple.viewer.style.gamma") == charcoal.gamma


# -- what the viewer finds renders the same in batch --------------------------------------------

def line_pixels(grey_on, grey_off):
    return (grey_on < 128) & (grey_off >= 128)


def test_a_style_saved_from_the_panel_renders_the_same_look_in_stipple_render(
        browser, bunny_ply, tmp_path):
    with stipple_view(str(bunny_ply)) as (_process, url):
        page = ViewerPage(browser, url, SIZE)
        page.js("() => window.stipple.viewer.applyPreset('pen-ink')")
        page.set_style(gamma=2.2, dot_size=2.0, line_width=2.0, ambient=0.05)
        page.set_camera(view=[35, 15], zoom=1.2)
        grey, coverage = page.picture()
        with page.page.expect_download() as download:
            page.page.get_by_text("save style (TOML)").click()
        style_file = tmp_path / "found.toml"
        download.value.save_as(style_file)
        flags = page.js("() => window.stipple.viewer.cameraFlags()").split()
        page.page.close()
    out = tmp_path / "batch.png"
    result = subprocess.run([*STIPPLE, "render", str(bunny_ply), "-o", str(out), "--style",
                             str(style_file), "--transparent", *flags],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    from PIL import Image

    batch = np.asarray(Image.open(out))
    assert batch.shape[:2] == grey.shape
    batch_grey, batch_coverage = batch[..., 0], batch[..., 1]
    assert ink_fraction(grey, coverage) == pytest.approx(ink_fraction(batch_grey, batch_coverage),
                                                         abs=0.02)
    covered, batch_covered = coverage > 0, batch_coverage > 0
    assert (covered & batch_covered).sum() / (covered | batch_covered).sum() > 0.98


@pytest.mark.parametrize("style, overrides, camera", [
    ("stipple", {}, {"view": (0, 0)}),
    ("stipple", {"silhouettes": True}, {"view": (30, 10)}),
    ("charcoal", {}, {"view": (-40, 20), "zoom": 1.3}),
    ("three-tone", {}, {"view": (60, -10)}),
    ("stipple", {"aa": "ssaa:2", "silhouettes": True, "line_width": 2.5}, {"view": (15, 5)}),
    ("stipple", {"aa": "analytic", "noise_filter": "linear", "seed": 0}, {"view": (90, 0)}),
    ("pen-ink", {"tone": "plain"}, {"view": (10, 30), "projection": "ortho"}),
    ("paper", {"silhouettes": True}, {"view": (30, 10)}),
    ("paper", {"aa": "tangent:8", "noise_filter": "linear"}, {"view": (-30, 0)}),
])
def test_parity_with_stipple_render(page, style, overrides, camera):
    """Same style, camera, seed and size: mean tone over the model within 0.02, and the line
    pixels (ink with silhouettes, paper without) overlapping by at least 90%."""
    mesh = bunny()

    def both(extra):
        page.js("name => window.stipple.viewer.applyPreset(name)", style)
        page.set_style(transparent=True, **{k: list(v) if isinstance(v, tuple) else v
                                            for k, v in {**overrides, **extra}.items()})
        page.set_camera(**{k: list(v) if isinstance(v, tuple) else v for k, v in camera.items()})
        viewer = page.picture()
        python = np.asarray(stipple.render(mesh, style, size=SIZE, transparent=True,
                                           **{**overrides, **extra}, **camera))
        return viewer, (python[..., 0], python[..., 1])

    (grey, coverage), (py_grey, py_coverage) = both({})
    tone = grey[coverage > 0].mean() / 255
    py_tone = py_grey[py_coverage > 0].mean() / 255
    assert tone == pytest.approx(py_tone, abs=0.02)
    covered, py_covered = coverage > 0, py_coverage > 0
    assert (covered & py_covered).sum() / (covered | py_covered).sum() > 0.98
    if stipple.load_style(style).replace(**overrides).silhouettes:
        (grey_off, _), (py_grey_off, _) = both({"silhouettes": False})
        lines, py_lines = line_pixels(grey, grey_off), line_pixels(py_grey, py_grey_off)
        assert py_lines.sum() > 500
        assert (lines & py_lines).sum() / py_lines.sum() >= 0.9
        assert (lines & py_lines).sum() / lines.sum() >= 0.9


# -- the same dots as stipple render ----------------------------------------------------------

# Mean absolute difference of the two pictures after a Gaussian blur of SAME_DOTS_SIGMA pixels
# (conftest.blurred_difference): the page and Python draw the same dots to the pixel on
# llvmpipe (0.0); a few dots rounded the other way stay far below it; every dot displaced by two
# pixels gives about 0.06, dots half a pixel larger about 0.08, unthinned dots about 0.12.
SAME_DOTS_TOLERANCE = 0.015
SAME_DOTS_SIGMA = 2.0


def assert_same_dots(name: str, viewer: tuple[np.ndarray, np.ndarray],
                     python: tuple[np.ndarray, np.ndarray]) -> None:
    """The viewer's picture draws the dots of Python's: the same coverage, the same picture
    after a blur, as many dots and as much ink. On failure both pictures and a magnified
    difference are written to tests/output/."""
    from PIL import Image

    from conftest import OUTPUT, blurred_difference

    (grey, coverage), (py_grey, py_coverage) = viewer, python
    covered, py_covered = coverage > 0, py_coverage > 0
    assert (covered & py_covered).sum() / (covered | py_covered).sum() > 0.98
    difference = blurred_difference(grey, py_grey, SAME_DOTS_SIGMA)
    # the tolerance tells dots apart: Python's own dots, displaced by two pixels, fail it
    displaced = blurred_difference(np.roll(py_grey, 2, axis=1), py_grey, SAME_DOTS_SIGMA)
    assert displaced > 2 * SAME_DOTS_TOLERANCE
    if difference > SAME_DOTS_TOLERANCE:
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(np.concatenate([grey, py_grey], axis=1)).save(
            OUTPUT / f"viewer-{name}-viewer-and-python.png")
        diff = np.abs(grey.astype(np.int16) - py_grey.astype(np.int16)).astype(np.uint8)
        Image.fromarray(255 - diff).save(OUTPUT / f"viewer-{name}-diff.png")
    assert difference <= SAME_DOTS_TOLERANCE, f"{name}: blurred difference {difference:.4f}"
    inside = ndimage.binary_erosion(covered & py_covered, iterations=3)
    count, py_count = dot_count(grey, inside), dot_count(py_grey, inside)
    assert py_count > 100
    assert count == pytest.approx(py_count, rel=0.03)
    # mean ink, three-tone's grey counted as half
    assert metrics.ink_fraction(grey, inside) == pytest.approx(
        metrics.ink_fraction(py_grey, inside), abs=0.01)


def dot_count(grey: np.ndarray, mask: np.ndarray) -> int:
    """Dots wholly inside ``mask``: black ones, and three-tone's grey ones (mid greys)."""
    black = metrics.dot_components(grey, mask)
    mid = np.where((grey > 64) & (grey < 192), 0, 255).astype(np.uint8)
    return len(black.areas) + len(metrics.dot_components(mid, mask).areas)


def viewer_and_python(page: ViewerPage, render, preset: str, overrides: dict, camera: dict):
    """The page's picture and ``render``'s (stipple.render or render_volume bound to the model)
    for one preset, style overrides and camera (the rest of the camera as Camera's defaults)."""
    as_json = lambda d: {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
    page.js("name => window.stipple.viewer.applyPreset(name)", preset)
    page.set_style(transparent=True, **as_json(overrides))
    page.set_camera(**as_json({"view": (0, 0), "zoom": 1.0, "projection": "perspective",
                               **camera}))
    viewer = page.picture()
    assert page.message == ""
    python = np.asarray(render(preset, size=SIZE, transparent=True, **overrides, **camera))
    return viewer, (python[..., 0], python[..., 1])


@pytest.mark.parametrize("name, preset, overrides, camera", [
    ("stipple", "stipple", {}, {"view": (0, 0)}),
    ("charcoal", "charcoal", {}, {"view": (-40, 20), "zoom": 1.3}),
    ("pen-ink", "pen-ink", {}, {"view": (30, 10)}),
    ("three-tone", "three-tone", {}, {"view": (60, -10)}),
    ("white", "stipple", {"noise": "white"}, {"view": (0, 0)}),
    ("ssaa", "stipple", {"aa": "ssaa:2", "silhouettes": True}, {"view": (15, 5)}),
    ("large-ortho", "stipple", {"dot_size": 6.0}, {"view": (10, 0), "projection": "ortho"}),
    ("near", "stipple", {}, {"view": (-20, 10), "zoom": 2.5}),
    ("close-up", "stipple", {}, {"view": (10, 0), "zoom": 6.0}),
    ("inside", "stipple", {}, {"view": (0, 0), "zoom": 12.0}),
    ("object-scaled", "stipple", {"dot_scaling": "object", "dot_size": 2.0}, {"zoom": 1.6}),
    ("paper-texels", "paper", {}, {"view": (0, 0)}),
    ("screen-texels", "stipple", {"dots": "texel"}, {"view": (20, 0), "zoom": 0.6}),
    ("blue-texels", "paper", {"noise": "blue", "aa": "tangent:8"}, {"view": (0, 0)}),
])
def test_the_viewer_draws_the_dots_stipple_render_draws(page, name, preset, overrides, camera):
    """Round dots (the default and every preset, white noise, ssaa, large dots, a near view, a
    close-up drawn from two copies of the point set, a view from inside the bunny, whose back
    faces are drawn there, dots that scale with the object) and the paper's texel dots: the
    page's picture of the bunny is stipple.render's for the same style and view."""
    mesh = bunny()
    viewer, python = viewer_and_python(
        page, lambda preset, **kw: stipple.render(mesh, preset, **kw), preset, overrides, camera)
    assert_same_dots(name, viewer, python)
    if overrides.get("tone", stipple.load_style(preset).tone) == "three-tone":
        grey, coverage = viewer  # grey dots on paper, black dots on grey
        levels = np.bincount(grey[coverage > 0], minlength=256) / (coverage > 0).sum()
        assert levels[127:129].sum() > 0.1 and levels[0] > 0.05 and levels[255] > 0.1


@pytest.mark.parametrize("overrides", [{"dot_size": 6.0}, {"aa": "ssaa:2"}],
                         ids=["6px", "ssaa"])
def test_a_close_up_has_stipple_render_s_dots_along_the_frame_edges(page, overrides):
    """The bunny filling the frame: along the edges, where the dots of the guard band beyond
    the frame reach in and thin the dots inside (render.py guard_pixels), the page draws
    stipple.render's dots too, pixel for pixel on llvmpipe."""
    mesh = bunny()
    (grey, _), (py_grey, _) = viewer_and_python(
        page, lambda preset, **kw: stipple.render(mesh, preset, **kw), "stipple", overrides,
        {"view": (10, 0), "zoom": 4.0})
    strips = np.zeros(grey.shape, dtype=bool)
    strips[:16] = strips[-16:] = strips[:, :16] = strips[:, -16:] = True
    assert (py_grey[strips] < 128).mean() > 0.05  # the object reaches the edges
    assert (grey != py_grey)[strips].mean() <= 0.002


@pytest.fixture(scope="module")
def sphere_url(tmp_path_factory):
    import trimesh

    from conftest import sphere_mesh

    path = tmp_path_factory.mktemp("sphere") / "sphere.ply"
    trimesh.Trimesh(*sphere_mesh(), process=False).export(path)
    with stipple_view(str(path)) as (_process, url):
        yield url, path


@pytest.mark.parametrize("preset, overrides", [
    ("stipple", {}), ("three-tone", {}), ("stipple", {"dot_size": 12.0, "aa": "analytic"}),
])
def test_the_viewer_draws_the_sphere_s_dots_as_stipple_render(browser, sphere_url, preset,
                                                              overrides):
    url, path = sphere_url
    page = ViewerPage(browser, url, SIZE)
    try:
        viewer, python = viewer_and_python(
            page, lambda preset, **kw: stipple.render(path, preset, **kw), preset, overrides,
            {"view": (20, 15)})
        assert_same_dots(f"sphere-{preset}-{len(overrides)}", viewer, python)
        if overrides.get("dot_size") == 12.0:  # large dots: discs, round on the page
            grey, coverage = viewer
            dots = metrics.dot_components(grey, ndimage.binary_erosion(coverage > 0, iterations=3))
            disc = np.pi * 6.0 ** 2
            single = dots.single(disc)
            assert single.sum() > 20
            assert np.median(dots.roundness[single]) <= 1.10
            assert np.median(dots.areas[single]) == pytest.approx(disc, rel=0.2)
    finally:
        page.page.close()


def test_the_page_interpolates_the_tone_calibration_as_python_does(page):
    from stipple.calibration import density_table

    for dot_pixels in (3.0, 3.5, 7.25, 1.0, 40.0):
        table = page.js("([kind, size]) => window.stipple.densityTable(kind, 0, size)",
                        ["blue", dot_pixels])
        values = np.asarray(table["values"], dtype=np.float32).reshape(table["shape"])
        np.testing.assert_allclose(values, density_table("blue", 0, dot_pixels), rtol=1e-6)


def test_an_orbit_by_mouse_gives_camera_flags_that_stipple_render_follows(page, bunny_ply,
                                                                             tmp_path):
    canvas = page.page.locator("#view").bounding_box()
    x, y = canvas["x"] + canvas["width"] / 2, canvas["y"] + canvas["height"] / 2
    page.page.mouse.move(x, y)
    page.page.mouse.down()
    page.page.mouse.move(x + 80, y + 30, steps=5)
    page.page.mouse.up()
    page.page.mouse.wheel(0, -200)
    page.page.wait_for_timeout(200)
    page.wait_drawn()
    camera = page.js("() => window.stipple.viewer.camera")
    assert abs(camera["view"][0]) > 5 and abs(camera["view"][1]) > 2 and camera["zoom"] > 1.01
    grey, coverage = page.picture()
    flags = page.js("() => window.stipple.viewer.cameraFlags()").split()
    out = tmp_path / "orbit.png"
    result = subprocess.run([*STIPPLE, "render", str(bunny_ply), "-o", str(out), "--transparent",
                             *flags], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    from PIL import Image

    batch_coverage = np.asarray(Image.open(out))[..., 1] > 0
    covered = coverage > 0
    assert (covered & batch_coverage).sum() / (covered | batch_coverage).sum() > 0.97


def test_export_at_a_larger_size_is_drawn_at_that_size(page):
    from PIL import Image

    large = (SIZE[0] * 2, SIZE[1] * 2)
    png = base64.b64decode(page.js("size => window.stipple.png(size)", list(large)))
    image = np.asarray(Image.open(io.BytesIO(png)))
    assert image.shape == (large[1], large[0])
    grey, coverage = page.picture(large)
    assert np.array_equal(image, grey)
    # drawn, not upscaled: the dots keep their size in pixels, so there are about 4x as many
    small_grey, small_coverage = page.picture()
    _, small_dots = ndimage.label((small_grey < 128) & (small_coverage > 0))
    _, large_dots = ndimage.label((grey < 128) & (coverage > 0))
    assert 2.5 < large_dots / small_dots < 6
    assert np.array_equal(page.picture()[0], small_grey)  # the view itself is unchanged


# -- stipple view --------------------------------------------------------------------------------

def get(url: str, path: str, host: str | None = None) -> tuple[int, bytes]:
    """A GET with the path sent exactly as given (no client-side normalisation)."""
    address, port = url.split("//", 1)[1].rstrip("/").rsplit(":", 1)
    connection = http.client.HTTPConnection(address, int(port), timeout=30)
    connection.putrequest("GET", path, skip_accept_encoding=True, skip_host=host is not None)
    if host is not None:
        connection.putheader("Host", host)
    connection.endheaders()
    response = connection.getresponse()
    body = response.read()
    connection.close()
    return response.status, body


def test_stipple_view_serves_the_model_and_nothing_else(bunny_ply, browser):
    with stipple_view(str(bunny_ply)) as (process, url):
        assert url.startswith("http://127.0.0.1:")
        status, body = get(url, "/api/scene.stpl")
        assert status == 200
        header, arrays = decode(body)
        assert header["kind"] == "mesh" and arrays["indices"].shape == (75408, 3)
        assert get(url, "/")[0] == 200 and get(url, "/index.html")[0] == 200
        secret = Path(bunny_ply).parent / "secret.txt"
        secret.write_text("not for the web")
        for path in ["/../../../../etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
                     "/..%2f..%2f..%2fetc%2fpasswd", "/assets/../../../../etc/passwd",
                     "//etc/passwd", "/etc/passwd", str(secret), "/" + secret.name,
                     "/" + bunny_ply.name, "/assets/", "/assets", "/data/", "/%00",
                     "/api/noise/999-0.stpl", "/api/", "/..\\..\\etc\\passwd"]:
            status, body = get(url, path)
            assert status in (403, 404), path
            assert b"root:" not in body and b"not for the web" not in body
        port = int(url.rstrip("/").rsplit(":", 1)[1])
        assert listening_addresses(port) == {"127.0.0.1"}
        assert get(url, "/index.html", host=f"evil.example:{port}")[0] == 403  # DNS rebinding
        assert get(url, "/index.html", host=f"localhost:{port}")[0] == 200
        page = ViewerPage(browser, url, SIZE)
        assert page.js("() => window.stipple.viewer.scene.data.name") == "bunny.ply"
        assert page.errors == []
        page.page.close()
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=20) == 0
        assert "Traceback" not in process.stderr.read()


def listening_addresses(port: int) -> set[str]:
    """The local addresses listening on ``port``, from /proc/net/tcp and tcp6."""
    import socket

    found = set()
    for name, family in (("/proc/net/tcp", socket.AF_INET), ("/proc/net/tcp6", socket.AF_INET6)):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, local_port = local.split(":")
            if int(local_port, 16) != port or state != "0A":  # 0A: LISTEN
                continue
            raw = bytes.fromhex(address)
            if family == socket.AF_INET:
                found.add(socket.inet_ntop(family, raw[::-1]))
            else:
                words = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
                found.add(socket.inet_ntop(family, words))
    return found


@pytest.mark.parametrize("kind", ["white", "blue"])
def test_stipple_view_noise_for_any_seed_is_python_s(bunny_url, kind):
    from stipple.noise import linear_filter_cdf, noise_levels

    status, body = get(bunny_url, f"/api/noise-{kind}-16-7.stpl")
    assert status == 200
    header, arrays = decode(body)
    assert (header["noise"], header["res"], header["seed"]) == (kind, 16, 7)
    assert np.array_equal(arrays["levels"], noise_levels(16, 7, kind))
    assert np.array_equal(arrays["cdf"], linear_filter_cdf(16, 7, kind=kind))


def test_stipple_view_serves_python_s_point_sets_and_tone_calibrations(bunny_url):
    from stipple.calibration import SIZES, measured_table
    from stipple.pointset import point_texels

    status, body = get(bunny_url, "/api/points-white-7.stpl")
    assert status == 200
    header, arrays = decode(body)
    assert (header["noise"], header["seed"]) == ("white", 7)
    assert np.array_equal(arrays["texels"], point_texels("white", 7))
    status, body = get(bunny_url, "/api/dot-table-blue-0-d3.stpl")
    assert status == 200
    header, arrays = decode(body)
    assert header["dot_pixels"] == 3.0
    assert np.array_equal(arrays["table"], measured_table("blue", 0, 3.0))
    assert 5.0 not in SIZES  # the tables are those of the measured sizes alone
    for path in ["/api/dot-table-blue-0-d5.stpl", "/api/points-pink-0.stpl",
                 "/api/noise-pink-16-0.stpl", "/api/points-blue-99999999999.stpl",
                 "/api/noise/16-7.stpl"]:
        assert get(bunny_url, path)[0] == 404, path


@pytest.mark.parametrize("content, suffix, code, words", [
    (None, ".ply", 3, "file not found"),
    (b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2", ".ply", 3, "truncated"),
    (b"hello", ".xyz", 3, "unknown"),
])
def test_stipple_view_refuses_a_bad_file_before_serving(tmp_path, content, suffix, code, words):
    path = tmp_path / f"model{suffix}"
    if content is not None:
        path.write_bytes(content)
    result = subprocess.run([*STIPPLE, "view", "--no-browser", str(path)], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == code
    assert result.stdout == ""  # no URL: nothing was served
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0]


def test_stipple_view_warns_when_listening_beyond_loopback():
    with stipple_view("--host", "0.0.0.0") as (process, url):
        process.send_signal(signal.SIGINT)
        process.wait(timeout=20)
        assert "warning: listening on 0.0.0.0" in process.stderr.read()


def test_stipple_view_shows_a_volume(browser):
    stent = Path(stipple.__file__).parent / "data" / "stent.nrrd"
    with stipple_view(str(stent)) as (_process, url):
        page = ViewerPage(browser, url, SIZE)
        assert page.js("() => window.stipple.viewer.scene.data.kind") == "volume"
        page.js("() => window.stipple.viewer.setVolumeField('ranges', ['600:'])")
        page.set_style(silhouettes=True)
        page.set_camera(zoom=1.3)
        grey, coverage = page.picture()
        assert page.errors == [] and page.message == ""
        python = np.asarray(stipple.render_volume(stent, size=SIZE, ranges=["600:"], zoom=1.3,
                                                  silhouettes=True, transparent=True))
        covered, py_covered = coverage > 0, python[..., 1] > 0
        assert (covered & py_covered).sum() / (covered | py_covered).sum() > 0.9
        assert ink_fraction(grey, coverage) == pytest.approx(
            ink_fraction(python[..., 0], python[..., 1]), abs=0.03)
        page.js("() => window.stipple.viewer.setVolumeField('mode', 'dvr')")
        page.js("() => window.stipple.viewer.setVolumeField('ranges', ['250:600=0.05', '600:=1'])")
        grey_dvr, coverage_dvr = page.picture()
        assert (coverage_dvr > 0).sum() > covered.sum()  # the faint aorta shows around the stent
        page.page.close()


@pytest.mark.parametrize("volume, preset, overrides", [
    ({}, "stipple", {}),
    ({}, "three-tone", {}),
    ({"mode": "dvr"}, "stipple", {"silhouettes": True}),
])
def test_the_viewer_draws_a_volume_s_round_dots_as_stipple_volume(browser, volume, preset,
                                                                  overrides):
    """Round dots through the volume ray caster (iso and dvr), as render_volume draws them."""
    skull = Path(stipple.__file__).parent / "data" / "skull.nrrd"
    with stipple_view(str(skull)) as (_process, url):
        page = ViewerPage(browser, url, SIZE)
        try:
            for name, value in volume.items():
                page.js("([k, v]) => window.stipple.viewer.setVolumeField(k, v)", [name, value])
            viewer, python = viewer_and_python(
                page, lambda preset, **kw: stipple.render_volume(skull, preset, **volume, **kw),
                preset, overrides, {"view": (20, 10)})
            assert_same_dots(f"skull-{volume.get('mode', 'iso')}-{preset}", viewer, python)
            assert page.errors == []
        finally:
            page.page.close()


def test_composited_dvr_with_round_dots_is_refused_as_python_refuses_it(browser):
    stent = Path(stipple.__file__).parent / "data" / "stent.nrrd"
    with stipple_view(str(stent)) as (_process, url):
        page = ViewerPage(browser, url, SIZE)
        page.js("() => window.stipple.viewer.setVolumeField('mode', 'dvr')")
        page.js("() => window.stipple.viewer.setVolumeField('composite', true)")
        page.page.wait_for_function("window.stipple.viewer.message.includes('--composite')",
                                    timeout=30_000)
        assert "--dots texel" in page.message
        with pytest.raises(stipple.UsageError, match="--composite"):
            stipple.render_volume(stent, size=SIZE, mode="dvr", composite=True)
        page.set_style(**PAPER)  # the paper's texel dots composite every sample
        page.wait_drawn()
        page.page.wait_for_function("window.stipple.viewer.message === ''", timeout=30_000)
        page.page.close()


# -- the static page ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def static_url():
    """The built files behind a plain static file server: no stipple server at all."""
    class QuietHandler(SimpleHTTPRequestHandler):
        def log_message(self, format, *args):
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0),
                                 partial(QuietHandler, directory=str(built_viewer())))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


def test_the_built_page_works_static_on_the_built_in_bunny(browser, static_url):
    page = ViewerPage(browser, static_url, SIZE)
    assert page.js("() => window.stipple.viewer.served") is False
    assert page.js("() => window.stipple.viewer.scene.data.name") == "built-in bunny"
    grey, coverage = page.picture()
    assert 0.2 < ink_fraction(grey, coverage) < 0.7
    # the point set and calibrations shipped beside the page draw stipple.render's dots, for
    # round dots of the default size and of one between two measured sizes
    mesh = bunny()
    for overrides in ({}, {"dot_size": 5.0, "noise": "white"}):
        viewer, python = viewer_and_python(
            page, lambda preset, **kw: stipple.render(mesh, preset, **kw), "stipple", overrides, {})
        assert_same_dots(f"static-{len(overrides)}", viewer, python)
    page.set_style(seed=5)
    page.page.wait_for_function("window.stipple.viewer.message.includes('stipple view')",
                                timeout=30_000)
    page.set_style(seed=0, noise_res=64)
    page.wait_drawn()
    assert page.message == ""
    # only console errors are the 404s of the absent server API and of the unshipped noise
    unexpected = [e for e in page.errors if "404" not in e and "Failed to load" not in e]
    assert unexpected == []
    page.page.close()


def controller(page: ViewerPage, name: str):
    """The panel's control of the field shown as ``name``."""
    import re

    label = page.page.locator(".lil-name", has_text=re.compile(f"^{re.escape(name)}$"))
    return page.page.locator(".lil-controller", has=label).first


def test_the_panel_itself_drives_the_style_and_the_picture(page):
    controller(page, "preset").locator("select").select_option("pen-ink")
    page.wait_drawn()
    style = page.js("() => window.stipple.viewer.style")
    pen_ink = stipple.load_style("pen-ink")
    assert (style["gamma"], style["silhouettes"], style["dot_size"]) == (
        pen_ink.gamma, True, pen_ink.dot_size)
    with_lines, coverage = page.picture()
    controller(page, "silhouettes").locator("input").uncheck()
    page.wait_drawn()
    assert page.js("() => window.stipple.viewer.style.silhouettes") is False
    without_lines, _ = page.picture()
    assert (with_lines[outline(coverage)] < 128).mean() > (
        without_lines[outline(coverage)] < 128).mean() + 0.2
    gamma = controller(page, "gamma").locator("input").last
    gamma.fill("5")
    gamma.press("Enter")
    page.wait_drawn()
    assert page.js("() => window.stipple.viewer.style.gamma") == 5
    assert ink_fraction(*page.picture()) > ink_fraction(without_lines, coverage) + 0.05
    assert page.js("() => window.stipple.viewer.preset") == "(custom)"


def test_a_mode_the_browser_cannot_draw_is_refused_and_the_view_kept(page):
    before, _ = page.picture()
    page.set_style(**PAPER, aa="msaa:4")
    page.page.wait_for_function("window.stipple.viewer.message.includes('msaa')", timeout=30_000)
    assert "ssaa" in page.message  # what to use instead
    page.js("() => window.stipple.viewer.applyPreset('stipple')")
    page.set_style(aa="tangent:8")  # round dots are discs: Python refuses it too
    page.page.wait_for_function("window.stipple.viewer.message.includes('round dots')",
                                timeout=30_000)
    assert "analytic" in page.message
    with pytest.raises(stipple.UsageError, match="cannot anti-alias round dots"):
        stipple.render(bunny(), size=SIZE, aa="tangent:8")
    page.set_style(aa="ssaa:2")
    page.wait_drawn()
    page.page.wait_for_function("window.stipple.viewer.message === ''", timeout=30_000)
    assert page.picture()[0].shape == before.shape
