"""Surface stippling measured on the pictures: tone, the gamma model, noise resolution,
determinism and a golden image (paper sections 3.1-3.3)."""

from __future__ import annotations

import io

import numpy as np
import pytest

import stipple
from conftest import (PAPER, blurred_difference, compare_golden, interior, quad_mesh,
                      render_rgba, sphere_mesh, tile_period)

QUAD_VIEW = dict(size=(320, 320), light=(0, 0, 1), projection="ortho")


@pytest.mark.parametrize("shade", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_ink_fraction_is_one_minus_shade(shade):
    # Light along the quad's normal: I = a + d exactly, set through the ambient term alone.
    paper, mask = render_rgba(quad_mesh(), ambient=shade, diffuse=0.0, noise_res=128,
                              noise_filter="nearest", **QUAD_VIEW, **PAPER)
    region = interior(mask)
    assert region.sum() > 40_000
    ink = 1.0 - paper[region]
    assert set(np.unique(paper[region])) <= {0.0, 1.0}
    assert ink.mean() == pytest.approx(1.0 - shade, abs=0.02)


@pytest.mark.parametrize("shade", [0.3, 0.7])
def test_diffuse_term_gives_the_same_tone(shade):
    paper, mask = render_rgba(quad_mesh(), ambient=0.0, diffuse=shade, **QUAD_VIEW, **PAPER)
    assert (1.0 - paper[interior(mask)]).mean() == pytest.approx(1.0 - shade, abs=0.02)


@pytest.mark.parametrize("shade", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_three_tone_keeps_mean_tone(shade):
    paper, mask = render_rgba(quad_mesh(), style="three-tone", ambient=shade, diffuse=0.0,
                              **QUAD_VIEW, **PAPER)
    values = paper[interior(mask)]
    levels = set(np.round(np.unique(values), 2))
    assert levels <= {0.0, 0.5, 1.0}
    # light shades mix paper and grey, dark ones grey and ink
    if shade >= 0.5:
        assert 0.0 not in levels
    else:
        assert 1.0 not in levels
    assert values.mean() == pytest.approx(shade, abs=0.02)


def sphere_normals(mask: np.ndarray) -> np.ndarray:
    """Camera-space normals of an orthographic unit sphere, per pixel of its disc."""
    ys, xs = np.nonzero(mask)
    cy, cx = (ys.min() + ys.max()) / 2, (xs.min() + xs.max()) / 2
    r = (xs.max() - xs.min() + 1) / 2
    x, y = (xs - cx) / r, -(ys - cy) / r
    z = np.sqrt(np.clip(1 - x * x - y * y, 0, 1))
    return np.stack([x, y, z], axis=1)


@pytest.mark.parametrize("alpha", [1.1, 2.7])
def test_gamma_model_mean_tone_follows_formula(alpha):
    light = np.array([-1.0, 1.0, 1.0]) / np.sqrt(3)
    paper, mask = render_rgba(sphere_mesh(), gamma=alpha, ambient=0.1, diffuse=0.9,
                              size=(400, 400), projection="ortho", light=tuple(light))
    region = interior(mask, 2)
    n = sphere_normals(mask)[region[np.nonzero(mask)]]
    expected = 0.1 + ((n @ light + 1) / 2) ** alpha * 0.9
    assert paper[region].mean() == pytest.approx(expected.mean(), abs=0.02)


def test_higher_gamma_is_darker_by_the_formula():
    means = {}
    for alpha in (1.1, 2.7):
        paper, mask = render_rgba(sphere_mesh(), gamma=alpha, size=(320, 320),
                                  projection="ortho")
        means[alpha] = paper[interior(mask)].mean()
    # Over a lit hemisphere the formula puts the two about 0.2 apart.
    assert means[1.1] - means[2.7] > 0.12


def test_linear_filtering_keeps_tone_on_curved_surfaces():
    kwargs = dict(size=(400, 400), projection="ortho", noise_res=64)
    plain, mask = render_rgba(sphere_mesh(), tone="plain", **kwargs)
    region = interior(mask)
    for shading in ("fragment", "vertex"):
        linear, _ = render_rgba(sphere_mesh(), noise_filter="linear", shading=shading, **kwargs,
                                **PAPER)
        assert linear[region].mean() == pytest.approx(plain[region].mean(), abs=0.03)
    # Without the CDF correction the tone would drift: check the correction does something.
    from stipple.noise import linear_filter_cdf
    cdf = linear_filter_cdf(64, 0)
    assert abs(cdf[len(cdf) // 4] - 0.25) > 0.05


def dots_and_density_variance(noise_res: int) -> tuple[int, float]:
    from scipy import ndimage
    paper, mask = render_rgba(quad_mesh(), ambient=0.8, diffuse=0.0, noise_res=noise_res,
                              noise_scale=noise_res, **QUAD_VIEW, **PAPER)
    region = interior(mask, 8)
    ink = (paper < 0.5) & region
    dots = ndimage.label(ink)[1]
    density = ndimage.uniform_filter(ink.astype(float), 24)[interior(mask, 20)]
    return dots, float(density.var())


def test_higher_noise_resolution_gives_finer_more_even_stipples():
    # Paper Fig. 6: the texture spread over the object (one tile across it).
    coarse_dots, coarse_var = dots_and_density_variance(8)
    fine_dots, fine_var = dots_and_density_variance(64)
    assert fine_dots > 4 * coarse_dots
    assert fine_var < coarse_var / 4


def test_pattern_repeats_every_n_texels_at_fixed_dot_size():
    n, dot = 16, 2.0
    paper, mask = render_rgba(quad_mesh(), ambient=0.5, diffuse=0.0, noise_res=n,
                              **QUAD_VIEW, **dict(PAPER, dot_size=dot))
    period_x, period_y, height = tile_period(paper, mask, n * dot)
    assert abs(period_x - n * dot) <= 1 and abs(period_y - n * dot) <= 1
    assert height > 0.3  # a real repeat, not a noise bump


def test_same_seed_same_bytes_other_seed_differs():
    def png(seed):
        return stipple.render(sphere_mesh(4), seed=seed, size=(256, 256))._repr_png_()
    assert png(7) == png(7)
    assert png(7) != png(8)


GOLDEN_TOLERANCE = 0.035


def bunny_render(**overrides):
    """The bunny drawn by the paper's method (the golden image is of it)."""
    from stipple.io.mesh import bunny
    return np.asarray(stipple.render(bunny(), size=(320, 240), **dict(PAPER, **overrides)))


def test_bunny_golden_image():
    difference = compare_golden("bunny-stipple", bunny_render(), GOLDEN_TOLERANCE)
    assert difference <= GOLDEN_TOLERANCE


@pytest.mark.parametrize("broken", [dict(light=(1, -1, 1)), dict(tone="plain"),
                                    dict(ambient=0.4), dict(view=(8, 0)),
                                    dict(gamma=2.0)])
def test_golden_tolerance_catches_broken_renders(broken):
    from PIL import Image
    from conftest import GOLDEN
    expected = np.asarray(Image.open(GOLDEN / "bunny-stipple.png"))
    assert blurred_difference(bunny_render(**broken), expected) > GOLDEN_TOLERANCE


def test_golden_tolerance_forgives_dots_moving_by_a_pixel():
    image = bunny_render()
    for axis in (0, 1):
        assert blurred_difference(np.roll(image, 1, axis=axis), image) < GOLDEN_TOLERANCE


def test_three_styles_differ_in_tone_as_designed():
    from stipple.io.mesh import bunny
    mesh = bunny()
    tone = {name: np.asarray(stipple.render(mesh, name, size=(320, 240), transparent=True))
            for name in ("stipple", "charcoal", "pen-ink")}
    mean = {k: (v[..., 0][v[..., 1] == 255] / 255).mean() for k, v in tone.items()}
    # the gamma model with no ambient term darkens the mid tones: pen-ink (2.7) < charcoal (2.0)
    assert mean["pen-ink"] < mean["charcoal"] < mean["stipple"] + 0.05


def test_flat_shading_is_constant_per_face():
    import trimesh
    box = trimesh.creation.box()
    kwargs = dict(tone="plain", size=(256, 256), view=(30, 25), projection="ortho")
    flat, mask = render_rgba((box.vertices, box.faces), flat=True, **kwargs)
    smooth, _ = render_rgba((box.vertices, box.faces), **kwargs)
    region = interior(mask, 3)
    assert len(np.unique(np.round(flat[region], 2))) <= 4  # three faces in view
    assert len(np.unique(np.round(smooth[region], 2))) > 20


def test_zoom_doubles_the_object():
    def width(zoom):
        _, mask = render_rgba(sphere_mesh(3), zoom=zoom, size=(400, 400))
        xs = np.nonzero(mask.any(axis=0))[0]
        return xs.max() - xs.min() + 1
    assert width(1.0) / width(0.5) == pytest.approx(2.0, rel=0.05)


def test_view_and_up_axes():
    import trimesh
    # a slab long along object x, thin along z
    slab = trimesh.creation.box(extents=(1.0, 0.3, 0.1))
    mesh = (slab.vertices, slab.faces)

    def extent(**kwargs):
        _, mask = render_rgba(mesh, size=(400, 400), projection="ortho", **kwargs)
        ys, xs = np.nonzero(mask)
        return xs.max() - xs.min() + 1, ys.max() - ys.min() + 1

    front_w, front_h = extent()
    side_w, _ = extent(view=(90, 0))         # from +x the long axis points at the camera
    assert side_w < front_w / 4
    up_x_w, up_x_h = extent(up="x")          # object x becomes screen up
    assert up_x_h > 2.5 * up_x_w and front_w > 2.5 * front_h
    top_w, top_h = extent(view=(0, 90))      # from +y: long x across, 0.1 deep z
    assert top_w == pytest.approx(front_w, rel=0.05) and top_h < front_h


def test_dot_size_in_millimetres_needs_dpi():
    with pytest.raises(stipple.UsageError, match="--dpi"):
        stipple.render(quad_mesh(), dot_size="0.2mm", size=(64, 64))
    # 0.254 mm at 200 dpi is 2 pixels: the same picture as dot_size=2
    a = np.asarray(stipple.render(quad_mesh(), dot_size="0.254mm", dpi=200, size=(128, 128)))
    b = np.asarray(stipple.render(quad_mesh(), dot_size=2, size=(128, 128)))
    assert np.array_equal(a, b)


def test_api_inputs_and_outputs(tmp_path):
    import trimesh
    from PIL import Image
    sphere = trimesh.creation.icosphere(subdivisions=3)
    from_mesh = np.asarray(stipple.render(sphere, size=(200, 150)))
    from_arrays = np.asarray(stipple.render((sphere.vertices, sphere.faces), size=(200, 150)))
    path = tmp_path / "sphere.ply"
    sphere.export(path)
    from_path = np.asarray(stipple.render(path, size=(200, 150)))
    assert from_mesh.shape == (150, 200) and from_mesh.dtype == np.uint8
    assert np.array_equal(from_mesh, from_arrays) and np.array_equal(from_mesh, from_path)
    image = stipple.render(sphere, size=(200, 150), transparent=True)
    assert np.asarray(image).shape == (150, 200, 2)
    assert Image.open(io.BytesIO(image._repr_png_())).mode == "LA"
    tiff = image.save(tmp_path / "print.tif", dpi=600)
    with Image.open(tiff) as opened:
        assert opened.info["dpi"][0] == pytest.approx(600)
        assert np.array_equal(np.asarray(opened), np.asarray(image))


@pytest.mark.parametrize("suffix", ["obj", "ply", "stl", "off", "glb"])
def test_every_mesh_format_renders_the_same_shape(tmp_path, suffix):
    import trimesh
    box = trimesh.creation.box(extents=(1.0, 0.5, 0.25))
    path = tmp_path / f"box.{suffix}"
    box.export(path)
    _, mask = render_rgba(path, size=(200, 200), projection="ortho", flat=True)
    _, reference = render_rgba((box.vertices, box.faces), size=(200, 200), projection="ortho",
                               flat=True)
    assert (mask != reference).mean() < 0.002


def test_gltf_scene_is_flattened_with_its_transforms(tmp_path):
    import trimesh
    scene = trimesh.Scene()
    cube = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    scene.add_geometry(cube, node_name="left", transform=trimesh.transformations.translation_matrix((-1, 0, 0)))
    scene.add_geometry(cube, node_name="right", transform=trimesh.transformations.translation_matrix((1, 0, 0)))
    path = tmp_path / "two.glb"
    scene.export(path)
    _, mask = render_rgba(path, size=(400, 200), projection="ortho")
    columns = np.nonzero(mask.any(axis=0))[0]
    gaps = np.diff(columns)
    # two blobs, 2 units apart centre to centre, each 0.2 wide: the gap is 9 blob widths
    assert (gaps > 1).sum() == 1
    split = np.argmax(gaps)
    blob = columns[split] - columns[0] + 1
    assert gaps[split] == pytest.approx(9 * blob, rel=0.15)
