"""Silhouettes and creases (paper section 4) measured on the pictures: lines lie on the projected
outline and the visible edges and nowhere else, grazing planes draw no false edges, depth and
normal thresholds each find their own edges, widths and darkness are as asked, and the bunny
matches its golden images."""

from __future__ import annotations

import numpy as np
import pytest

import stipple
from conftest import PAPER, interior, quad_mesh, render_rgba, sphere_mesh
from helpers_aa import (bunny_render, check_golden, cube_edges_in_view, distance_to_segments,
                        golden_mismatch, pixel_centres, project, segment_samples)

WHITE = dict(ambient=1.0, diffuse=0.0)  # shade 1: all paper, so every dark pixel is a line
CUBE_VIEW = dict(view=(35.0, 28.0), size=(320, 320))


def cube():
    import trimesh
    box = trimesh.creation.box()
    return box.vertices, box.faces


def render_cube(**overrides):
    kwargs = dict(WHITE, flat=True, silhouettes=True, **CUBE_VIEW)
    kwargs.update(overrides)
    return render_rgba(cube(), **kwargs)


@pytest.mark.parametrize("projection", ["perspective", "ortho"])
def test_cube_lines_lie_on_its_outline_and_visible_edges(projection):
    paper, mask = render_cube(projection=projection)
    outline, inner = cube_edges_in_view(cube(), projection=projection, **CUBE_VIEW)
    assert len(outline) == 6 and len(inner) == 3  # three faces in view
    dark = paper < 0.5
    assert dark.sum() > 500
    distance = distance_to_segments(pixel_centres(dark), outline + inner)
    line_width = stipple.Style().line_width
    assert distance.max() <= line_width
    # continuous: every point of every visible edge has a line pixel within a pixel
    samples = segment_samples(outline + inner)
    drawn = pixel_centres(dark)
    gaps = [np.min(np.linalg.norm(drawn - s, axis=1)) for s in samples]
    assert np.max(gaps) <= 1.0


def test_cube_faces_stay_white_between_the_lines():
    paper, mask = render_cube()
    outline, inner = cube_edges_in_view(cube(), **CUBE_VIEW)
    ys, xs = np.nonzero(np.ones_like(mask))
    everywhere = np.stack([xs + 0.5, ys + 0.5], axis=1)
    far = distance_to_segments(everywhere, outline + inner).reshape(mask.shape) > 2.5
    assert (far & mask).sum() > 20_000  # the faces' interiors
    assert paper[far].min() == 1.0      # faces and background alike: bare paper


def test_no_silhouettes_no_dark_pixels():
    paper, mask = render_cube(silhouettes=False)
    assert mask.sum() > 20_000 and paper.min() == 1.0
    paper, _ = render_rgba(sphere_mesh(), size=(256, 256), silhouettes=False, **WHITE)
    assert paper.min() == 1.0


def test_creases_come_from_the_normal_threshold():
    _, inner = cube_edges_in_view(cube(), **CUBE_VIEW)
    samples = segment_samples(inner, skip_ends=6.0)

    def drawn_share(**overrides):
        paper, _ = render_cube(**overrides)
        drawn = pixel_centres(paper < 0.5)
        return np.mean([np.min(np.linalg.norm(drawn - s, axis=1)) <= 1.0 for s in samples])

    assert drawn_share() == 1.0
    # 90-degree creases differ by sqrt(2) in the unit normals: a higher threshold drops them,
    # and the depth test does not draw them instead
    assert drawn_share(edge_normal=1.5) == 0.0
    # smooth normals (shared corners) blur the creases away too
    assert drawn_share(flat=False) < 0.2


def test_sphere_draws_its_outline_and_nothing_inside():
    # (zoom 0.9: at zoom 1 the sphere touches the frame, and a line is not drawn beyond it)
    for projection in ("perspective", "ortho"):
        paper, mask = render_rgba(sphere_mesh(), size=(320, 320), silhouettes=True,
                                  projection=projection, zoom=0.9, **WHITE)
        dark = paper < 0.5
        inside = interior(mask, 3)
        assert dark.sum() > 400 and not (dark & inside).any()
        # the outline ring is closed: every row the sphere spans has line pixels at both ends
        rows = np.nonzero(mask.any(axis=1))[0][2:-2]
        for row in rows:
            columns = np.nonzero(dark[row])[0]
            assert len(columns) >= 2 and columns.max() - columns.min() > 2


def grazing_plane():
    """A long strip in the z = 0 plane (facing +z), to be seen from 80 degrees up: 10 degrees
    off the plane, so depth changes fast across the picture."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 3, 0], [0, 3, 0]], dtype=float)
    return vertices, np.array([[0, 1, 2], [0, 2, 3]])


@pytest.mark.parametrize("elevation", [80.0, 84.0])
def test_plane_at_grazing_angle_draws_no_false_edges(elevation):
    view = dict(view=(0.0, elevation), size=(320, 320), zoom=1.6)
    paper, mask = render_rgba(grazing_plane(), silhouettes=True, **WHITE, **view)
    assert mask.sum() > 5000
    vertices = load_unit(grazing_plane())
    corners = project(grazing_plane(), vertices, **view)
    outline = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    dark = paper < 0.5
    assert dark.sum() > 100  # the outline is drawn
    assert distance_to_segments(pixel_centres(dark), outline).max() <= 1.5
    # The case is meant: along the strip the view depth changes by more than the threshold
    # (relative) between the two pixels a line compares, so a plain depth difference would
    # draw false lines all over it.
    assert naive_relative_depth_step(grazing_plane(), **view) > stipple.Style().edge_depth


def load_unit(mesh) -> np.ndarray:
    from stipple.io.mesh import load_mesh
    data = load_mesh(mesh)
    lo, hi = data.positions.min(axis=0), data.positions.max(axis=0)
    return np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0],
                     [lo[0], hi[1], 0]], dtype=float)


def naive_relative_depth_step(mesh, **camera) -> float:
    """The largest |z_a - z_b| / z between points two pixels apart on the strip."""
    from stipple.camera import Camera, frame
    from stipple.io.mesh import load_mesh
    data = load_mesh(mesh)
    framing = frame(Camera(**camera), data.centre, data.radius)
    lo, hi = data.positions.min(axis=0), data.positions.max(axis=0)
    t = np.linspace(0.05, 0.95, 400)
    points = np.stack([np.full_like(t, (lo[0] + hi[0]) / 2), lo[1] + t * (hi[1] - lo[1]),
                       np.zeros_like(t)], axis=1)
    pixels = project(mesh, points, **camera)
    view = np.hstack([points, np.ones((len(t), 1))]) @ framing.model_view.T
    depth = -view[:, 2]
    per_pixel = np.abs(np.gradient(depth) / np.gradient(pixels[:, 1]))
    return float((2 * per_pixel / depth).max())


def two_quads():
    """A small quad in front of a large one, both facing +z: only depth tells them apart."""
    back = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    front = np.array([[0.3, 0.3, 0.3], [0.7, 0.3, 0.3], [0.7, 0.7, 0.3], [0.3, 0.7, 0.3]])
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    return np.vstack([back, front]), faces


def test_occlusion_edges_come_from_the_depth_threshold():
    view = dict(size=(320, 320), silhouettes=True, **WHITE)
    paper, mask = render_rgba(two_quads(), **view)
    corners = project(two_quads(), load_two_quads_front(), size=(320, 320))
    front_outline = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    samples = segment_samples(front_outline)

    def drawn_share(paper):
        drawn = pixel_centres(paper < 0.5)
        return np.mean([np.min(np.linalg.norm(drawn - s, axis=1)) <= 1.0 for s in samples])

    assert drawn_share(paper) == 1.0
    no_depth, _ = render_rgba(two_quads(), edge_depth=10.0, **view)
    assert drawn_share(no_depth) == 0.0
    # and nothing inside either quad
    dark = paper < 0.5
    everything = [(a, b) for a, b in front_outline]
    back = project(two_quads(), load_unit(two_quads()), size=(320, 320))
    everything += [(back[i], back[(i + 1) % 4]) for i in range(4)]
    assert distance_to_segments(pixel_centres(dark), everything).max() <= 1.5


def load_two_quads_front() -> np.ndarray:
    from stipple.io.mesh import load_mesh
    data = load_mesh(two_quads())
    return data.positions[4:8].astype(float)


@pytest.mark.parametrize("width", [1.0, 2.0, 3.0, 4.0, 6.0])
def test_line_width_in_pixels(width):
    # the ink of the outline ring divided by its length, over all directions alike
    paper, mask = render_rgba(sphere_mesh(), size=(320, 320), projection="ortho", zoom=0.9,
                              silhouettes=True, line_width=width, **WHITE)
    ys, xs = np.nonzero(mask)
    radius = (xs.max() - xs.min() + 1) / 2 - width / 2
    ink = (1.0 - paper).sum()
    assert ink / (2 * np.pi * radius) == pytest.approx(width, rel=0.12)


@pytest.mark.parametrize("aa", ["ssaa:2", "ssaa:4"])
@pytest.mark.parametrize("width", [1.5, 3.0])
def test_line_width_stays_in_output_pixels_under_supersampling(aa, width):
    kwargs = dict(size=(320, 320), projection="ortho", zoom=0.9, silhouettes=True,
                  line_width=width, **WHITE)
    plain, _ = render_rgba(sphere_mesh(), **kwargs)
    fine, _ = render_rgba(sphere_mesh(), aa=aa, **kwargs)
    assert (1.0 - fine).sum() == pytest.approx((1.0 - plain).sum(), rel=0.15)


def test_line_width_in_print_units():
    a = np.asarray(stipple.render(sphere_mesh(4), size=(200, 200), silhouettes=True,
                                  line_width="0.254mm", dpi=200))
    b = np.asarray(stipple.render(sphere_mesh(4), size=(200, 200), silhouettes=True,
                                  line_width=2))
    assert np.array_equal(a, b)
    with pytest.raises(stipple.UsageError, match="--dpi"):
        stipple.render(sphere_mesh(3), size=(64, 64), silhouettes=True, line_width="0.2mm")


def test_line_darkness():
    half, mask = render_cube(line_darkness=0.5)
    full, _ = render_cube()
    lines = full < 0.5
    assert np.allclose(half[lines], 0.5, atol=1 / 255)
    none, _ = render_cube(line_darkness=0.0)
    assert none.min() == 1.0


@pytest.mark.parametrize("style", ["stipple", "paper"])
def test_black_lines_drawn_unblended_are_what_the_blend_draws(style):
    """Black lines skip the blend that darkens by a line's darkness (silhouette_pass.py): they
    must leave every pixel, dots, paper and coverage alike, as the blend does, which a hair
    under black still takes (its grey rounds to black in 8 bits); grey lines still blend."""
    from stipple.io.mesh import bunny

    options = dict(size=(320, 240), style=style, silhouettes=True, transparent=True)
    black = np.asarray(stipple.render(bunny(), **options))
    blended = np.asarray(stipple.render(bunny(), line_darkness=0.9999, **options))
    assert np.array_equal(black, blended)
    # and the lines are lines: a few pixels made black, the rest as drawn without them
    bare = np.asarray(stipple.render(bunny(), **{**options, "silhouettes": False}))
    lines = np.any(black != bare, axis=-1)
    assert 0.002 < lines.mean() < 0.05
    assert (black[lines][:, 0] == 0).all()
    # grey lines darken what is under them: ink stays ink, paper turns grey (where the lines
    # are, from the continuous shade, which no line leaves as it was)
    shaded = [np.asarray(stipple.render(bunny(), tone="plain", **{**options, "silhouettes": on}))
              for on in (True, False)]
    lines = np.any(shaded[0] != shaded[1], axis=-1)
    grey = np.asarray(stipple.render(bunny(), line_darkness=0.5, **options))
    under = bare[..., 0][lines]
    assert (under == 0).sum() > 20 and (under == 255).sum() > 20
    assert (grey[..., 0][lines][under == 0] == 0).all()
    assert np.abs(grey[..., 0][lines][under == 255].astype(int) - 128).max() <= 1


def test_lines_on_a_transparent_background_cover_their_pixels():
    paper, mask = render_rgba(sphere_mesh(), size=(256, 256), silhouettes=True, **WHITE)
    bare, bare_mask = render_rgba(sphere_mesh(), size=(256, 256), **WHITE)
    outside_lines = (paper < 0.5) & ~bare_mask
    assert outside_lines.sum() > 100   # half of the outline lies on the paper...
    assert mask[outside_lines].all()   # ...and covers it


def test_lines_darken_the_stipples_and_keep_their_tone_elsewhere():
    from stipple.io.mesh import bunny
    plain = np.asarray(stipple.render(bunny(), size=(320, 240)))
    lined = np.asarray(stipple.render(bunny(), size=(320, 240), silhouettes=True))
    changed = plain != lined
    assert changed.any() and (lined[changed] < plain[changed]).all()
    assert changed.mean() < 0.05


def test_depth_from_the_depth_buffer_matches_depth_in_the_normal():
    """Scene passes that do not put the view depth in the normal's alpha (the fallback the
    silhouette pass reads from the depth buffer) get the same lines."""
    from stipple.camera import Camera
    from stipple.io.mesh import bunny
    from stipple.render import SurfaceRenderer, resolve

    style, camera = resolve("stipple", Camera(size=(320, 240)), silhouettes=True)
    images = []
    for writes in (True, False):
        renderer = SurfaceRenderer(bunny(), style, camera)
        renderer.surface.writes_view_depth = writes
        try:
            renderer.draw()
            images.append(np.asarray(renderer.read()))
        finally:
            renderer.release()
    assert (images[0] != images[1]).mean() < 0.002


# bunny-silhouettes is the paper's texel drawing with its outlines; the presets' own goldens
# follow the presets (round dots)
SILHOUETTE_GOLDEN = dict(PAPER, silhouettes=True)


@pytest.mark.parametrize("name,overrides", [
    ("bunny-silhouettes", SILHOUETTE_GOLDEN),
    ("bunny-charcoal", dict(style="charcoal")),
    ("bunny-pen-ink", dict(style="pen-ink")),
    ("bunny-three-tone", dict(style="three-tone")),
])
def test_bunny_golden_images_with_silhouettes(name, overrides):
    check_golden(name, bunny_render(**overrides))


@pytest.mark.parametrize("broken", [dict(silhouettes=False), dict(edge_normal=0.15),
                                    dict(line_width=4), dict(light=(1, -1, 1)),
                                    dict(ambient=0.4), dict(view=(8, 0))])
def test_silhouette_golden_catches_broken_renders(broken):
    assert golden_mismatch("bunny-silhouettes", bunny_render(**dict(SILHOUETTE_GOLDEN,
                                                                     **broken)))


def test_silhouette_golden_forgives_dots_moving_by_a_pixel():
    image = bunny_render(**SILHOUETTE_GOLDEN)
    for axis in (0, 1):
        assert not golden_mismatch("bunny-silhouettes", np.roll(image, 1, axis=axis))
