"""Volume stippling measured on the pictures (paper section 3.4): an iso surface has a mesh's
tone, ranges decide what carries stipples, dvr opacity becomes ink, voxel spacing keeps the
shape, LPS orientation is honoured, and bad input through ``stipple volume`` is one line on
stderr with no file written. Renders are small, on whatever EGL driver there is (llvmpipe)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from PIL import Image

import stipple
from conftest import PAPER, assert_compiles_for_desktop_and_webgl2, run_cli
from stipple.errors import InputError, UsageError
from stipple.io.volume import Volume, from_array
from stipple.volume import (VolumeOptions, VolumeRenderer, VolumeWarning, prepare_field,
                            render_volume, resolve_mapping)

ORTHO = dict(projection="ortho", progress=False)


def ball(n: int = 64, radius: float = 0.36, value: float = 1000.0, centre=None,
         background: float = 0.0) -> np.ndarray:
    """A solid ball as a [z, y, x] float32 array with a soft edge two voxels wide, so
    trilinear sampling sees a smooth field (as a CT does)."""
    z, y, x = np.mgrid[:n, :n, :n].astype(np.float32)
    c = np.array(centre if centre is not None else [(n - 1) / 2] * 3, dtype=np.float32)
    r = np.sqrt((x - c[0]) ** 2 + (y - c[1]) ** 2 + (z - c[2]) ** 2)
    inside = np.clip((radius * n - r) / 2.0 + 0.5, 0.0, 1.0)
    return (background + inside * (value - background)).astype(np.float32)


def rgba(image) -> tuple[np.ndarray, np.ndarray]:
    pixels = np.asarray(image)
    return pixels[..., 0].astype(np.float64) / 255.0, pixels[..., 1] > 0


def interior(mask: np.ndarray, margin: int = 3) -> np.ndarray:
    from scipy import ndimage
    return ndimage.binary_erosion(mask, iterations=margin)


def extent(mask: np.ndarray) -> tuple[int, int]:
    """Width and height in pixels of the covered part of the picture."""
    ys, xs = np.nonzero(mask)
    return int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


def aspect(mask: np.ndarray) -> float:
    width, height = extent(mask)
    return width / height


# -- tone: an iso surface is shaded and stippled like a mesh ---------------------------------

@pytest.mark.parametrize("overrides", [{}, {"gamma": 2.0}, {"style": "three-tone"}],
                         ids=["linear", "gamma-2", "three-tone"])
def test_iso_sphere_matches_the_surface_renderers_tone(overrides):
    import trimesh

    overrides = dict(overrides)
    style = overrides.pop("style", None)
    common = dict(size=(320, 320), transparent=True, projection="ortho", **overrides)
    sphere = trimesh.creation.icosphere(subdivisions=5)
    mesh_paper, mesh_mask = rgba(stipple.render((sphere.vertices, sphere.faces), style,
                                                **common))
    vol_paper, vol_mask = rgba(render_volume(ball(96), style, iso=500.0, smooth=0.0,
                                             progress=False, **common))
    mesh_tone = mesh_paper[interior(mesh_mask)].mean()
    vol_tone = vol_paper[interior(vol_mask)].mean()
    assert abs(vol_tone - mesh_tone) <= 0.03, (vol_tone, mesh_tone)
    # and both are round discs of about the frame's size
    w, h = extent(vol_mask)
    assert abs(w - h) <= 3 and w > 200


def test_iso_shade_follows_the_light_like_a_surface():
    # Lit from the viewer, the disc's centre is lighter than its rim, as on a mesh sphere.
    paper, mask = rgba(render_volume(ball(64), iso=500.0, light=(0, 0, 1), size=(256, 256),
                                     transparent=True, **ORTHO))
    ys, xs = np.nonzero(mask)
    cy, cx = ys.mean(), xs.mean()
    r = np.hypot(ys - cy, xs - cx) / (0.5 * extent(mask)[0])
    centre = paper[ys[r < 0.4], xs[r < 0.4]].mean()
    rim = paper[ys[(r > 0.8) & (r < 0.95)], xs[(r > 0.8) & (r < 0.95)]].mean()
    assert centre > rim + 0.2


def test_dots_are_black_and_white_and_deterministic():
    a = np.asarray(render_volume(ball(48), iso=500.0, size=(160, 160), **ORTHO))
    b = np.asarray(render_volume(ball(48), iso=500.0, size=(160, 160), **ORTHO))
    assert np.array_equal(a, b)
    assert set(np.unique(a)) <= {0, 255}
    assert (a == 0).mean() > 0.05


# -- ranges: what lies outside them leaves no stipples ---------------------------------------

def two_balls(with_faint: bool) -> np.ndarray:
    """A dense ball (1000) and, far from it, a faint one (100) that may be left out."""
    n = 96
    dense = ball(n, radius=0.2, value=1000.0, centre=(70, 48, 48))
    if not with_faint:
        return dense
    faint = ball(n, radius=0.2, value=100.0, centre=(22, 48, 48))
    return np.maximum(dense, faint)


@pytest.mark.parametrize("mode", ["iso", "dvr"])
def test_values_outside_the_ranges_leave_no_stipples(mode):
    view = dict(size=(240, 160), up="y", mode=mode, **ORTHO)
    with_faint = np.asarray(render_volume(two_balls(True), ranges=["500:2000"], **view))
    without = np.asarray(render_volume(two_balls(False), ranges=["500:2000"], **view))
    # the faint ball's voxels are outside the range: the picture is as if it were not there
    assert np.array_equal(with_faint, without)
    assert (with_faint < 255).mean() > 0.02
    # a range that holds the faint ball draws it: two balls side by side, twice as wide as high
    both = np.asarray(render_volume(two_balls(True), ranges=["50:2000"], **view))
    assert aspect(both < 255) > 1.8 and aspect(without < 255) < 1.2


def test_two_ranges_draw_both_and_a_gap_between_them_draws_neither():
    view = dict(size=(240, 160), up="y", **ORTHO)
    data = two_balls(True)
    both = np.asarray(render_volume(data, ranges=["50:200", "800:"], **view))
    assert aspect(both < 255) > 1.8
    assert aspect(np.asarray(render_volume(data, ranges=["800:"], **view)) < 255) < 1.2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VolumeWarning)
        empty = np.asarray(render_volume(data, ranges=["1500:3000"], **view))
    assert (empty == 255).all()


def test_an_empty_range_warns_and_draws_white_paper():
    with pytest.warns(VolumeWarning, match="no voxel value lies in the chosen ranges"):
        picture = np.asarray(render_volume(ball(32), ranges=["5000:6000"], size=(64, 64),
                                           **ORTHO))
    assert (picture == 255).all()


# -- dvr: more opacity, more ink -------------------------------------------------------------

def test_dvr_denser_range_gives_more_ink():
    data = ball(64, radius=0.4)
    inks = []
    for alpha in (0.002, 0.01, 0.05, 1.0):
        picture = np.asarray(render_volume(data, mode="dvr", ranges=[f"500:={alpha}"],
                                           size=(200, 200), **ORTHO))
        inks.append((picture < 128).mean())
    assert inks[0] * 1.5 < inks[1] and inks[1] * 1.2 < inks[2], inks
    assert inks[3] > 0.1 and inks[3] > inks[0] * 3, inks


def test_dvr_ramp_makes_denser_material_darker():
    # Without ranges, opacity ramps from the window's middle (0) to its top (1000): the denser
    # of two equal balls is the darker.
    n = 96
    data = np.maximum(ball(n, radius=0.2, value=400.0, centre=(22, 48, 48)),
                      ball(n, radius=0.2, value=1000.0, centre=(70, 48, 48)))
    paper, mask = rgba(render_volume(data, mode="dvr", window=(-1000, 1000), opacity=0.01,
                                     size=(240, 160), up="y", transparent=True, **ORTHO))
    left, right = paper[:, :120], paper[:, 120:]
    assert (1 - right).sum() > 1.5 * (1 - left).sum() > 0


def test_dvr_at_full_opacity_looks_like_the_iso_surface():
    data = ball(64)
    common = dict(size=(200, 200), transparent=True, smooth=0.0, **ORTHO)
    iso_paper, iso_mask = rgba(render_volume(data, ranges=["500:"], **common))
    dvr_paper, dvr_mask = rgba(render_volume(data, mode="dvr", ranges=["500:=1"], **common))
    assert abs(iso_paper[interior(iso_mask)].mean() - dvr_paper[interior(dvr_mask)].mean()) < 0.05
    assert abs(int(iso_mask.sum()) - int(dvr_mask.sum())) < 0.03 * iso_mask.sum()


def test_dvr_composite_gives_greys():
    # --composite stipples every sample along the ray with the texel test: texel dots only
    picture = np.asarray(render_volume(ball(48), mode="dvr", ranges=["300:=0.1"],
                                       composite=True, size=(128, 128), **ORTHO, **PAPER))
    assert len(np.unique(picture)) > 10


# -- geometry: spacing, orientation, large volumes -------------------------------------------

@pytest.mark.parametrize("spacing, up, expected", [
    ((1.0, 1.0, 2.0), "z", 2.0),   # z is twice as long: a tall ellipsoid under --up z
    ((2.0, 1.0, 1.0), "z", 0.5),   # x twice as long: a wide one
    ((1.0, 2.0, 1.0), "y", 2.0),   # y up, y long
])
def test_anisotropic_spacing_keeps_the_physical_shape(spacing, up, expected):
    image = render_volume(ball(48, radius=0.4), iso=500.0, spacing=spacing, up=up,
                          size=(240, 240), transparent=True, **ORTHO)
    width, height = extent(rgba(image)[1])
    assert height / width == pytest.approx(expected, rel=0.05)


def test_lps_direction_is_honoured():
    # A marker at high x: with the identity it is on the patient's left, which a view from the
    # front (the default) shows on the right; a flipped x axis (as NIfTI's RAS read into LPS)
    # puts it on the other side.
    data = ball(48, radius=0.3)
    data[20:28, 20:28, 40:46] = 1000.0
    common = dict(iso=500.0, size=(200, 200), transparent=True, **ORTHO)
    plain = rgba(render_volume(Volume(data, (1.0, 1.0, 1.0)), **common))[1]
    flipped = rgba(render_volume(Volume(data, (1.0, 1.0, 1.0), direction=np.diag([-1.0, 1, 1])),
                                 **common))[1]
    assert plain.any() and flipped.any()
    assert not np.array_equal(plain, flipped)
    assert (np.abs(plain.astype(int) - flipped[:, ::-1].astype(int)).sum()
            < 0.02 * plain.sum())


def test_volumes_beyond_the_3d_texture_size_are_downsampled_with_a_warning():
    data = ball(64)
    with pytest.warns(VolumeWarning, match="downsampled to 32x32x32"):
        field = prepare_field(from_array(data, (1.0, 1.0, 2.0)), max_size=32)
    assert field.dims == (32, 32, 32)
    assert field.spacing == pytest.approx((2.0, 2.0, 4.0))
    full = prepare_field(from_array(data, (1.0, 1.0, 2.0)))
    assert np.allclose(field.tex_to_object, full.tex_to_object)
    from stipple.render import resolve

    style, camera = resolve(None, stipple.Camera(up="z", size=(160, 160), projection="ortho"),
                            transparent=True)
    renderer = VolumeRenderer(None, style, camera, VolumeOptions(iso=500.0), field=field)
    try:
        renderer.draw()
        width, height = extent(rgba(renderer.read())[1])
    finally:
        renderer.release()
    assert height / width == pytest.approx(2.0, rel=0.06)


def test_a_16_bit_volume_keeps_its_values():
    ramp = np.tile(np.arange(0, 2000, 2000 / 64, dtype=np.float32), (64, 64, 1)).astype(np.int16)
    field = prepare_field(from_array(ramp))
    assert field.value_lo == ramp.min() and field.value_hi == ramp.max()
    back = field.to_value(field.texels.astype(np.float64) / 65535)
    assert np.abs(back - ramp).max() < 0.02


# -- the machinery gives the same picture however it is run ----------------------------------

@pytest.mark.parametrize("mode", ["iso", "dvr"])
def test_empty_space_skipping_does_not_change_the_picture(mode):
    from stipple.render import resolve

    data = two_balls(True) + np.random.default_rng(1).normal(0, 5, (96, 96, 96)).astype("f4")
    style, camera = resolve(None, stipple.Camera(size=(200, 160), up="y"))
    pictures = []
    for skip in (True, False):
        renderer = VolumeRenderer(data, style, camera, VolumeOptions(mode=mode,
                                                                     ranges=["500:"]),
                                  skip_empty=skip)
        try:
            renderer.draw()
            pictures.append(np.asarray(renderer.read()))
        finally:
            renderer.release()
    differing = (pictures[0] != pictures[1]).mean()
    assert differing < 0.002, differing


def test_drawing_in_bands_for_progress_gives_the_same_picture():
    from stipple.render import resolve

    style, camera = resolve(None, stipple.Camera(size=(150, 130)))
    renderer = VolumeRenderer(ball(48), style, camera, VolumeOptions(iso=500.0))
    calls = []
    try:
        renderer.draw()
        whole = np.asarray(renderer.read())
        renderer.volume_pass.progress = lambda done, total: calls.append((done, total))
        renderer.draw()
        banded = np.asarray(renderer.read())
    finally:
        renderer.release()
    assert np.array_equal(whole, banded)
    assert calls and calls[-1][0] == calls[-1][1]


def test_silhouettes_apply_to_volumes():
    common = dict(iso=500.0, size=(200, 200), light=(0, 0, 1), ambient=1.0, diffuse=0.0,
                  **ORTHO)
    bare = np.asarray(render_volume(ball(48), **common))
    outlined = np.asarray(render_volume(ball(48), silhouettes=True, **common))
    assert (bare == 0).sum() == 0  # shade 1 everywhere: no dots
    assert (outlined < 128).sum() > 200  # the outline


def _sample_shading() -> bool:
    from stipple.gpu.context import capabilities, per_sample_shading_available
    return per_sample_shading_available() and capabilities().max_samples >= 4


@pytest.mark.parametrize("aa", ["ssaa:2", pytest.param("msaa:4", marks=pytest.mark.skipif(
    not _sample_shading(), reason="the driver cannot shade per sample (msaa is refused)")),
    "tangent:8", "analytic"])
def test_anti_aliasing_applies_to_volumes_and_keeps_the_tone(aa):
    # the anti-aliasing modes of the paper's texel dots (tangent:N and msaa:K are theirs alone)
    common = dict(iso=500.0, size=(160, 160), transparent=True, **ORTHO, **PAPER)
    sharp_paper, sharp_mask = rgba(render_volume(ball(48), **common))
    soft_paper, soft_mask = rgba(render_volume(ball(48), aa=aa, **common))
    assert soft_paper.shape == sharp_paper.shape
    assert len(np.unique(np.round(soft_paper[interior(soft_mask)], 3))) > 3  # grey dot edges
    assert abs(soft_paper[interior(soft_mask)].mean()
               - sharp_paper[interior(sharp_mask)].mean()) < 0.03


# -- the scalar mapping's defaults -----------------------------------------------------------

def test_defaults_of_window_and_iso():
    data = np.linspace(0, 1000, 32 ** 3, dtype=np.float32).reshape(32, 32, 32)
    field = prepare_field(from_array(data))
    mapping = resolve_mapping(VolumeOptions(), field)
    assert mapping.window == pytest.approx((10.0, 990.0), abs=1.0)
    assert mapping.iso == pytest.approx(500.0, abs=1.0)
    ranged = resolve_mapping(VolumeOptions(ranges=["300:700", "800:"]), field)
    assert ranged.iso is None and ranged.texel_ranges(field)[0][0] == pytest.approx(0.3)
    assert resolve_mapping(VolumeOptions(mode="dvr", ranges=["300:700=0.8", "800:"]),
                           field).ranges == ((300.0, 700.0, 0.8), (800.0, float("inf"), 0.3))
    assert resolve_mapping(VolumeOptions(mode="dvr"), field).ramp == pytest.approx(
        (500.0, 990.0), abs=1.0)
    with pytest.raises(UsageError, match="outside every --range"):
        resolve_mapping(VolumeOptions(iso=100.0, ranges=["300:700"]), field)


@pytest.mark.parametrize("kwargs, message", [
    ({"mode": "mip"}, "--mode must be one of"),
    ({"ranges": ["5:1"]}, "LO < HI"),
    ({"ranges": ["a:b"]}, "LO:HI"),
    ({"ranges": ["1:2=1.5"]}, "opacity"),
    ({"window": "1:"}, "--window must be LO:HI"),
    ({"step": 0}, "--step"),
    ({"mode": "dvr", "bogus": 1}, "unknown parameter 'bogus'"),
])
def test_bad_options_are_usage_errors(kwargs, message):
    with pytest.raises(UsageError, match=message):
        render_volume(ball(16), size=(32, 32), **kwargs)


def test_api_takes_a_path_an_array_and_a_volume(tmp_path):
    data = ball(32)
    path = tmp_path / "ball.npy"
    np.save(path, data)
    common = dict(iso=500.0, size=(96, 96), progress=False)
    from_path = np.asarray(stipple.render_volume(path, **common))
    from_arr = np.asarray(stipple.render_volume(data, **common))
    from_vol = np.asarray(stipple.render_volume(from_array(data), **common))
    assert np.array_equal(from_path, from_arr) and np.array_equal(from_arr, from_vol)
    with pytest.raises(InputError):
        stipple.render_volume({"not": "a volume"})


# -- the command line ------------------------------------------------------------------------


def test_cli_volume_writes_the_picture_the_api_draws(capsys, tmp_path):
    data = ball(32)
    source = tmp_path / "ball.npy"
    np.save(source, data)
    out = tmp_path / "ball.png"
    code, stdout, err = run_cli(capsys, "volume", source, "-o", out, "--size", "120x90",
                                "--mode", "dvr", "--range", "200:600=0.1", "--range",
                                "600:=0.9", "--spacing", "1,1,1.5", "--view", "20,10")
    assert code == 0 and err == "" and stdout.strip() == str(out)
    expected = np.asarray(render_volume(data, mode="dvr", ranges=["200:600=0.1", "600:=0.9"],
                                        spacing=(1, 1, 1.5), view=(20, 10), size=(120, 90),
                                        progress=False))
    assert np.array_equal(np.asarray(Image.open(out)), expected)


def test_cli_reads_raw_with_shape_dtype_and_endian(capsys, tmp_path):
    data = (ball(24) * 10).astype(">i2")
    raw = tmp_path / "ball.raw"
    raw.write_bytes(data.tobytes())
    out = tmp_path / "raw.png"
    code, _, err = run_cli(capsys, "volume", raw, "-o", out, "--shape", "24,24,24", "--dtype",
                           "int16", "--endian", "big", "--iso", "5000", "--size", "64x64")
    assert code == 0, err
    assert (np.asarray(Image.open(out)) < 255).any()


@pytest.fixture
def bad_inputs(tmp_path):
    raw = tmp_path / "short.raw"
    raw.write_bytes(b"\0" * 1000)
    raw_ok = tmp_path / "ok.raw"
    raw_ok.write_bytes(bytes(range(250)) * 4)
    constant = tmp_path / "constant.npy"
    np.save(constant, np.zeros((8, 8, 8), np.float32))
    nans = tmp_path / "nans.npy"
    array = ball(8)
    array[2, 2, 2] = np.nan
    np.save(nans, array)
    empty = tmp_path / "empty.npy"
    np.save(empty, np.zeros((0, 8, 8), np.float32))
    flat = tmp_path / "flat.npy"
    np.save(flat, np.zeros((8, 8), np.float32))
    folder = tmp_path / "no-dicom"
    folder.mkdir()
    (folder / "notes.txt").write_text("no slices here")
    good = tmp_path / "good.npy"
    np.save(good, ball(16))
    return {"raw": raw, "raw_ok": raw_ok, "constant": constant, "nans": nans, "empty": empty, "flat": flat,
            "folder": folder, "good": good, "tmp": tmp_path}


@pytest.mark.parametrize("case, extra, exit_code, message", [
    ("raw", ["--shape", "16,16,16", "--dtype", "int16"], 3, "truncated"),
    ("raw_ok", ["--shape", "10,10,10", "--dtype", "uint8"], 0, None),
    ("raw", ["--shape", "10,10,10", "--dtype", "complex64"], 2, "unknown voxel type"),
    ("raw", ["--shape", "10,10"], 2, "--shape"),
    ("raw", [], 2, "--shape"),
    ("constant", [], 3, "nothing to draw"),
    ("nans", [], 3, "NaN"),
    ("empty", [], 3, "empty"),
    ("flat", [], 3, "not a 3D volume"),
    ("folder", [], 3, "no DICOM image slices"),
    ("good", ["--range", "-1000:-500", "--iso", "-700", "--window", "-1000:1000"], 0, None),
    ("good", ["--range", "5:1"], 2, "LO < HI"),
    ("good", ["--range", "x"], 2, "LO:HI"),
    ("good", ["--mode", "mip"], 2, "--mode"),
    ("good", ["--iso", "10", "--range", "500:"], 2, "outside every --range"),
    ("good", ["--window", "3"], 2, "--window"),
    ("good", ["--spacing", "1,0,1"], 2, "--spacing"),
    ("good", ["--spacing", "1,1"], 2, "--spacing"),
    ("good", ["--shape", "16,16,16"], 2, "raw"),
    ("good", ["--size", "0x10"], 2, "--size"),
    ("good", ["--bogus"], 2, "bogus"),
])
def test_cli_bad_input_is_one_line_and_writes_nothing(capsys, bad_inputs, case, extra,
                                                     exit_code, message):
    source = bad_inputs[case]
    new = bad_inputs["tmp"] / "new.png"
    old = bad_inputs["tmp"] / "old.png"
    old.write_bytes(b"keep me")
    for out in (new, old):
        code, stdout, err = run_cli(capsys, "volume", source, "-o", out, "--size", "48x48",
                                    *extra)
        assert code == exit_code, err
        if exit_code == 0:
            continue
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err
        assert "Traceback" not in err and stdout == ""
    if exit_code:
        assert not new.exists()
        assert old.read_bytes() == b"keep me"
    assert not list(bad_inputs["tmp"].glob(".*.part"))


def test_cli_checks_the_output_before_rendering(capsys, tmp_path):
    source = tmp_path / "ball.npy"
    np.save(source, ball(16))
    code, _, err = run_cli(capsys, "volume", source, "-o", tmp_path / "missing" / "a.png")
    assert code == 5 and err.startswith("error: ")
    code, _, err = run_cli(capsys, "volume", source, "-o", tmp_path / "a.gif")
    assert code == 2 and "unknown image format" in err
    code, _, err = run_cli(capsys, "volume", tmp_path / "nothing.nrrd", "-o", tmp_path / "a.png")
    assert code == 3 and "no such file" in err


def test_cli_prints_warnings_as_one_line(capsys, tmp_path):
    source = tmp_path / "ball.npy"
    np.save(source, ball(16))
    out = tmp_path / "a.png"
    code, _, err = run_cli(capsys, "volume", source, "-o", out, "--range", "5000:",
                           "--size", "32x32")
    assert code == 0 and out.exists()
    assert err.startswith("warning: ") and len(err.strip().splitlines()) == 1


def write_dicom_folder(folder, stored_zyx: np.ndarray, series_uid: str,
                       spacing=(0.8, 0.8, 1.6)) -> None:
    """A minimal CT series, one file per z slice, axial (identity orientation), HU = stored -
    1024."""
    from pydicom.dataset import FileDataset, FileMetaDataset
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

    folder.mkdir(parents=True, exist_ok=True)
    for z, pixels in enumerate(stored_zyx):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CTImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = FileDataset("slice", {}, file_meta=meta, preamble=b"\0" * 128)
        ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
        ds.Modality, ds.StudyInstanceUID, ds.SeriesInstanceUID = "CT", "1.2.3.4", series_uid
        ds.InstanceNumber = z + 1
        ds.ImagePositionPatient = [0.0, 0.0, float(z * spacing[2])]
        ds.ImageOrientationPatient = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        ds.PixelSpacing = [spacing[1], spacing[0]]
        ds.SliceThickness = spacing[2]
        ds.RescaleSlope, ds.RescaleIntercept = 1.0, -1024.0
        ds.Rows, ds.Columns = pixels.shape
        ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
        ds.PixelData = np.ascontiguousarray(pixels, dtype="<u2").tobytes()
        ds.save_as(folder / f"{series_uid[-3:]}-{z:03d}.dcm", enforce_file_format=True)


def test_cli_draws_a_dicom_series_in_hounsfield_units_with_its_spacing(capsys, tmp_path):
    stored = (ball(32, radius=0.4, value=1000.0, background=-1000.0) + 1024).astype(np.uint16)
    folder = tmp_path / "ct"
    write_dicom_folder(folder, stored, "1.2.3.100")
    out = tmp_path / "ct.png"
    code, _, err = run_cli(capsys, "volume", folder, "-o", out, "--range", "0:", "--size",
                           "200x200", "--projection", "ortho", "--transparent")
    assert code == 0, err
    width, height = extent(np.asarray(Image.open(out))[..., 1] > 0)
    assert height / width == pytest.approx(2.0, rel=0.06)  # 1.6 mm slices, 0.8 mm pixels
    # a second series in the folder: one error line, until --series picks one
    write_dicom_folder(folder, stored[:6], "1.2.3.200")
    again = tmp_path / "again.png"
    code, _, err = run_cli(capsys, "volume", folder, "-o", again, "--range", "0:")
    assert code != 0 and len(err.strip().splitlines()) == 1 and err.startswith("error: ")
    assert "1.2.3.100" in err and not again.exists()
    code, _, err = run_cli(capsys, "volume", folder, "-o", again, "--range", "0:", "--series",
                           "1.2.3.100", "--size", "200x200", "--projection", "ortho",
                           "--transparent")
    assert code == 0, err
    assert np.array_equal(np.asarray(Image.open(again)), np.asarray(Image.open(out)))


VOLUME_VARIANTS = [
    {"ISO_MODE": True},
    {"ISO_MODE": True, "SMOOTH_NORMALS": True, "AA_ANALYTIC": True, "TONE_THREE": True},
    {"DVR_MODE": True},
    {"DVR_MODE": True, "DVR_RAMP": True, "GAMMA_LIGHTING": True},
    {"DVR_MODE": True, "COMPOSITE": True, "SMOOTH_NORMALS": True, "AA_TANGENT": True,
     "AA_SAMPLES": 8},
    # drawn by texture bricks: a brick's pass and the pass that finishes the pixels
    {"ISO_MODE": True, "SMOOTH_NORMALS": True, "BRICKED": True, "BRICK_PASS": True},
    {"ISO_MODE": True, "BRICKED": True, "BRICK_RESOLVE": True, "AA_ANALYTIC": True},
    {"DVR_MODE": True, "COMPOSITE": True, "BRICKED": True, "BRICK_PASS": True},
    {"DVR_MODE": True, "DVR_RAMP": True, "BRICKED": True, "BRICK_RESOLVE": True,
     "AA_TANGENT": True, "AA_SAMPLES": 8},
]


@pytest.mark.parametrize("defines", VOLUME_VARIANTS)
def test_volume_shader_compiles_for_desktop_and_webgl2(defines, tmp_path):
    from stipple.passes.volume_pass import MAX_RANGES

    defines = dict(defines, MAX_RANGES=MAX_RANGES)  # the loader's define (volume_defines)
    assert_compiles_for_desktop_and_webgl2("volume/raycast.glsl", tmp_path, defines)
