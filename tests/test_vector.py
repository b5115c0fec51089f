"""Vector output (SVG, PDF): the visible dots as circles, the lines as paths, in vpype's layers.

The drawings are measured against the raster picture of the same render: the SVG rasterised by
CairoSVG has the PNG's low-passed tone, its circles are the PNG's dots, its paths lie on the
PNG's line pixels, and nothing is drawn where the PNG shows bare paper.
"""

from __future__ import annotations

import io
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

import stipple
from stipple.io.mesh import bunny
from stipple.vector import VectorDrawing

from conftest import OUTPUT, assert_compiles_for_desktop_and_webgl2, blurred_difference, run_cli

SIZE = (480, 360)
SVG = "{http://www.w3.org/2000/svg}"
INKSCAPE = "{http://www.inkscape.org/namespaces/inkscape}"


def draw(style: str = "stipple", **overrides) -> VectorDrawing:
    overrides.setdefault("size", SIZE)
    return stipple.render(bunny(), style, vector=True, progress=False, **overrides)


def rasterise(svg: str, size: tuple[int, int]) -> np.ndarray:
    """The SVG drawn by CairoSVG on white at ``size`` pixels: brightness 0..1."""
    import cairosvg
    from PIL import Image

    png = cairosvg.svg2png(bytestring=svg.encode(), output_width=size[0],
                           output_height=size[1], background_color="white")
    return np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=np.float64) / 255.0


def grey(image) -> np.ndarray:
    pixels = np.asarray(image)
    return (pixels[..., 0] if pixels.ndim == 3 else pixels).astype(np.float64) / 255.0


def object_mask(drawing: VectorDrawing) -> np.ndarray:
    """Where the scene drew: the coverage of a transparent render."""
    pixels = np.asarray(drawing.image)
    assert pixels.ndim == 3, "render with transparent=True"
    return pixels[..., 1] > 0


def parse(svg: str):
    import svgelements

    return list(svgelements.SVG.parse(io.StringIO(svg)).elements())


def circles_of(svg: str) -> np.ndarray:
    """(cx, cy, r) of every <circle>, from the file."""
    root = ET.fromstring(svg)
    return np.array([[float(c.get(k)) for k in ("cx", "cy", "r")]
                     for c in root.iter(f"{SVG}circle")]).reshape(-1, 3)


def disc_pixels(centres: np.ndarray, radius: float, shape) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of points spread over each disc (a 9x9 grid), clipped to the page,
    and which disc each belongs to."""
    offsets = np.linspace(-radius, radius, 9) * 0.95
    dx, dy = np.meshgrid(offsets, offsets)
    inside = dx ** 2 + dy ** 2 <= radius ** 2
    points = centres[:, None, :] + np.stack([dx[inside], dy[inside]], axis=1)[None]
    owner = np.repeat(np.arange(len(centres)), inside.sum())
    cols = np.clip(points[..., 0].ravel().astype(int), 0, shape[1] - 1)
    rows = np.clip(points[..., 1].ravel().astype(int), 0, shape[0] - 1)
    return rows, cols, owner


@pytest.fixture(scope="module")
def dots_only() -> VectorDrawing:
    """The default style, no lines, with the coverage of the object in the raster's alpha."""
    return draw(transparent=True)


@pytest.fixture(scope="module")
def with_lines() -> VectorDrawing:
    return draw(silhouettes=True)


# -- the file ---------------------------------------------------------------------------------

def test_the_svg_parses_with_a_circle_of_the_dot_size_per_dot(with_lines):
    import svgelements

    svg = with_lines.svg()
    elements = parse(svg)
    circles = [e for e in elements if isinstance(e, svgelements.Circle)]
    assert len(circles) == with_lines.circle_count > 1000
    assert {round(float(c.rx), 3) for c in circles} == {1.5}  # --dot-size 3
    centres = np.array([[float(c.cx), float(c.cy)] for c in circles])
    assert (centres >= 0).all() and (centres[:, 0] <= SIZE[0]).all() \
        and (centres[:, 1] <= SIZE[1]).all()
    paths = [e for e in elements if isinstance(e, svgelements.Path)]
    assert len(paths) == len(with_lines.lines) > 0
    root = ET.fromstring(svg)
    layers = {g.get(f"{INKSCAPE}label"): g for g in root.iter(f"{SVG}g")
              if g.get(f"{INKSCAPE}groupmode") == "layer"}
    assert set(layers) == {"dots", "lines"}
    assert layers["dots"].get("id") == "layer1" and layers["lines"].get("id") == "layer2"
    assert layers["lines"].get("stroke-width") == "1.5"


def test_page_in_millimetres_with_a_dpi_and_in_pixels_without(dots_only):
    root = ET.fromstring(dots_only.svg())
    assert (root.get("width"), root.get("height")) == ("480px", "360px")
    assert root.get("viewBox") == "0 0 480 360"
    printed = ET.fromstring(dots_only.replace(dpi=300.0).svg())
    assert printed.get("width") == f"{480 / 300 * 25.4:.3f}mm"
    assert printed.get("height") == f"{360 / 300 * 25.4:.3f}mm"
    assert printed.get("viewBox") == "0 0 480 360"  # same coordinates, scaled to the page


def test_the_same_render_writes_identical_bytes(tmp_path):
    first, second = (draw(seed=5, size=(200, 150)) for _ in range(2))
    assert first.svg() == second.svg()
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    first.save(a), second.save(b)
    assert a.read_bytes() == b.read_bytes()


def test_pdf_has_the_svgs_page_size(tmp_path):
    drawing = draw(size=(200, 150), dpi=150.0)
    path = drawing.save(tmp_path / "drawing.pdf")
    data = path.read_bytes()
    assert data.startswith(b"%PDF-")
    box = [float(v) for v in re.search(rb"/MediaBox \[([^\]]+)\]", data).group(1).split()]
    assert box[2] == pytest.approx(200 / 150 * 72, abs=0.1)
    assert box[3] == pytest.approx(150 / 150 * 72, abs=0.1)
    assert len(data) > 20 * drawing.circle_count  # every dot is in it


# -- the dots are the raster's -----------------------------------------------------------------

def test_as_many_circles_as_the_raster_has_dots():
    """Counted from the picture alone: on a light drawing of larger dots each ink component is
    a dot, or a few dots that touch, counted by their area."""
    drawing = draw(size=(640, 480), dot_size=6.0, ambient=0.5, diffuse=0.5)
    ink = grey(drawing.image) < 0.5
    labels, count = ndimage.label(ink, structure=np.ones((3, 3)))
    areas = ndimage.sum(ink, labels, range(1, count + 1))
    raster_dots = np.maximum(np.round(areas / (np.pi * 3.0 ** 2)), 1).sum()
    assert raster_dots > 500
    assert drawing.circle_count == pytest.approx(raster_dots, rel=0.03)


def test_every_circle_is_a_dot_of_the_raster_and_every_dot_a_circle(dots_only):
    ink = grey(dots_only.image) < 0.5
    centres = dots_only.black.centres
    whole = ~dots_only.black.clipped
    rows, cols = centres[whole, 1].astype(int), centres[whole, 0].astype(int)
    assert ink[rows, cols].all()  # no circle where the raster has no dot
    near = np.zeros_like(ink)
    near[centres[:, 1].astype(int), centres[:, 0].astype(int)] = True
    reach = ndimage.distance_transform_edt(~near)
    # every ink pixel lies on a circle (the few cut dots the drawing leaves out excepted)
    assert (reach[ink] <= 1.5 + 1.0).mean() > 0.995


def test_no_circle_lies_where_the_raster_shows_bare_paper(dots_only):
    """Dots the outline cuts are clipped to it (or left out when most of the disc is hidden):
    the SVG puts no ink off the object, and no circle's disc lies mostly off it."""
    on_object = object_mask(dots_only)
    svg_ink = 1.0 - rasterise(dots_only.svg(), SIZE)
    off = ~ndimage.binary_dilation(on_object, iterations=1)
    assert svg_ink[off].sum() < 0.5  # not half a pixel's worth of ink in all
    clipped = dots_only.black.clipped
    assert clipped.any() and not clipped.all()
    rows, cols, owner = disc_pixels(dots_only.black.centres, 1.5, on_object.shape)
    # a whole dot is one the raster draws on every pixel whose centre it covers: its disc
    # may reach a sliver into the paper pixel beside
    share = np.bincount(owner, weights=~off[rows, cols]) / np.bincount(owner)
    assert (share[~clipped] == 1.0).all()
    share = np.bincount(owner, weights=on_object[rows, cols]) / np.bincount(owner)
    assert (share[clipped] >= 0.4).all() and (share[~clipped] >= 0.8).all()
    # the unclipped version of the same drawing would put ink there: the test sees it
    unclipped = dots_only.replace(black=dots_only.black.replace(
        clipped=np.zeros_like(clipped)))
    assert (1.0 - rasterise(unclipped.svg(), SIZE))[off].sum() > 5.0


@pytest.mark.parametrize("style,overrides,plot_dot", [
    ("stipple", {"silhouettes": True}, "circle"),
    ("stipple", {}, "point"),
    ("three-tone", {}, "circle"),            # grey and black dots, grey paper
    ("charcoal", {}, "circle"),              # analytic discs, solid ink in the shadow
    ("stipple", {"aa": "ssaa:2"}, "circle"),
])
def test_the_rasterised_svg_has_the_pngs_tone(style, overrides, plot_dot):
    drawing = draw(style, **overrides)
    svg = rasterise(drawing.svg(plot_dot=plot_dot), SIZE)
    png = grey(drawing.image)
    difference = blurred_difference(svg * 255, png * 255, sigma=2.0)
    if difference > 0.03:
        from PIL import Image
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray((svg * 255).astype(np.uint8)).save(OUTPUT / f"vector-{style}.png")
    assert difference <= 0.03
    if style == "three-tone":
        assert len(drawing.grey) > 100 and len(drawing.black) > 100 and drawing.fills[0.5]
    if style == "charcoal":
        assert drawing.fills[0.0]
    # dots of a wrong size would show: the measure tells them apart
    wrong = rasterise(drawing.replace(dot_diameter=drawing.dot_diameter * 0.75).svg(
        plot_dot=plot_dot), SIZE)
    assert blurred_difference(wrong * 255, png * 255, sigma=2.0) > 0.03


def test_a_close_up_has_the_pngs_dots_up_to_the_page_edges():
    """The bunny filling the page: the dots the picture shows along the edges, those centred
    just beyond the page among them, are circles too; no circle lies wholly off the page."""
    drawing = draw(zoom=3.0, dot_size=6.0)
    svg, png = rasterise(drawing.svg(), SIZE), grey(drawing.image)
    strips = np.zeros(png.shape, dtype=bool)
    strips[:12] = strips[-12:] = strips[:, :12] = strips[:, -12:] = True
    from scipy import ndimage
    blurred = [ndimage.gaussian_filter(picture, 2.0) for picture in (svg, png)]
    assert np.abs(blurred[0] - blurred[1])[strips].mean() <= 0.03
    centres, radius = drawing.black.centres, drawing.dot_diameter / 2
    assert (centres > -radius).all() and (centres < np.array(SIZE) + radius).all()
    beyond = (centres < 0).any(axis=1) | (centres >= np.array(SIZE)).any(axis=1)
    assert beyond.sum() > 10


# -- lines ------------------------------------------------------------------------------------

def test_line_paths_lie_on_the_rasters_line_pixels():
    """Paths sampled every 0.25 px against the line pixels of the PNG (a drawing with no dots:
    full light); and the other way round, the PNG's lines are covered by paths."""
    import svgelements

    drawing = draw(silhouettes=True, ambient=1.0, diffuse=0.0, line_width=2.0)
    lines = grey(drawing.image) < 0.5
    assert lines.sum() > 1000
    off_line = ndimage.distance_transform_edt(~lines)
    samples = []
    for element in parse(drawing.svg()):
        if isinstance(element, svgelements.Path):
            length = element.length()
            assert length >= 4.0  # specks shorter than twice the width are dropped
            steps = np.linspace(0.0, 1.0, max(int(length / 0.25), 2))
            samples += [(p.x, p.y) for p in (element.point(t) for t in steps)]
    points = np.array(samples)
    rows = np.clip(points[:, 1].astype(int), 0, SIZE[1] - 1)
    cols = np.clip(points[:, 0].astype(int), 0, SIZE[0] - 1)
    assert (off_line[rows, cols] <= drawing.line_width).mean() >= 0.9
    traced = np.zeros_like(lines)
    traced[rows, cols] = True
    assert (ndimage.distance_transform_edt(~traced)[lines] <= drawing.line_width).mean() >= 0.9
    # simplified: far fewer points than the pixels they were traced from
    assert sum(len(line) for line in drawing.lines) < 0.3 * lines.sum()


# -- vpype --------------------------------------------------------------------------------------

def vpype_command() -> str:
    return str(Path(sys.executable).with_name("vpype"))


def test_vpype_stat_reports_the_layers(tmp_path):
    drawing = draw("three-tone", silhouettes=True)
    path = drawing.save(tmp_path / "drawing.svg")
    result = subprocess.run([vpype_command(), "read", str(path), "stat"], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    blocks = re.split(r"^Layer (\d+)$", result.stdout, flags=re.MULTILINE)
    layers = dict(zip(blocks[1::2], blocks[2::2]))
    names = {n: re.search(r"vp_name: '(\w+)'", text).group(1) for n, text in layers.items()}
    paths = {n: int(re.search(r"Path count: (\d+)", text).group(1))
             for n, text in layers.items()}
    assert names == {"1": "dots", "2": "lines", "3": "grey", "4": "fills"}
    assert paths["1"] == len(drawing.black) and paths["3"] == len(drawing.grey)


def pen_up(path: Path) -> tuple[float, np.ndarray]:
    """vpype's pen-up travel over every layer, and the dots' centres as vpype reads them."""
    import vpype

    document = vpype.read_multilayer_svg(str(path), quantization=0.1)
    travel = sum(layer.pen_up_length()[0] for layer in document.layers.values())
    centres = np.array([[line[:-1].mean().real, line[:-1].mean().imag]
                        for line in document.layers[1].lines])
    return travel, centres


from stipple.bench_vector import spanning_tree_length  # noqa: E402  (the bench's bound)


def test_plot_order_cuts_the_pen_up_travel_on_the_bunny(tmp_path):
    """Against the renderer's tile order (already row by row), vpype's linesort cuts the
    travel, and comes close to the dots' minimum spanning tree, which no order can beat."""
    drawing = draw(size=(640, 480), silhouettes=True)
    file_order = drawing.save(tmp_path / "file.svg")
    plot_order = drawing.save(tmp_path / "plot.svg", plot_order=True)
    (before, dots_before), (after, dots_after) = pen_up(file_order), pen_up(plot_order)
    assert np.array_equal(np.unique(dots_before.round(2), axis=0),
                          np.unique(dots_after.round(2), axis=0))  # the same dots, reordered
    bound = spanning_tree_length(dots_after)
    print(f"pen-up travel: tile order {before:.0f}, plot order {after:.0f} "
          f"({before / after:.2f}x shorter); the dots' spanning tree {bound:.0f} "
          f"({before / bound:.2f}x below tile order, the most any order could cut)")
    assert before / after >= 2.4
    assert after <= 1.4 * bound


def test_plot_two_opt_shortens_the_plot_order_further(tmp_path):
    """vpype's two-opt passes over the plot order: the same dots, a shorter route, closer to
    the spanning tree bound."""
    drawing = draw(size=(640, 480), silhouettes=True)
    (before, _), (greedy, dots_greedy), (two_opt, dots_two_opt) = (
        pen_up(drawing.save(tmp_path / f"{name}.svg", **flags)) for name, flags in (
            ("file", {}), ("plot", {"plot_order": True}), ("two-opt", {"plot_two_opt": True})))
    assert np.array_equal(np.unique(dots_greedy.round(2), axis=0),
                          np.unique(dots_two_opt.round(2), axis=0))
    bound = spanning_tree_length(dots_two_opt)
    print(f"pen-up travel: tile order {before:.0f}, plot order {greedy:.0f} "
          f"({before / greedy:.2f}x), with two-opt {two_opt:.0f} ({before / two_opt:.2f}x); "
          f"spanning tree {bound:.0f}")
    assert two_opt <= 0.9 * greedy
    assert before / two_opt >= 2.8 and two_opt <= 1.2 * bound


def test_plot_dot_point_is_a_short_round_capped_stroke(dots_only):
    root = ET.fromstring(dots_only.svg(plot_dot="point"))
    (layer,) = [g for g in root.iter(f"{SVG}g") if g.get(f"{INKSCAPE}label") == "dots"]
    assert layer.get("stroke-linecap") == "round" and layer.get("stroke-width") == "3"
    strokes = list(layer.iter(f"{SVG}path"))
    assert len(strokes) == dots_only.circle_count and not list(root.iter(f"{SVG}circle"))
    assert all(re.fullmatch(r"M[\d.]+ [\d.]+h0\.15", s.get("d")) for s in strokes)


# -- the API and the command line --------------------------------------------------------------

def test_the_drawings_picture_is_the_plain_renders(dots_only):
    plain = stipple.render(bunny(), "stipple", size=SIZE, transparent=True, progress=False)
    assert np.array_equal(np.asarray(plain), np.asarray(dots_only.image))


def test_a_picture_cannot_be_saved_as_svg(tmp_path):
    image = stipple.render(bunny(), size=(64, 48), progress=False)
    with pytest.raises(stipple.UsageError, match="vector=True"):
        image.save(tmp_path / "x.svg")
    assert not list(tmp_path.iterdir())


def test_render_and_volume_write_svg_and_pdf(capsys, tmp_path, box_obj):
    svg, pdf = tmp_path / "box.svg", tmp_path / "ct.pdf"
    code, out, err = run_cli(capsys, "render", box_obj, "-o", svg, "--size", "200x150",
                             "--silhouettes", "--plot-order", "--plot-dot", "point",
                             "--dpi", "200", "--view", "30,20")
    assert code == 0 and out.strip() == str(svg), err
    root = ET.fromstring(svg.read_text())
    assert root.get("width") == f"{200 / 200 * 25.4:.3f}mm"
    assert len(list(root.iter(f"{SVG}path"))) > 50
    volume = tmp_path / "ball.npy"
    z, y, x = np.mgrid[:24, :24, :24]
    np.save(volume, (np.hypot(np.hypot(x - 12, y - 12), z - 12) < 9).astype(np.float32))
    code, out, err = run_cli(capsys, "volume", volume, "-o", pdf, "--size", "160x120",
                             "--range", "0.5:")
    assert code == 0, err
    assert pdf.read_bytes().startswith(b"%PDF-")


@pytest.mark.parametrize("args,code,words", [
    (["--dots", "texel"], 2, "texel"),
    (["--tone", "plain"], 2, "plain"),
    (["--plot-dot", "square"], 2, "--plot-dot"),
])
def test_drawings_that_cannot_be_vectors_are_refused(capsys, tmp_path, box_obj, args, code,
                                                     words):
    out = tmp_path / "box.svg"
    got, stdout, err = run_cli(capsys, "render", box_obj, "-o", out, "--size", "64x48", *args)
    assert got == code and err.startswith("error: ") and words in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not list(tmp_path.glob("box.svg*")) and not list(tmp_path.glob(".box.svg*"))


def test_plot_flags_with_a_picture_are_a_usage_error(capsys, tmp_path, box_obj):
    code, _, err = run_cli(capsys, "render", box_obj, "-o", tmp_path / "x.png", "--plot-order")
    assert code == 2 and "--plot-order" in err and ".svg" in err
    assert not (tmp_path / "x.png").exists()


def test_an_unwritable_output_is_exit_5_and_leaves_no_file(capsys, tmp_path, box_obj,
                                                          monkeypatch):
    code, _, err = run_cli(capsys, "render", box_obj, "-o", tmp_path / "no" / "x.svg")
    assert code == 5 and "does not exist" in err
    (tmp_path / "folder.pdf").mkdir()
    code, _, err = run_cli(capsys, "render", box_obj, "-o", tmp_path / "folder.pdf")
    assert code == 5 and "folder" in err
    # the disk filling up while the file is written: the old file stays, no part is left
    existing = tmp_path / "kept.svg"
    existing.write_text("old")

    def full(_fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("stipple.image.os.fsync", full)
    code, _, err = run_cli(capsys, "render", box_obj, "-o", existing, "--size", "64x48")
    assert code == 5 and "No space left" in err
    assert existing.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.obj", "folder.pdf", "kept.svg"]


def test_the_id_variant_of_the_fill_compiles_for_desktop_and_webgl2(tmp_path):
    from stipple.passes.shading import TONE_DEFINES, style_defines

    tone = style_defines(stipple.Style())
    defines = {"DOT_TILE": 4, "DOT_IDS": True, "FULLSCREEN_FAR": True, "AA_ANALYTIC": True,
               "TONE_THREE": True, **{name: tone[name] for name in TONE_DEFINES}}
    assert_compiles_for_desktop_and_webgl2("dots/fill.glsl", tmp_path, defines)


def test_every_registered_writer_resolves_and_saving_dispatches_on_it(monkeypatch, tmp_path,
                                                                      dots_only):
    from stipple.io import writers

    for writer in writers.WRITERS:
        assert callable(writer.load()), writer
    every = [e for w in writers.WRITERS for e in w.extensions]
    assert len(every) == len(set(every))
    # a new format is one registry entry (and its module): nothing else changes
    import stipple.io.svg

    monkeypatch.setattr(stipple.io.svg, "count_bytes",
                        lambda drawing, options: str(drawing.circle_count).encode(),
                        raising=False)
    monkeypatch.setattr(writers, "WRITERS", writers.WRITERS + (
        writers.Writer("count", (".count",), "svg:count_bytes"),))
    path = dots_only.save(tmp_path / "dots.count")
    assert path.read_text() == str(dots_only.circle_count)
