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
from stipple.io.mesh import bunny
from stipple.passes.shading import style_defines
from stipple.viewer.scene import decode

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
    # stipples, not solid areas: most ink pixels touch paper
    ink = (grey < 128) & covered
    isolated = ink & ~ndimage.binary_erosion(ink)
    assert isolated.sum() / ink.sum() > 0.6
    assert (grey[~covered] == 255).all()  # paper around the model


def test_the_frame_time_readout_names_its_clock(page):
    for azimuth in (10, 20, 30):
        page.set_camera(view=[azimuth, 0])
        page.wait_drawn()
    page.page.wait_for_function("document.getElementById('readout').textContent !== ''",
                                timeout=30_000)
    text = page.js("() => document.getElementById('readout').textContent")
    assert "ms a frame" in text and ("timer query" in text or "wall clock" in text)


def test_the_page_compiles_the_shaders_python_builds(page):
    page.set_style(silhouettes=True, aa="tangent:8", lighting="gamma", gamma=2.0)
    page.wait_drawn()
    # three.js names every RawShaderMaterial program by two defines after the version line;
    # beside those the driver gets Python's build_source byte for byte
    def without_names(source):
        lines = source.split("\n")
        assert lines[1].startswith("#define SHADER_TYPE ")
        assert lines[2].startswith("#define SHADER_NAME ")
        return "\n".join(lines[:1] + lines[3:])

    compiled = {(without_names(p["vertex"]), without_names(p["fragment"]))
                for p in page.js("() => window.stipple.programSources()")}
    style = stipple.Style(silhouettes=True, aa="tangent:8", lighting="gamma", gamma=2.0)
    surface = (build_source("surface/surface.glsl", "vertex", "webgl2", style_defines(style)),
               build_source("surface/surface.glsl", "fragment", "webgl2", style_defines(style)))
    silhouette_defines = {"DEPTH_FROM_TEXTURE": False, "DIAGONAL_REACH": False}
    silhouette = tuple(build_source("post/silhouette.glsl", stage, "webgl2", silhouette_defines)
                       for stage in ("vertex", "fragment"))
    assert surface in compiled
    assert silhouette in compiled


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
    assert style["gamma"] == 2.0 and style["aa"] == "tangent:8" and style["silhouettes"]
    drop_file(page, "bad.toml", b"gamma = 'high'\n")
    assert "gamma" in page.message
    assert page.js("() => window.stipple.viewer.style.gamma") == 2.0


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


def test_stipple_view_noise_for_any_seed_is_python_s(bunny_url):
    from stipple.noise import linear_filter_cdf, noise_levels

    status, body = get(bunny_url, "/api/noise/16-7.stpl")
    assert status == 200
    header, arrays = decode(body)
    assert header["res"] == 16 and header["seed"] == 7
    assert np.array_equal(arrays["levels"], noise_levels(16, 7))
    assert np.array_equal(arrays["cdf"], linear_filter_cdf(16, 7))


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
    assert style["gamma"] == 2.7 and style["silhouettes"] is True and style["dot_size"] == 1.0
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
    page.set_style(aa="msaa:4")
    page.page.wait_for_function("window.stipple.viewer.message.includes('msaa')", timeout=30_000)
    assert "ssaa" in page.message  # what to use instead
    page.set_style(aa="ssaa:2")
    page.wait_drawn()
    page.page.wait_for_function("window.stipple.viewer.message === ''", timeout=30_000)
    assert page.picture()[0].shape == before.shape
