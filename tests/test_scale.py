"""Large meshes and volumes in bounded memory: float32 and uint32 from the loader to the GPU,
smooth normals as trimesh computes them, corners merged exactly, cells drawn nearest first
and uploaded once, binary PLY and STL read by stipple's own readers (and what they refuse
before allocating), volumes drawn by bricks as they are drawn whole."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import stipple
from stipple.camera import Camera
from stipple.errors import InputError
from stipple.io import mesh_arrays

from conftest import assert_compiles_for_desktop_and_webgl2, sphere_mesh


def grid_mesh(n: int, dtype=np.float32):
    """A wavy height field of n x n vertices and 2 (n - 1)^2 triangles, float32 and int32."""
    y, x = np.mgrid[:n, :n].astype(dtype) / dtype(n - 1)
    z = (0.05 * np.sin(7 * x) * np.cos(5 * y)).astype(dtype)
    vertices = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    corner = (np.arange(n - 1)[None, :] + n * np.arange(n - 1)[:, None]).ravel()
    faces = np.concatenate([np.stack([corner, corner + 1, corner + n + 1], axis=1),
                            np.stack([corner, corner + n + 1, corner + n], axis=1)])
    return vertices, faces.astype(np.int32)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Degrees between unit vectors (float32 ones carry about 0.03 degrees of rounding)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return np.degrees(np.arccos(np.clip((a * b).sum(axis=1), -1, 1)))


# -- preparation ---------------------------------------------------------------------------

def test_smooth_normals_are_trimeshs_angle_weighted_ones():
    import trimesh

    rng = np.random.default_rng(3)
    vertices, faces = sphere_mesh(4)
    # an irregular mesh: angle weighting and area weighting differ on it
    vertices = vertices * rng.uniform(0.7, 1.3, (len(vertices), 1))
    mesh = stipple.load_mesh((vertices, faces))
    unit = (vertices - vertices.min(axis=0)) / np.ptp(vertices, axis=0).max()
    expected = trimesh.Trimesh(unit, faces, process=False).vertex_normals
    assert angle_between(mesh.normals.astype(np.float64), expected).max() < 0.05
    area_weighted = np.zeros_like(unit)
    cross = np.cross(unit[faces[:, 1]] - unit[faces[:, 0]], unit[faces[:, 2]] - unit[faces[:, 0]])
    for k in range(3):
        np.add.at(area_weighted, faces[:, k], cross)
    area_weighted /= np.linalg.norm(area_weighted, axis=1, keepdims=True)
    assert angle_between(expected, area_weighted).max() > 1.0  # the test can tell them apart


def test_a_triangle_soup_is_merged_into_the_shared_mesh_with_its_normals():
    vertices, faces = sphere_mesh(3)
    soup = vertices[faces].reshape(-1, 3)
    merged = stipple.load_mesh((soup, np.arange(len(soup)).reshape(-1, 3)))
    shared = stipple.load_mesh((vertices, faces))
    assert len(merged.positions) == len(vertices)
    assert np.array_equal(merged.positions[merged.indices], shared.positions[shared.indices])
    assert angle_between(merged.normals[merged.indices.ravel()],
                         shared.normals[shared.indices.ravel()]).max() < 0.1


@pytest.mark.parametrize("case, expected", [
    ("sphere", True), ("two spheres", True), ("turned inside out", False),
    ("one of two inside out", False), ("a hole", False), ("a face twice", False),
    ("a height field", False), ("a triangle soup, merged", True)])
def test_only_surfaces_bounding_solids_seen_from_outside_get_their_back_faces_culled(
        case, expected):
    """``encloses``: every edge met once each way and each piece enclosing a positive volume.
    Anything else (open, inside out, in part or whole) is drawn two-sided."""
    vertices, faces = sphere_mesh(2)
    count = len(vertices)
    meshes = {
        "sphere": (vertices, faces),
        "two spheres": (np.vstack([vertices, vertices + 3]), np.vstack([faces, faces + count])),
        "turned inside out": (vertices, faces[:, ::-1]),
        "one of two inside out": (np.vstack([vertices, vertices + 3]),
                                  np.vstack([faces, (faces + count)[:, ::-1]])),
        "a hole": (vertices, faces[1:]),
        "a face twice": (vertices, np.vstack([faces, faces[:1]])),
        "a height field": grid_mesh(20),
        "a triangle soup, merged": (vertices[faces].reshape(-1, 3),
                                    np.arange(3 * len(faces)).reshape(-1, 3)),
    }
    mesh = stipple.load_mesh(meshes[case])
    assert mesh.encloses is expected
    assert stipple.load_mesh(mesh, flat=True).encloses is expected  # the same surface


def test_the_scene_pass_culls_back_faces_only_of_surfaces_bounding_solids():
    """Culling follows ``encloses``. A sphere turned inside out shows the camera back faces
    on its near half and front faces on its far half: drawn two-sided, as it is, the near
    half is what shows; taken for a solid, its near half is culled and the far half shows."""
    import dataclasses

    from stipple.render import MeshScene, resolve

    vertices, faces = sphere_mesh(3)
    inside_out = stipple.load_mesh((vertices, faces[:, ::-1]))
    assert not inside_out.encloses
    style, camera = resolve(None, Camera(size=(96, 96)), tone="plain")
    depths = []
    for mesh in (inside_out, dataclasses.replace(inside_out, solid=True)):
        with MeshScene(mesh).renderer(style, camera) as renderer:
            renderer.draw()
            depths.append(renderer.read_depth())
    two_sided, culled = depths
    inside = (two_sided < 1.0) & (culled < 1.0)
    assert inside.mean() > 0.3 and np.array_equal(two_sided < 1.0, culled < 1.0)
    assert (culled[inside] > two_sided[inside]).all()


@pytest.mark.parametrize("view", [(0.0, 0.0), (130.0, -40.0), (250.0, 70.0)])
def test_culling_the_bunnys_back_faces_leaves_its_picture_as_drawn_two_sided(view):
    """Seen from outside a surface bounding solids, back faces are hidden: culling them
    changes no more than the few pixels where the bunny's surface passes through itself
    (a wrong winding would show its inside instead)."""
    import dataclasses

    from stipple.io.mesh import bunny as built_in_bunny

    bunny = built_in_bunny()
    assert bunny.encloses
    two_sided = dataclasses.replace(bunny, solid=False)
    for options in ({"tone": "plain"}, {"silhouettes": True}):
        culled = np.asarray(stipple.render(bunny, size=(240, 180), view=view, **options))
        drawn = np.asarray(stipple.render(two_sided, size=(240, 180), view=view, **options))
        assert (culled != drawn).mean() <= 1e-4


def test_a_view_from_inside_a_solid_draws_the_faces_around_the_eye():
    """Zoomed in past the surface (zoom 12 puts the eye inside the bunny), every face the eye
    sees is a back face: culled, they left the picture blank. Where the eye lies inside the
    bounding sphere they are drawn, lit as if they faced it, as on an open mesh: the picture
    is the two-sided one, and the eye, enclosed, meets a face along every ray."""
    import dataclasses

    from stipple.io.mesh import bunny as built_in_bunny

    bunny = built_in_bunny()
    two_sided = dataclasses.replace(bunny, solid=False)
    options = dict(size=(240, 180), zoom=12.0, tone="plain", transparent=True)
    inside = np.asarray(stipple.render(bunny, **options))
    assert (inside[..., 1] > 0).mean() == 1.0
    assert np.array_equal(inside, np.asarray(stipple.render(two_sided, **options)))


def test_a_hash_collision_never_joins_different_points(monkeypatch):
    # every position gets the same hash: only the exact comparison can tell them apart
    monkeypatch.setattr(mesh_arrays, "_packed_keys",
                        lambda positions, bits: np.arange(len(positions), dtype=np.uint64))
    rng = np.random.default_rng(0)
    points = rng.random((50, 3)).astype(np.float32)
    positions = points[rng.integers(0, 50, 600)]  # each point about 12 times, shuffled
    indices = np.arange(600, dtype=np.uint32).reshape(-1, 3)
    merged, renumbered = mesh_arrays.merge_duplicates(positions, indices)
    assert len(merged) == len(np.unique(positions, axis=0))
    assert np.array_equal(merged[renumbered], positions[indices])


def test_preparing_float32_arrays_allocates_under_twice_their_size():
    vertices, faces = grid_mesh(700)  # 490,000 vertices, 976,000 triangles: 17.6 MB
    raw = vertices.nbytes + faces.nbytes
    tracemalloc.start()
    try:
        mesh = stipple.load_mesh((vertices, faces))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # kept: float32 positions and normals (two thirds of raw); the faces are used as they are
    assert mesh.indices.base is faces or np.shares_memory(mesh.indices, faces)
    assert mesh.positions.dtype == np.float32 and mesh.normals.dtype == np.float32
    assert peak < 2.0 * raw, peak / raw  # trimesh's float64 path took about 20 times


def test_vertices_no_triangle_uses_are_left_out_and_do_not_frame_the_view():
    vertices, faces = sphere_mesh(2)
    far = np.vstack([vertices, [[100.0, 100.0, 100.0]]])
    mesh = stipple.load_mesh((far, faces))
    assert len(mesh.positions) == len(vertices)
    assert mesh.radius < 1.0


# -- drawing order -------------------------------------------------------------------------

def _samples_passed(renderer) -> int:
    """Fragments the scene pass shades (the passes after it, round dots' among them, drawn
    but not counted)."""
    query = renderer.ctx.query(samples=True)
    for name, run, _megapixels in renderer.passes():
        if name == "scene":
            with query:
                run()
        else:
            run()
    renderer.finish()
    return query.samples


def test_cells_nearest_first_shade_each_covered_pixel_about_once(gl):
    from stipple.render import MeshScene, resolve

    import dataclasses

    vertices, faces = sphere_mesh(6)  # 81,920 triangles: 27 cells
    # drawn two-sided (not taken for the solid it bounds): its far half is drawn too
    sphere = dataclasses.replace(stipple.load_mesh((vertices, faces)), solid=False)
    style, camera = resolve(None, Camera(size=(320, 240)), transparent=True)
    with MeshScene(sphere).renderer(style, camera) as renderer:
        assert renderer.surface.order.cell_count > 8
        nearest = _samples_passed(renderer)
        covered = int((np.asarray(renderer.read())[..., 1] == 255).sum())
        runs = renderer.surface.draws(renderer.framing.model_view)
        renderer.surface.order.runs = lambda model_view: runs[::-1]  # farthest first
        farthest = _samples_passed(renderer)
    assert nearest < 1.3 * covered, nearest / covered
    assert farthest > 1.6 * covered, farthest / covered


def test_drawing_in_pieces_and_cells_gives_the_file_orders_picture(monkeypatch):
    from stipple.passes import surface_pass
    from stipple.render import MeshScene, resolve

    mesh = stipple.load_mesh(grid_mesh(200))
    style, camera = resolve(None, Camera(size=(200, 160), view=(20.0, 30.0)))
    with MeshScene(mesh).renderer(style, camera) as renderer:
        renderer.draw()
        cells = np.asarray(renderer.read())
        assert len(renderer.surface.draws(renderer.framing.model_view)) > 1
        monkeypatch.setattr(surface_pass, "DRAW_PIECE", 1000)
        renderer.draw()
        pieces = np.asarray(renderer.read())
        renderer.surface.ibo.write(mesh.indices.astype(np.uint32).tobytes())
        renderer.surface.order.runs = lambda model_view: [(0, mesh.triangle_count)]
        renderer.draw()
        file_order = np.asarray(renderer.read())
    assert np.array_equal(cells, pieces)
    # the height field never overlaps itself from this side: any order draws the same
    assert (cells != file_order).mean() < 0.001


# -- binary PLY and STL --------------------------------------------------------------------

def write_ply(path, vertices, faces, *, endian="<", vertex_type="f4", normals=None,
              extra=False, counts=None):
    """A binary PLY written by hand: ``extra`` adds a colour per vertex and an element
    before the faces; ``counts`` overrides each face's list length."""
    kind = {"f4": "float", "f8": "double"}[vertex_type]
    encoding = "binary_little_endian" if endian == "<" else "binary_big_endian"
    lines = ["ply", f"format {encoding} 1.0", "comment written by the tests",
             f"element vertex {len(vertices)}"]
    fields = [("x", endian + vertex_type), ("y", endian + vertex_type),
              ("z", endian + vertex_type)]
    lines += [f"property {kind} {axis}" for axis in "xyz"]
    if normals is not None:
        lines += [f"property float {n}" for n in ("nx", "ny", "nz")]
        fields += [(n, endian + "f4") for n in ("nx", "ny", "nz")]
    if extra:
        lines += ["property uchar red", "property uchar green", "property uchar blue"]
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
        lines += ["element marker 2", "property float weight"]
    lines += [f"element face {len(faces)}", "property list uchar int vertex_indices",
              "end_header"]
    records = np.zeros(len(vertices), dtype=fields)
    for axis, name in enumerate("xyz"):
        records[name] = vertices[:, axis]
    if normals is not None:
        for axis, name in enumerate(("nx", "ny", "nz")):
            records[name] = normals[:, axis]
    face_records = np.zeros(len(faces), dtype=[("n", "u1"), ("i", endian + "i4", (3,))])
    face_records["n"] = 3 if counts is None else counts
    face_records["i"] = faces
    with open(path, "wb") as stream:
        stream.write(("\n".join(lines) + "\n").encode())
        stream.write(records.tobytes())
        if extra:
            stream.write(np.array([1.0, 2.0], dtype=endian + "f4").tobytes())
        stream.write(face_records.tobytes())
    return path


@pytest.mark.parametrize("endian, vertex_type, extra", [
    ("<", "f4", False), (">", "f4", False), ("<", "f8", True), (">", "f8", True)])
def test_binary_ply_is_read_by_stipple_as_trimesh_reads_it(tmp_path, endian, vertex_type,
                                                           extra):
    import trimesh

    from stipple.io.ply_format import read_ply

    vertices, faces = sphere_mesh(3)
    path = write_ply(tmp_path / "sphere.ply", vertices, faces, endian=endian,
                     vertex_type=vertex_type, extra=extra)
    arrays = read_ply(path)
    assert arrays is not None and arrays.normals is None
    reference = trimesh.load(str(path), process=False)
    assert np.allclose(arrays.vertices, reference.vertices, atol=1e-6)
    assert np.array_equal(arrays.faces, reference.faces)
    assert arrays.vertices.dtype == (np.float64 if vertex_type == "f8" else np.float32)


def test_a_plys_own_normals_are_used(tmp_path):
    vertices, faces = sphere_mesh(2)
    tilted = np.tile([[0.0, 0.0, 2.0]], (len(vertices), 1))  # not the sphere's normals
    path = write_ply(tmp_path / "normals.ply", vertices, faces, normals=tilted)
    mesh = stipple.load_mesh(path)
    assert np.allclose(mesh.normals, [0.0, 0.0, 1.0])
    computed = stipple.load_mesh((vertices, faces))
    assert not np.allclose(computed.normals, [0.0, 0.0, 1.0])


def test_polygons_and_ascii_plys_are_left_to_trimesh(tmp_path):
    import trimesh

    from stipple.io.ply_format import read_ply

    box = trimesh.creation.box()
    ascii_path = tmp_path / "ascii.ply"
    ascii_path.write_bytes(trimesh.exchange.ply.export_ply(box, encoding="ascii"))
    assert read_ply(ascii_path) is None
    assert stipple.load_mesh(ascii_path).triangle_count == 12
    # the same faces, the first marked as having four corners: no longer a triangle file
    vertices, faces = sphere_mesh(1)
    counts = np.full(len(faces), 3)
    quads = write_ply(tmp_path / "quads.ply", vertices, faces, counts=counts)
    assert read_ply(quads) is not None
    data = bytearray(quads.read_bytes())
    at = data.index(b"end_header\n") + len(b"end_header\n") + 12 * len(vertices)
    data[at] = 4
    (tmp_path / "polygon.ply").write_bytes(bytes(data) + b"\0" * 4)
    assert read_ply(tmp_path / "polygon.ply") is None


def test_reading_reports_its_progress_in_bytes(tmp_path):
    from stipple.io.base import ReadOptions
    from stipple.io.ply_format import read_ply
    from stipple.io.stl_format import read_stl

    vertices, faces = sphere_mesh(3)
    ply = write_ply(tmp_path / "s.ply", vertices, faces)
    calls = []
    read_ply(ply, ReadOptions(progress=lambda done, total: calls.append((done, total))))
    body = ply.stat().st_size - ply.read_bytes().index(b"end_header\n") - 11
    assert calls and calls[-1] == (body, body)
    import trimesh

    stl = tmp_path / "s.stl"
    stl.write_bytes(trimesh.exchange.stl.export_stl(trimesh.Trimesh(vertices, faces)))
    calls.clear()
    arrays = read_stl(stl, ReadOptions(progress=lambda done, total: calls.append((done, total))))
    assert calls[-1] == (stl.stat().st_size, stl.stat().st_size)
    reference = trimesh.load(str(stl), process=False)
    assert np.allclose(arrays.vertices[arrays.faces], reference.vertices[reference.faces])


def test_a_truncated_binary_ply_is_one_error_line(capsys, tmp_path):
    from stipple.cli import main

    vertices, faces = sphere_mesh(3)
    path = write_ply(tmp_path / "s.ply", vertices, faces)
    path.write_bytes(path.read_bytes()[:-20])
    code = main(["render", str(path), "-o", str(tmp_path / "a.png"), "--size", "32x32"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3 and len(err) == 1 and err[0].startswith("error: ")
    assert not (tmp_path / "a.png").exists()


@pytest.mark.parametrize("kind", ["ply", "stl"])
def test_a_header_announcing_more_faces_than_memory_allows_is_refused_first(capsys, tmp_path,
                                                                          kind):
    """A file that does hold what its header announces (sparse, so it costs no disk), whose
    triangles would take more memory than --max-memory: refused in one line, exit 3, before
    anything near its size is allocated."""
    from stipple.cli import main

    faces = 200_000_000
    path = tmp_path / f"huge.{kind}"
    with open(path, "wb") as stream:
        if kind == "ply":
            stream.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\n"
                         b"property float x\nproperty float y\nproperty float z\n"
                         b"element face %d\nproperty list uchar int vertex_indices\n"
                         b"end_header\n" % faces)
            stream.truncate(stream.tell() + 100_000_000 * 12 + faces * 13)
        else:
            stream.write(b"\0" * 80 + faces.to_bytes(4, "little"))
            stream.truncate(84 + 50 * faces)
    tracemalloc.start()
    try:
        code = main(["render", str(path), "-o", str(tmp_path / "a.png"), "--size", "32x32",
                     "--max-memory", "4G"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3 and len(err) == 1, err
    assert "would take" in err[0] and "--max-memory" in err[0] and "faces" in err[0]
    assert peak < 16 << 20, peak
    assert not (tmp_path / "a.png").exists()


# -- volumes by bricks -----------------------------------------------------------------------

def two_shapes(n: int = 96) -> np.ndarray:
    """A hollow ball and a solid one beside it, with noise: thin walls, occlusion, air."""
    z, y, x = (np.mgrid[:n, :n, :n].astype(np.float32) + 0.5) / n - 0.5
    shell = np.sqrt((x - 0.15) ** 2 + y ** 2 + z ** 2)
    solid = np.sqrt((x + 0.2) ** 2 + (y - 0.1) ** 2 + (z + 0.1) ** 2)
    data = (1000 * np.clip(1 - np.abs(shell - 0.25) / 0.04, 0, 1) + 800 * (solid < 0.18)
            + np.random.default_rng(1).normal(0, 20, (n, n, n)))
    return data.astype(np.float32)


def volume_picture(field, options, *, max_brick=None, **overrides):
    from stipple.render import resolve
    from stipple.volume import VolumeRenderer

    style, camera = resolve(None, Camera(size=(240, 200), up="z", view=(30.0, 20.0)),
                            **overrides)
    with VolumeRenderer(None, style, camera, options, field=field,
                        max_brick=max_brick) as renderer:
        renderer.draw()
        volume_pass = renderer.volume_pass
        bricks = (len(volume_pass.bricks), volume_pass.brick_count) if volume_pass.bricked \
            else None
        return np.asarray(renderer.read()).astype(np.float64) / 255.0, bricks


@pytest.fixture(scope="module")
def shapes_field():
    from stipple.io.volume import from_array
    from stipple.volume import prepare_field

    return prepare_field(from_array(two_shapes(), spacing=(1.0, 1.0, 1.25)))


@pytest.mark.parametrize("mode, ranges", [("iso", ["500:"]), ("dvr", ["300:=0.2"]),
                                          ("dvr", [])])
def test_a_bricked_volume_draws_what_the_whole_one_draws(shapes_field, mode, ranges):
    from stipple.volume import VolumeOptions

    options = VolumeOptions(mode=mode, ranges=ranges)
    whole, none = volume_picture(shapes_field, options)
    bricked, (uploaded, total) = volume_picture(shapes_field, options, max_brick=32)
    assert none is None and total == 64
    assert 1 < uploaded < total  # the min/max grid left the bricks of air out
    assert (whole < 1).mean() > 0.05  # there is a drawing
    assert abs(whole.mean() - bricked.mean()) < 0.01
    assert (whole != bricked).mean() < 0.002


@pytest.mark.parametrize("mode, ranges", [("iso", ["500:"]), ("dvr", ["300:=0.5"])])
def test_a_bricked_volumes_silhouettes_are_the_whole_ones(shapes_field, mode, ranges):
    from stipple.volume import VolumeOptions

    # shade 1 everywhere: the only ink is the outlines
    flat = dict(silhouettes=True, light=(0, 0, 1), ambient=1.0, diffuse=0.0)
    options = VolumeOptions(mode=mode, ranges=ranges)
    whole, _ = volume_picture(shapes_field, options, **flat)
    bricked, bricks = volume_picture(shapes_field, options, max_brick=32, **flat)
    lines, bricked_lines = whole < 0.5, bricked < 0.5
    assert bricks is not None and lines.sum() > 300
    overlap = (lines & bricked_lines).sum()
    assert overlap >= 0.95 * lines.sum() and overlap >= 0.95 * bricked_lines.sum()


def test_a_volume_beyond_the_drivers_3d_size_is_bricked_not_downsampled(monkeypatch, capsys,
                                                                        tmp_path):
    import dataclasses
    import warnings

    from stipple.cli import main
    from stipple.gpu import context
    from stipple.volume import VolumeWarning, render_volume

    path = tmp_path / "shapes.npy"
    np.save(path, two_shapes(72))
    common = dict(ranges=["500:"], size=(160, 120), progress=False)
    full = np.asarray(render_volume(str(path), **common))
    real = context.capabilities()
    monkeypatch.setattr(context, "capabilities",
                        lambda: dataclasses.replace(real, max_3d_texture_size=40))
    from stipple.passes import volume_pass

    grids = []
    made = volume_pass.brick_grid
    monkeypatch.setattr(volume_pass, "brick_grid",
                        lambda *args: grids.append(made(*args)) or grids[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("error", VolumeWarning)
        bricked = np.asarray(render_volume(str(path), **common))
    assert len(grids) == 1 and len(grids[0]) == 27  # 72 voxels a side in bricks of 32
    assert all(max(brick.tex_dims) <= 40 for brick in grids[0])
    assert (full != bricked).mean() < 0.002
    # --downsample keeps the old way: averaged down to fit, with a warning
    out = tmp_path / "small.png"
    assert main(["volume", str(path), "-o", str(out), "--range", "500:", "--size", "160x120",
                 "--downsample"]) == 0
    err = capsys.readouterr().err
    assert "downsampled to 36x36x36" in err
    small = np.asarray(__import__("PIL.Image", fromlist=["Image"]).open(out))
    assert (small != full).mean() > 0.05  # a coarser drawing


def test_a_texture_the_driver_refuses_is_drawn_by_bricks(monkeypatch, shapes_field):
    from stipple.passes import volume_pass
    from stipple.volume import VolumeOptions

    options = VolumeOptions(mode="iso", ranges=["500:"])
    whole, _ = volume_picture(shapes_field, options)
    made = volume_pass.VolumePass._texture
    dims = shapes_field.dims
    # the driver's GL_OUT_OF_MEMORY for a texture of the whole volume
    monkeypatch.setattr(volume_pass.VolumePass, "_texture",
                        lambda self, size: None if tuple(size) == dims else made(self, size))
    refused, bricks = volume_picture(shapes_field, options)
    assert bricks is not None
    assert (whole != refused).mean() < 0.002


def test_preparing_a_volume_makes_no_copy_of_it(monkeypatch):
    from stipple.io.volume import from_array
    from stipple.volume import field as field_module

    monkeypatch.setattr(field_module, "SLAB_VOXELS", 1 << 18)
    data = np.random.default_rng(0).normal(0, 300, (128, 256, 256)).astype(np.int16)
    tracemalloc.start()
    try:
        prepared = field_module.prepare_field(from_array(data))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert prepared.data is data or np.shares_memory(prepared.data, data)
    # a slab of bricks at a time (ten planes here): a copy of the texels alone would be 1.0
    assert peak < 0.5 * data.nbytes, peak / data.nbytes
    texels = field_module.texels_of(data, prepared.value_lo, prepared.value_hi)
    lo, hi = field_module.brick_min_max(texels)
    assert np.array_equal(lo, prepared.brick_min) and np.array_equal(hi, prepared.brick_max)
    assert np.array_equal(prepared.histogram, np.bincount(texels.ravel(), minlength=65536))


def test_a_blurred_region_is_that_region_of_the_whole_blur(shapes_field):
    whole = shapes_field.smoothed(1.0)
    region = shapes_field.smoothed_region(1.0, (10, 40, 70), (50, 96, 96))
    shapes_field._cache.pop(("smoothed", 1.0))
    fresh = shapes_field.smoothed_region(1.0, (10, 40, 70), (50, 96, 96))
    assert np.array_equal(fresh, whole[70:96, 40:96, 10:50])
    assert np.array_equal(region, fresh)


def test_the_ray_state_copy_compiles_for_desktop_and_webgl2(tmp_path):
    assert_compiles_for_desktop_and_webgl2("volume/ray_state_copy.glsl", tmp_path)


# -- the scale bench -------------------------------------------------------------------------

def test_the_scale_bench_measures_a_small_scan_and_volume_in_fresh_processes():
    """The scale case at a small size: the frames of the mesh from arrays (nothing uploaded
    after the first), the memory it added over its raw arrays (at least the driver's copies of
    the positions, normals and triangles it made), the volume in both modes drawn whole at full
    resolution, and each target judged on the figure reported beside it."""
    from stipple.bench import SCALE_TARGETS, bench_scale

    result = bench_scale("scale", (96, 72), subdivisions=6, volume_shape=(24, 40, 48))
    mesh = result["mesh_run"]
    assert mesh["triangles"] == 2 * 20 * 4 ** 6 and mesh["vertices"] == 2 * (10 * 4 ** 6 + 2)
    assert mesh["raw_bytes"] == mesh["triangles"] * 12 + mesh["vertices"] * 12
    assert mesh["uploads_after_first_frame"] == 0
    assert mesh["first_frame_s"] >= mesh["load_s"] + mesh["upload_s"] - 0.002
    assert len(mesh["later_frames_s"]) == 5 and all(t > 0 for t in mesh["later_frames_s"])
    assert mesh["peak_added_bytes"] > mesh["vertices"] * 24 + mesh["triangles"] * 12
    assert mesh["memory_ratio"] == pytest.approx(mesh["peak_added_bytes"] / mesh["raw_bytes"],
                                                 abs=1e-3)
    assert [run["mode"] for run in result["volume_runs"]] == ["iso", "dvr"]
    for run in result["volume_runs"]:
        assert run["voxels"] == "48x40x24 int16" and run["raw_bytes"] == 48 * 40 * 24 * 2
        assert run["downsampled"] == [1, 1, 1] and run["bricked"] is False
        assert run["later_frame_s"] > 0 and run["peak_added_bytes"] > 0
    met = result["met"]
    assert met["first_frame_s"] == (mesh["first_frame_s"] <= SCALE_TARGETS["first_frame_s"])
    assert met["mesh_memory_ratio"] == (mesh["memory_ratio"] <= 3.0)
    assert set(met) == {"first_frame_s", "later_frame_s", "mesh_memory_ratio",
                        "volume_iso_memory_ratio", "volume_dvr_memory_ratio"}


def test_a_scale_run_the_memory_cannot_hold_is_reported_skipped(capsys, monkeypatch):
    """With 64 MiB available the 50-million-triangle case is not attempted: the JSON says why,
    its one target (it renders) is missed, and the command succeeds."""
    import json

    from stipple import limits
    from stipple.cli import main

    monkeypatch.setattr(limits, "available_memory", lambda: 64 << 20)
    assert main(["bench", "--case", "scale50", "--size", "64x48", "--quiet"]) == 0
    (case,) = json.loads(capsys.readouterr().out)["cases"]
    assert case["mesh_run"]["skipped"].startswith("needs about ")
    assert "0.1 GiB available" in case["mesh_run"]["skipped"]
    assert case["met"] == {"renders": False} and "volume_runs" not in case
