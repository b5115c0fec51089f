"""Anti-aliased stipples (paper section 3.2 and beyond) measured on the pictures: every mode
turns black-and-white dots into grey-edged ones and keeps the mean tone of the flat-quad test,
dot sizes stay in output pixels, requests beyond the driver are refused in one line, and the
bunny matches its golden image in every mode. These modes anti-alias the paper's texel dots, so
the tests draw those (conftest.PAPER)."""

from __future__ import annotations

import numpy as np
import pytest

import stipple
from conftest import (PAPER, PAPER_FLAGS, assert_compiles_for_desktop_and_webgl2, interior,
                      quad_mesh, render_rgba, sphere_mesh, tile_period)
from helpers_aa import bunny_render, check_golden, golden_mismatch, grey_fraction
from stipple.errors import GPUError, UsageError
from stipple.style import Style

QUAD_VIEW = dict(size=(320, 320), light=(0, 0, 1), projection="ortho")


def sample_shading() -> bool:
    from stipple.gpu.context import capabilities, per_sample_shading_available
    return per_sample_shading_available() and capabilities().max_samples >= 4


MSAA = pytest.param("msaa:4", marks=pytest.mark.skipif(
    not sample_shading(), reason="the driver cannot shade per sample (tested below)"))
AA_MODES = ["ssaa:2", "ssaa:3", "ssaa:4", MSAA, "tangent:4", "tangent:8", "tangent:16",
            "analytic"]


def quad_tone(shade: float, **overrides):
    """The flat quad at constant shade, drawn with the paper's texel dots."""
    paper, mask = render_rgba(quad_mesh(), ambient=shade, diffuse=0.0, **QUAD_VIEW,
                              **dict(PAPER, **overrides))
    return paper[interior(mask, 4)]


@pytest.mark.parametrize("aa", AA_MODES)
@pytest.mark.parametrize("shade", [0.3, 0.7])
def test_aa_gives_grey_levels_and_keeps_the_mean_tone(aa, shade):
    reference = quad_tone(shade)
    values = quad_tone(shade, aa=aa)
    assert len(np.unique(reference)) == 2
    assert len(np.unique(values)) > 2
    assert values.mean() == pytest.approx(reference.mean(), abs=0.02)
    assert values.mean() == pytest.approx(shade, abs=0.02)
    # grey-edged dots, not a grey wash: ink and paper both remain where tone needs them
    assert ((values > 0) & (values < 1)).mean() > 0.15


@pytest.mark.parametrize("aa", ["analytic", "tangent:8", "ssaa:2"])
@pytest.mark.parametrize("shade", [0.3, 0.7])
def test_aa_with_linear_noise_filtering_keeps_the_mean_tone(aa, shade):
    reference = quad_tone(shade, noise_filter="linear")
    values = quad_tone(shade, aa=aa, noise_filter="linear")
    assert len(np.unique(values)) > 2
    assert values.mean() == pytest.approx(reference.mean(), abs=0.02)


@pytest.mark.parametrize("aa", ["analytic", "tangent:8", "ssaa:2"])
@pytest.mark.parametrize("shade", [0.25, 0.75])
def test_aa_of_three_tone_keeps_the_mean_tone(aa, shade):
    values = quad_tone(shade, style="three-tone", silhouettes=False, aa=aa)
    assert len(np.unique(values)) > 3
    assert values.mean() == pytest.approx(shade, abs=0.02)


@pytest.mark.parametrize("normal", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (-1, 2, 0.5)])
def test_tangent_frame_for_every_orientation(normal):
    """Whatever the normal, one of the two helper vectors makes a frame: a square facing the
    light along ``normal`` gets grey levels and the mean tone."""
    n = np.asarray(normal, dtype=float)
    n /= np.linalg.norm(n)
    u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    vertices = np.array([-u - v, u - v, u + v, -u + v])
    mesh = (vertices, np.array([[0, 1, 2], [0, 2, 3]]))
    # light and camera along the normal: seen square-on with a shade of exactly 0.5
    azimuth = np.degrees(np.arctan2(n[0], n[2]))
    elevation = np.degrees(np.arcsin(np.clip(n[1], -1, 1)))
    kwargs = dict(size=(256, 256), projection="ortho", view=(azimuth, elevation),
                  light=(0, 0, 1), ambient=0.5, diffuse=0.0)
    paper, mask = render_rgba(mesh, aa="tangent:8", **kwargs, **PAPER)
    values = paper[interior(mask, 4)]
    assert mask.sum() > 10_000
    assert np.isfinite(values).all() and len(np.unique(values)) > 2
    assert values.mean() == pytest.approx(0.5, abs=0.02)


def test_tangent_radius_widens_the_blur():
    narrow = quad_tone(0.5, aa="tangent:16", aa_radius=0.1)
    wide = quad_tone(0.5, aa="tangent:16", aa_radius=1.5)
    grey = lambda v: ((v > 0) & (v < 1)).mean()  # noqa: E731
    assert grey(narrow) < grey(wide)
    assert wide.std() < narrow.std()  # a wider disc averages more texels: a smoother grey
    assert wide.mean() == pytest.approx(0.5, abs=0.02)


@pytest.mark.parametrize("aa", ["ssaa:2", "ssaa:3"])
def test_dot_size_stays_in_output_pixels_under_supersampling(aa):
    """The noise tile repeats every N * dot_size output pixels with or without ssaa."""
    n, dot = 16, 2.0
    paper, mask = render_rgba(quad_mesh(), ambient=0.5, diffuse=0.0, noise_res=n,
                              aa=aa, **QUAD_VIEW, **dict(PAPER, dot_size=dot))
    period_x, period_y, _ = tile_period(paper, mask, n * dot)
    assert abs(period_x - n * dot) <= 1 and abs(period_y - n * dot) <= 1


def test_aa_keeps_the_tone_of_a_lit_sphere():
    kwargs = dict(size=(320, 320), projection="ortho")
    plain, mask = render_rgba(sphere_mesh(), tone="plain", **kwargs)
    region = interior(mask, 3)
    for aa in ("ssaa:2", "tangent:8", "analytic"):
        paper, _ = render_rgba(sphere_mesh(), aa=aa, **kwargs, **PAPER)
        assert paper[region].mean() == pytest.approx(plain[region].mean(), abs=0.02), aa


def test_transparent_edges_under_supersampling_keep_the_object_tone():
    paper, _ = render_rgba(sphere_mesh(), size=(256, 256), ambient=1.0, diffuse=0.0,
                           aa="ssaa:4")
    pixels = np.asarray(stipple.render(sphere_mesh(), size=(256, 256), ambient=1.0,
                                       diffuse=0.0, aa="ssaa:4", transparent=True))
    edge = (pixels[..., 1] > 0) & (pixels[..., 1] < 255)
    assert edge.sum() > 100                     # anti-aliased coverage at the rim...
    assert (pixels[..., 0][edge] >= 254).all()  # ...of a white object stays white


@pytest.mark.parametrize("aa", ["ssaa:2", MSAA])
def test_screen_space_aa_smooths_the_outline(aa):
    dots = PAPER if aa.startswith("msaa") else {}  # msaa anti-aliases texel dots only
    _, hard = render_rgba(sphere_mesh(), size=(256, 256), **dots)
    pixels = np.asarray(stipple.render(sphere_mesh(), size=(256, 256), aa=aa,
                                       transparent=True, **dots))
    assert set(np.unique(hard.astype(int))) == {0, 1}
    assert len(np.unique(pixels[..., 1])) > 2


def test_parse_aa():
    assert Style(aa="ssaa").aa == "ssaa:2"
    assert Style(aa=" Tangent:16 ").aa == "tangent:16"
    assert Style(aa="msaa").aa == "msaa:4"
    for bad in ("ssaa:5", "ssaa:x", "tangent:3", "analytic:2", "fxaa", "", 4):
        with pytest.raises(UsageError, match="--aa"):
            Style(aa=bad)


def test_ssaa_beyond_the_driver_is_refused_in_one_line():
    from stipple.gpu.context import capabilities
    limit = min(capabilities().max_texture_size, capabilities().max_renderbuffer_size)
    width = limit // 4 + 8
    with pytest.raises(UsageError, match=r"--aa ssaa:4 .* beyond the driver's maximum") as info:
        stipple.render(quad_mesh(), size=(width, 16), aa="ssaa:4")
    assert "\n" not in str(info.value)
    stipple.render(quad_mesh(), size=(width, 16), aa="ssaa:2")  # twice fits


def test_msaa_beyond_the_driver_is_refused_in_one_line():
    from stipple.gpu.context import capabilities
    if capabilities().max_samples >= 16:
        pytest.skip("the driver has 16 samples")
    with pytest.raises(GPUError, match="at most") as info:
        stipple.render(quad_mesh(), size=(64, 64), aa="msaa:16", **PAPER)
    assert "\n" not in str(info.value)


def test_msaa_without_sample_shading_says_so(monkeypatch):
    import stipple.gpu.context as context
    monkeypatch.setattr(context, "per_sample_shading_available", lambda: False)
    with pytest.raises(GPUError, match="per-sample shading.*two-valued|black and white"):
        stipple.render(quad_mesh(), size=(64, 64), aa="msaa:2", **PAPER)


def test_cli_aa_flags(tmp_path, capsys):
    import trimesh
    from stipple.cli import main
    mesh = tmp_path / "box.obj"
    trimesh.creation.box().export(mesh)
    out = tmp_path / "q.png"
    for bad in (["--aa", "ssaa:9"], ["--aa-radius", "0"], ["--edge-normal", "3"],
                ["--line-darkness", "2"], ["--line-width", "-1"]):
        assert main(["render", str(mesh), "-o", str(out), *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and bad[0] in err and not out.exists()
    assert main(["render", str(mesh), "-o", str(out), "--size", "96x64", "--aa", "tangent:4",
                 "--aa-radius", "0.8", "--silhouettes", "--line-width", "2", *PAPER_FLAGS]) == 0
    expected = np.asarray(stipple.render(mesh, size=(96, 64), aa="tangent:4", aa_radius=0.8,
                                         silhouettes=True, line_width=2, **PAPER))
    from PIL import Image
    assert np.array_equal(np.asarray(Image.open(out)), expected)
    assert main(["render", str(mesh), "-o", str(out), "--style", "charcoal",
                 "--no-silhouettes", "--aa", "none", "--size", "96x64"]) == 0
    expected = np.asarray(stipple.render(mesh, "charcoal", size=(96, 64), silhouettes=False,
                                         aa="none"))
    assert np.array_equal(np.asarray(Image.open(out)), expected)


def test_presets_switch_aa_and_silhouettes_on_and_off():
    from stipple.style import load_style
    for name in ("stipple", "paper"):
        assert load_style(name).aa == "none" and not load_style(name).silhouettes, name
    for name in ("charcoal", "pen-ink", "three-tone"):
        assert load_style(name).silhouettes, name
    assert load_style("charcoal").aa == "analytic"  # soft edges on its round dots
    # the paper preset is the method the texel tests pin
    assert {field: getattr(load_style("paper"), field) for field in PAPER} == PAPER


AA_GOLDEN = ["ssaa:2", "ssaa:4", MSAA, "tangent:8", "analytic"]


@pytest.mark.parametrize("aa", AA_GOLDEN)
def test_bunny_golden_images_for_each_aa_mode(aa):
    name = "bunny-aa-" + aa.replace(":", "")
    check_golden(name, bunny_render(aa=aa, silhouettes=True, **PAPER))


@pytest.mark.parametrize("aa", ["ssaa:2", "tangent:8", "analytic"])
@pytest.mark.parametrize("broken", [dict(aa="none"), dict(light=(1, -1, 1)),
                                    dict(ambient=0.4), dict(silhouettes=False),
                                    dict(gamma=2.0), dict(view=(8, 0))])
def test_aa_golden_catches_broken_renders(aa, broken):
    name = "bunny-aa-" + aa.replace(":", "")
    overrides = dict(PAPER, aa=aa, silhouettes=True)
    overrides.update(broken)
    assert golden_mismatch(name, bunny_render(**overrides))


@pytest.mark.parametrize("aa", ["ssaa:2", "tangent:8", "analytic"])
def test_aa_golden_forgives_dots_moving_by_a_pixel(aa):
    name = "bunny-aa-" + aa.replace(":", "")
    image = bunny_render(aa=aa, silhouettes=True, **PAPER)
    for axis in (0, 1):
        assert not golden_mismatch(name, np.roll(image, 1, axis=axis))
    assert grey_fraction(image) > 0.2


SHADER_VARIANTS = [
    ("surface/surface.glsl", {"AA_TANGENT": True, "AA_SAMPLES": 8}),
    ("surface/surface.glsl", {"AA_ANALYTIC": True}),
    ("surface/surface.glsl", {"AA_ANALYTIC": True, "NOISE_LINEAR": True, "TONE_THREE": True}),
    ("post/silhouette.glsl", {}),
    ("post/silhouette.glsl", {"DEPTH_FROM_TEXTURE": True, "DIAGONAL_REACH": True,
                              "DIAGONAL_REACH_BEFORE": 1, "DIAGONAL_REACH_AFTER": 1}),
    ("post/downsample.glsl", {"SSAA_FACTOR": 3}),
]


@pytest.mark.parametrize("name,defines", SHADER_VARIANTS)
def test_aa_and_post_shaders_compile_for_desktop_and_webgl2(name, defines, tmp_path):
    """Desktop here; GLSL ES 3.00 where glslangValidator is installed. (post/msaa_resolve.glsl
    is desktop only: GLSL ES 3.00 has no sampler2DMS.)"""
    assert_compiles_for_desktop_and_webgl2(name, tmp_path, defines)
