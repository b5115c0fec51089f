"""Animations: camera paths, a renderer that draws many views, videos and frame folders that
decode to what was drawn, workers that change nothing, coherence of the dots under motion, and
outputs that are whole or absent."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from conftest import PAPER, run_cli, sphere_mesh
from stipple.camera import Camera
from stipple.halftone import floyd_steinberg


@pytest.fixture(scope="module")
def sphere_ply(tmp_path_factory):
    import trimesh
    path = tmp_path_factory.mktemp("mesh") / "sphere.ply"
    vertices, faces = sphere_mesh(4)
    trimesh.Trimesh(vertices, faces).export(path)
    return path


def frame_files(folder):
    return sorted(p for p in os.listdir(folder) if p.endswith(".png"))


# -- camera paths ------------------------------------------------------------------------------

def test_a_full_turn_loops_and_a_partial_one_reaches_its_end():
    from stipple.animation.path import turntable

    views = turntable(Camera(view=(10.0, 5.0)), (0, 0, 1), 8)
    azimuths = [v.camera.view[0] for v in views]
    assert azimuths[0] == 10.0 and np.allclose(np.diff(azimuths), 45.0)
    assert azimuths[-1] == pytest.approx(10.0 + 315.0)  # one step short: no doubled frame
    sweep = turntable(Camera(view=(0.0, 0.0), zoom=1.0), (0, 0, 1), 5, orbit=90,
                      elevation_to=40, zoom_to=4)
    assert sweep[-1].camera.view == pytest.approx((90.0, 40.0))
    zooms = [v.camera.zoom for v in sweep]
    assert zooms[-1] == pytest.approx(4.0)
    assert np.allclose(np.diff(np.log(zooms)), math.log(4) / 4)  # an even dolly


def test_keyframes_take_the_short_way_round_and_ease_in_and_out(tmp_path):
    from stipple.animation.path import keyframe_views, load_path

    path = tmp_path / "path.toml"
    path.write_text("[[keyframes]]\ntime = 0\nview = [350, 0]\n"
                    "[[keyframes]]\ntime = 1\nview = [10, 20]\nzoom = 2\n"
                    "[[keyframes]]\ntime = 2\nview = [40, 30]\n")
    views = keyframe_views(load_path(path), Camera(), (0, 0, 1), fps=10)
    assert len(views) == 21
    azimuths = np.array([v.camera.view[0] for v in views])
    # 350 -> 10 passes through 360, never back through 180
    assert azimuths[10] % 360 == pytest.approx(10.0) and np.all(np.diff(azimuths) > 0)
    assert azimuths.max() - azimuths.min() == pytest.approx(50.0)
    # the keyframes are met at their times, zoom included (the third keeps the camera's)
    assert views[10].camera.view[1] == pytest.approx(20.0)
    assert views[10].camera.zoom == pytest.approx(2.0) and views[20].camera.zoom == 1.0
    steps = np.diff(azimuths)
    assert steps[0] < 0.2 * steps.max() and steps[-1] < 0.2 * steps.max()  # eases in and out
    elevations = [v.camera.view[1] for v in views]
    assert max(elevations) <= 30.0 + 1e-9  # no overshoot past the last keyframe


def test_json_path_file_and_a_light_keyframe(tmp_path):
    from stipple.animation.path import keyframe_views, load_path

    path = tmp_path / "path.json"
    path.write_text(json.dumps({"keyframes": [
        {"time": 0, "view": "0,0", "light": [1, 0, 0]},
        {"time": 0.5, "view": [0, 0], "light": [0, 0, 1]}]}))
    views = keyframe_views(load_path(path), Camera(), (0, 0, 1), fps=4)
    assert views[0].light == pytest.approx((1.0, 0.0, 0.0))
    assert views[-1].light == pytest.approx((0.0, 0.0, 1.0))
    middle = np.array(views[1].light)
    assert np.linalg.norm(middle) == pytest.approx(1.0) and middle[0] > 0 and middle[2] > 0


def test_light_following_the_object_stays_fixed_in_the_objects_frame():
    from stipple.animation.path import turntable, view_rotation

    light = (-1.0, 1.0, 1.0)
    fixed = turntable(Camera(up="z"), light, 6, light_follows="object")
    in_object = [view_rotation(v.camera).T @ np.array(v.light) for v in fixed]
    assert np.allclose(in_object, in_object[0])
    assert np.allclose(fixed[0].light, np.array(light) / np.sqrt(3))
    following = turntable(Camera(up="z"), light, 6)
    assert all(np.allclose(v.light, following[0].light) for v in following)
    assert not np.allclose(fixed[3].light, following[3].light)


def test_light_following_the_object_lights_the_other_side_after_half_a_turn():
    import stipple
    from scipy import ndimage

    vertices, faces = sphere_mesh(4)
    pictures = {}
    for follows in ("camera", "object"):
        frames = list(stipple.animate((vertices, faces), frames=2, orbit=360,
                                      light_follows=follows, light=(-1, 0, 0.3),
                                      size=(160, 120)))
        pictures[follows] = [ndimage.gaussian_filter(np.asarray(f, float), 4) for f in frames]

    def left_minus_right(picture):
        return picture[:, :80].mean() - picture[:, 80:].mean()

    # lit from the left in the first frame either way (paper is bright)
    assert left_minus_right(pictures["camera"][0]) > 10
    # after 180 degrees the camera's light still comes from the left, the object's from the
    # right
    assert left_minus_right(pictures["camera"][1]) > 10
    assert left_minus_right(pictures["object"][1]) < -10


# -- one renderer, many views ------------------------------------------------------------------

VIEWS = [((az, el), zoom) for az, el, zoom in [(0, 0, 1), (37, 10, 1.2), (90, -20, 1), (145, 45, 0.8),
                                               (200, 5, 1.5), (260, -40, 1), (300, 80, 1.1),
                                               (-30, 15, 2.0), (0, 0, 1), (720.5, 1, 1)]]


@pytest.mark.parametrize("overrides", [{}, {"silhouettes": True, "aa": "ssaa:2"}],
                         ids=["stipple", "silhouettes-ssaa"])
def test_a_renderer_reused_over_ten_views_draws_what_ten_fresh_ones_draw(overrides):
    from stipple.io.mesh import bunny
    from stipple.render import MeshScene, resolve

    style, camera = resolve(None, Camera(size=(160, 120)), **overrides)
    scene = MeshScene(bunny())
    reused = []
    with scene.renderer(style, camera) as renderer:
        buffers = (renderer.surface.positions, renderer.surface.normals, renderer.surface.ibo)
        for view, zoom in VIEWS:
            renderer.set_camera(camera.replace(view=view, zoom=zoom))
            renderer.draw()
            reused.append(np.asarray(renderer.read()))
        surface = renderer.surface  # re-framed, not re-uploaded
        assert (surface.positions, surface.normals, surface.ibo) == buffers
    for (view, zoom), pixels in zip(VIEWS, reused):
        with scene.renderer(style, camera.replace(view=view, zoom=zoom)) as fresh:
            fresh.draw()
            assert np.array_equal(np.asarray(fresh.read()), pixels), (view, zoom)
    assert not np.array_equal(reused[0], reused[1])


def test_a_volume_renderer_reused_over_views_draws_what_fresh_ones_draw():
    from stipple.render import resolve
    from stipple.volume import VolumeOptions, VolumeScene, prepare_field
    from stipple.io.volume import from_array

    z, y, x = np.mgrid[:40, :40, :40].astype(np.float32)
    data = 1000.0 * (((x - 20) ** 2 + (y - 20) ** 2 + (z - 20) ** 2 < 15 ** 2)
                     | ((np.abs(x - 30) < 4) & (np.abs(y - 20) < 4)))
    scene = VolumeScene(prepare_field(from_array(data)), VolumeOptions(iso=500.0))
    style, camera = resolve(None, Camera(size=(96, 72), up="z"), silhouettes=True)
    views = VIEWS[:5]
    with scene.renderer(style, camera) as renderer:
        textures = renderer.volume_pass.textures()
        reused = []
        for view, zoom in views:
            renderer.set_camera(camera.replace(view=view, zoom=zoom))
            renderer.draw()
            reused.append(np.asarray(renderer.read()))
        assert renderer.volume_pass.textures() == textures  # re-framed, not re-uploaded
    for (view, zoom), pixels in zip(views, reused):
        with scene.renderer(style, camera.replace(view=view, zoom=zoom)) as fresh:
            fresh.draw()
            assert np.array_equal(np.asarray(fresh.read()), pixels), (view, zoom)


def test_a_view_change_orders_the_cells_again_and_uploads_nothing(monkeypatch):
    from stipple.io.mesh import bunny
    from stipple.passes import draw_order
    from stipple.render import MeshScene, resolve

    orders = []
    original = draw_order.CellOrder.nearest_first
    monkeypatch.setattr(draw_order.CellOrder, "nearest_first",
                        lambda self, mv: orders.append(1) or original(self, mv))
    style, camera = resolve(None, Camera(size=(64, 48)))
    with MeshScene(bunny()).renderer(style, camera) as renderer:
        writes = []
        for buffer in (renderer.surface.positions, renderer.surface.normals,
                       renderer.surface.ibo):
            monkeypatch.setattr(buffer, "write", lambda *a, **k: writes.append(1))
        renderer.draw()
        renderer.draw()
        renderer.set_camera(camera)  # the same view
        renderer.draw()
        assert len(orders) == 1
        renderer.set_camera(camera.replace(view=(30.0, 0.0)))
        assert len(orders) == 1  # lazily: on the next draw
        renderer.draw()
        renderer.draw()
        assert len(orders) == 2
        assert not writes  # the buffers were filled once, when the renderer was made


def test_set_camera_keeps_the_picture_size():
    from stipple.errors import UsageError
    from stipple.render import MeshScene, resolve

    style, camera = resolve(None, Camera(size=(64, 48)))
    with MeshScene(__import__("stipple").load_mesh(sphere_mesh(2))).renderer(style, camera) as r:
        with pytest.raises(UsageError, match="make a new one"):
            r.set_camera(camera.replace(size=(32, 32)))
    assert r.released


def test_release_context_releases_cached_objects_and_a_new_context_draws(tmp_path):
    """In a fresh process: the shared context and its caches go, and drawing again works."""
    script = (
        "import numpy as np, stipple\n"
        "from stipple.gpu import context\n"
        "a = np.asarray(stipple.render((np.eye(3), [[0, 1, 2]]), size=(32, 32)))\n"
        "first = context.get_context()\n"
        "assert context._caches[id(first)]['programs']\n"
        "context.release_context()\n"
        "assert id(first) not in context._caches and context._context is None\n"
        "b = np.asarray(stipple.render((np.eye(3), [[0, 1, 2]]), size=(32, 32)))\n"
        "assert context.get_context() is not first and np.array_equal(a, b)\n"
        "print('ok')\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            env=_env(), timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr


# -- outputs -----------------------------------------------------------------------------------

ROOT_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _env():
    return dict(os.environ, PYTHONPATH=os.path.join(ROOT_DIR, "src"))


def _decode(path):
    import av

    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        frames = [f.to_ndarray(format="gray") for f in container.decode(stream)]
        duration = float(container.duration) / 1e6 if container.duration else None
        return frames, (stream.codec_context.width, stream.codec_context.height), duration


def _gif_colour_tables(path) -> list[int]:
    """The size of every colour table (global and per frame) in a GIF file."""
    data = path.read_bytes()
    sizes, pos = [], 13
    if data[10] & 0x80:
        sizes.append(2 << (data[10] & 7))
        pos += 3 * sizes[-1]
    while pos < len(data) and data[pos] != 0x3B:
        if data[pos] == 0x21:  # extension: label, then sub-blocks
            pos += 2
            while data[pos]:
                pos += data[pos] + 1
            pos += 1
        elif data[pos] == 0x2C:  # image: descriptor, local table, LZW sub-blocks
            packed = data[pos + 9]
            pos += 10
            if packed & 0x80:
                sizes.append(2 << (packed & 7))
                pos += 3 * sizes[-1]
            pos += 1
            while data[pos]:
                pos += data[pos] + 1
            pos += 1
        else:
            raise AssertionError(f"not a GIF block at {pos}")
    return sizes


def test_a_six_frame_turntable_as_frames_mp4_webm_and_gif(capsys, tmp_path, sphere_ply):
    common = ["--frames", "6", "--fps", "12", "--size", "160x120"]
    folder = tmp_path / "frames"
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, *common)[0] == 0
    names = frame_files(folder)
    assert names == [f"{i:04d}.png" for i in range(6)]
    pngs = [np.asarray(Image.open(folder / n)) for n in names]
    assert all(p.shape == (120, 160) for p in pngs)
    assert len({p.tobytes() for p in pngs}) == 6  # the sphere's dots turn
    sidecar = json.loads((folder / "frames.json").read_text())
    assert [r["view"][0] for r in sidecar["frames"]] == pytest.approx([0, 60, 120, 180, 240,
                                                                       300])

    for suffix in (".mp4", ".webm"):
        video = tmp_path / f"turn{suffix}"
        code, out, err = run_cli(capsys, "animate", sphere_ply, "-o", video, *common)
        assert code == 0 and out.strip() == str(video) and err == ""
        decoded, size, duration = _decode(video)
        assert len(decoded) == 6 and size == (160, 120)
        assert duration == pytest.approx(0.5, abs=0.02)
        for got, drawn in zip(decoded, pngs):  # lossy, but the same picture
            assert np.abs(got.astype(float) - drawn).mean() < 40
            assert abs(got.mean() - drawn.mean()) < 6

    gif = tmp_path / "turn.gif"
    assert run_cli(capsys, "animate", sphere_ply, "-o", gif, *common)[0] == 0
    with Image.open(gif) as image:
        assert image.n_frames == 6 and image.size == (160, 120)
        assert image.info.get("loop") == 0  # loops forever
        durations, decoded = [], []
        for index in range(6):
            image.seek(index)
            durations.append(image.info["duration"])
            decoded.append(np.asarray(image.convert("L")))
    assert sum(durations) == pytest.approx(500, abs=10)
    assert all(np.array_equal(got, drawn) for got, drawn in zip(decoded, pngs))  # lossless
    assert max(_gif_colour_tables(gif)) <= 4  # black and white: a palette of two


def test_frames_are_byte_identical_with_two_workers(capsys, tmp_path, sphere_ply):
    common = ["--frames", "5", "--size", "128x96", "--silhouettes", "--light-follows",
              "object", "--elevation-to", "30"]
    one, two = tmp_path / "one", tmp_path / "two"
    assert run_cli(capsys, "animate", sphere_ply, "-o", one, *common)[0] == 0
    code, _, err = run_cli(capsys, "animate", sphere_ply, "-o", two, *common, "--workers", "2")
    assert code == 0, err
    assert frame_files(one) == frame_files(two) and len(frame_files(one)) == 5
    for name in frame_files(one):
        assert (one / name).read_bytes() == (two / name).read_bytes(), name


def test_the_python_api_yields_the_frames_the_command_writes(capsys, tmp_path, sphere_ply):
    import stipple

    animation = stipple.animate(sphere_ply, frames=3, orbit=30, size=(96, 72), seed=4)
    assert len(animation) == 3
    images = list(animation)
    assert all(isinstance(i, stipple.StippleImage) for i in images)
    folder = tmp_path / "frames"
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "3", "--orbit",
                   "30", "--size", "96x72", "--seed", "4")[0] == 0
    for image, name in zip(images, frame_files(folder)):
        assert np.array_equal(np.asarray(image), np.asarray(Image.open(folder / name)))


def test_a_volume_animates_with_the_volume_flags(capsys, tmp_path):
    z, y, x = np.mgrid[:32, :32, :32].astype(np.float32)
    volume = tmp_path / "ball.npy"
    np.save(volume, (1000.0 * ((x - 16) ** 2 + (y - 16) ** 2 + (z - 16) ** 2 < 100)).astype(
        np.int16))
    folder = tmp_path / "frames"
    code, _, err = run_cli(capsys, "animate", volume, "-o", folder, "--frames", "2", "--size",
                           "64x48", "--range", "500:", "--spacing", "1,1,2")
    assert code == 0, err
    first = np.asarray(Image.open(folder / "0000.png"))
    assert (first < 128).any() and (first == 255).any()
    code, _, err = run_cli(capsys, "animate", volume, "-o", tmp_path / "x", "--flat")
    assert code == 2 and "applies to meshes" in err


def test_depth_maps_feed_the_coherence_command(capsys, tmp_path, sphere_ply):
    folder = tmp_path / "frames"
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "3", "--orbit",
                   "2", "--size", "200x150", "--depth")[0] == 0
    assert frame_files(folder / "depth") == frame_files(folder)
    code, out, err = run_cli(capsys, "metrics", "coherence", folder)
    assert code == 0, err
    report = json.loads(out)
    assert report["frames"] == 3 and len(report["coherence"]["pairs"]) == 2
    assert report["coherence"]["mean"] > report["coherence"]["chance_mean"] + 0.15
    assert 0 < report["flicker"] < 0.1
    code, _, err = run_cli(capsys, "metrics", "coherence", tmp_path)
    assert code == 3 and err.startswith("error: ") and "frames.json" in err


def test_a_terminal_shows_frames_per_second_and_quiet_shows_nothing(monkeypatch, capsys,
                                                                    tmp_path, sphere_ply):
    import stipple.progress as progress

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr(progress, "PROGRESS_AFTER_S", 0.0)
    args = ["animate", sphere_ply, "-o", tmp_path / "a.gif", "--frames", "4", "--size", "64x48"]
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "fps" in err and "frames" in err
    code, _, err = run_cli(capsys, *args, "--quiet")
    assert code == 0 and err == ""


# -- coherence ---------------------------------------------------------------------------------

def _turned_pair(mesh, turn: float = 1.0, **overrides):
    """Two frames ``turn`` degrees of azimuth apart: (pictures, depths, framings)."""
    from stipple.render import MeshScene, resolve

    style, camera = resolve(None, Camera(size=(320, 240)), **overrides)
    pictures, depths, framings = [], [], []
    with MeshScene(__import__("stipple").load_mesh(mesh)).renderer(style, camera) as renderer:
        for azimuth in (20.0, 20.0 + turn):
            renderer.set_camera(camera.replace(view=(azimuth, 10.0)))
            renderer.draw()
            pictures.append(np.asarray(renderer.read()))
            depths.append(renderer.read_depth())
            framings.append(renderer.framing)
    return pictures, depths, framings


# The default dots (round), and the paper's: one noise texel a dot.
DOT_STYLES = {"default": {}, "texel": PAPER}


@pytest.mark.parametrize("dots", DOT_STYLES)
def test_dots_stay_on_the_surface_and_error_diffusion_does_not(dots):
    from stipple.metrics import chance_coherence, coherence

    mesh = sphere_mesh(5)
    (a, b), (depth_a, depth_b), (framing_a, framing_b) = _turned_pair(mesh, **DOT_STYLES[dots])
    stippled = coherence(a, b, depth_a, framing_a, framing_b, depth_b=depth_b)
    stippled_chance = chance_coherence(a, b, depth_a, framing_a, framing_b, depth_b=depth_b)

    (shade_a, shade_b), _, _ = _turned_pair(mesh, tone="plain")
    dithered = [np.where(d < 1.0, floyd_steinberg(s / 255.0), 255).astype(np.uint8)
                for s, d in ((shade_a, depth_a), (shade_b, depth_b))]
    diffused = coherence(*dithered, depth_a, framing_a, framing_b, depth_b=depth_b)
    diffused_chance = chance_coherence(*dithered, depth_a, framing_a, framing_b,
                                       depth_b=depth_b)
    print(f"\n1 degree turn, coherence: {dots} dots {stippled:.3f} (chance {stippled_chance:.3f}),"
          f" Floyd-Steinberg {diffused:.3f} (chance {diffused_chance:.3f})")
    assert stippled >= 0.85
    assert diffused < stippled - 0.15
    assert abs(diffused - diffused_chance) < 0.05  # no better than a fresh pattern


def test_coherence_falls_when_the_reprojection_is_wrong():
    """The measure needs the true motion: the same pair with the second camera taken as the
    first scores near chance."""
    from stipple.metrics import chance_coherence, coherence

    (a, b), (depth_a, depth_b), (framing_a, framing_b) = _turned_pair(sphere_mesh(5))
    right = coherence(a, b, depth_a, framing_a, framing_b, depth_b=depth_b)
    wrong = coherence(a, b, depth_a, framing_a, framing_a, depth_b=depth_b)
    chance = chance_coherence(a, b, depth_a, framing_a, framing_a, depth_b=depth_b)
    assert right >= 0.85 and abs(wrong - chance) < 0.05


# Flicker under a 0.2 degree turn, at most this share of TV static's. The paper's texel dots
# change only where the rasterisation of a moving cell does; round dots move as discs and a few
# per cent of them come or go (the thinning decides near-ties anew as the tiles, fixed to the
# screen, pass under them): about 0.65 of static's, measured on llvmpipe.
TURN_FLICKER = {"default": 0.75, "texel": 0.5}


@pytest.mark.parametrize("dots", DOT_STYLES)
def test_flicker_is_zero_for_a_still_and_low_for_dots_fixed_to_a_slow_turn(dots):
    """Dots that stay on the surface change the blurred picture far less under a small turn
    than a pattern drawn afresh each frame (TV static of the same shade), which changes it
    everywhere."""
    from stipple.metrics import flicker

    (a, b), _, _ = _turned_pair(sphere_mesh(5), turn=0.2, **DOT_STYLES[dots])
    assert flicker([a, a, a]) == 0.0
    (shade_a, shade_b), _, _ = _turned_pair(sphere_mesh(5), turn=0.2, tone="plain")
    rng = np.random.default_rng(1)
    static = [np.where(rng.random(s.shape) * 255 < s, 255, 0).astype(np.uint8)
              for s in (shade_a, shade_b)]
    print(f"\n0.2 degree turn, flicker: {dots} dots {flicker([a, b]):.4f}, static "
          f"{flicker(static):.4f}")
    assert flicker([a, b]) < TURN_FLICKER[dots] * flicker(static)


# -- safe output and bad input -----------------------------------------------------------------

def _interrupt_after_two_frames(tmp_path, sphere_ply, output, *extra):
    """Run ``stipple animate`` in its own process group, send it SIGINT (as Ctrl-C would) once
    two frames are done, and return (exit code, stderr)."""
    log = tmp_path / "progress.log"
    command = [sys.executable, "-c",
               "import sys, stipple.animation.frames as f\n"
               "from stipple.cli import main\n"
               "original = f.draw_view\n"
               "def logged(*args):\n"
               "    frame = original(*args)\n"
               f"    open({str(log)!r}, 'a').write('frame\\n')\n"
               "    return frame\n"
               "f.draw_view = logged\n"
               "sys.exit(main(sys.argv[1:]))\n",
               "animate", str(sphere_ply), "-o", str(output), "--frames", "400", "--size",
               "320x240", *extra]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, env=_env(),
                               start_new_session=True)
    def frames_done() -> int:  # drawn here, or written by workers into the temporary folder
        drawn = log.read_text().count("frame") if log.exists() else 0
        written = sum(len([n for n in os.listdir(part) if n.endswith(".png")])
                      for part in output.parent.glob(f".{output.name}.*.part") if part.is_dir())
        return max(drawn, written)

    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if frames_done() >= 2:
            break
        time.sleep(0.05)
    else:
        process.kill()
        pytest.fail("no frames were drawn")
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    return process.returncode, err


@pytest.mark.parametrize("output, extra", [("turn.mp4", ()), ("frames", ()),
                                           ("frames", ("--workers", "2"))],
                         ids=["mp4", "frames", "frames-two-workers"])
def test_an_interrupted_run_leaves_nothing(tmp_path, sphere_ply, output, extra):
    work = tmp_path / "work"
    work.mkdir()
    code, err = _interrupt_after_two_frames(tmp_path, sphere_ply, work / output, *extra)
    assert code == 130 and err.strip() == "error: interrupted", err
    assert os.listdir(work) == []


def test_an_interrupted_run_leaves_earlier_frames_untouched(capsys, tmp_path, sphere_ply):
    work = tmp_path / "work"
    work.mkdir()
    folder = work / "frames"
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "2", "--size",
                   "64x48")[0] == 0
    before = {name: (folder / name).read_bytes() for name in os.listdir(folder)}
    code, _ = _interrupt_after_two_frames(tmp_path, sphere_ply, folder)
    assert code == 130
    assert os.listdir(work) == ["frames"]
    assert {name: (folder / name).read_bytes() for name in os.listdir(folder)} == before


def test_a_new_run_replaces_earlier_frames_but_never_other_files(capsys, tmp_path, sphere_ply):
    folder = tmp_path / "frames"
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "3", "--size",
                   "64x48")[0] == 0
    assert run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "2", "--size",
                   "64x48")[0] == 0
    assert frame_files(folder) == ["0000.png", "0001.png"]
    assert sorted(os.listdir(tmp_path)) == ["frames"]
    (folder / "notes.txt").write_text("mine")
    code, _, err = run_cli(capsys, "animate", sphere_ply, "-o", folder, "--frames", "2")
    assert code == 5 and "holds other files" in err
    assert (folder / "notes.txt").read_text() == "mine"


def test_a_trailing_slash_makes_a_frame_folder_of_a_dotted_name(capsys, tmp_path, sphere_ply):
    code, out, err = run_cli(capsys, "animate", sphere_ply, "-o", f"{tmp_path}/take.2/",
                             "--frames", "2", "--size", "64x48")
    assert code == 0, err
    assert frame_files(tmp_path / "take.2") == ["0000.png", "0001.png"]
    code, _, err = run_cli(capsys, "animate", sphere_ply, "-o", f"{tmp_path}/take.3",
                           "--frames", "2", "--size", "64x48")
    assert code == 2 and "unknown animation format '.3'" in err


def _unwritable_folder(tmp_path):
    if os.geteuid() == 0:  # permissions do not stop root; a pseudo file system does
        return "/proc"
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


def test_bad_input_is_one_line_and_writes_nothing(capsys, tmp_path, sphere_ply):
    out = tmp_path / "out"
    out.mkdir()
    malformed = tmp_path / "bad.toml"
    malformed.write_text("[[keyframes]]\ntime = [unclosed\n")
    no_time = tmp_path / "no-time.toml"
    no_time.write_text("[[keyframes]]\ntime = 0\nview = [0, 0]\n[[keyframes]]\nview = [9, 0]\n")
    backwards = tmp_path / "backwards.json"
    backwards.write_text('[{"time": 1, "view": [0, 0]}, {"time": 0.5, "view": [1, 0]}]')
    unwritable = _unwritable_folder(tmp_path)
    mesh = ["animate", sphere_ply]
    cases = [
        ("no frames", mesh + ["-o", out / "a.mp4", "--frames", "0"], 2),
        ("no fps", mesh + ["-o", out / "a.mp4", "--fps", "0"], 2),
        ("unknown extension", mesh + ["-o", out / "a.avi"], 2),
        ("a still's extension", mesh + ["-o", out / "a.png"], 2),
        ("malformed path file", mesh + ["-o", out / "a.mp4", "--path", malformed], 2),
        ("keyframe without time", mesh + ["-o", out / "a.mp4", "--path", no_time], 2),
        ("times going back", mesh + ["-o", out / "a.mp4", "--path", backwards], 2),
        ("missing path file", mesh + ["-o", out / "a.mp4", "--path", tmp_path / "none.toml"], 2),
        ("path and orbit", mesh + ["-o", out / "a.mp4", "--path", no_time, "--orbit", "90"], 2),
        ("odd size for mp4", mesh + ["-o", out / "a.mp4", "--size", "161x120"], 2),
        ("transparent gif", mesh + ["-o", out / "a.gif", "--transparent"], 2),
        ("depth for a video", mesh + ["-o", out / "a.mp4", "--depth"], 2),
        ("bad workers", mesh + ["-o", out / "a.mp4", "--workers", "0"], 2),
        ("bad light-follows", mesh + ["-o", out / "a.mp4", "--light-follows", "sun"], 2),
        ("volume flag on a mesh", mesh + ["-o", out / "a.mp4", "--range", "300:"], 2),
        ("missing input", ["animate", tmp_path / "none.ply", "-o", out / "a.mp4"], 3),
        ("missing folder", mesh + ["-o", tmp_path / "no" / "a.mp4"], 5),
        ("unwritable folder", mesh + ["-o", f"{unwritable}/a.mp4"], 5),
        ("unwritable folder, frames", mesh + ["-o", f"{unwritable}/frames"], 5),
    ]
    for name, args, expected in cases:
        before = set(os.listdir(tmp_path)), set(os.listdir(out))
        code, stdout, err = run_cli(capsys, *args)
        assert code == expected, f"{name}: exit {code}, stderr {err!r}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), f"{name}: {err!r}"
        assert (set(os.listdir(tmp_path)), set(os.listdir(out))) == before, name
