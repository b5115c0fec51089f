"""Volume loaders: every format round-trips through the library that writes it, and bad input
fails with a one-line error that names the file and the problem.

The test volume is 5 x 6 x 7 voxels (x, y, z) of distinct values, so a swapped or flipped axis
changes the data; its geometry is oblique with a different voxel size per axis, so a swapped
row/column in a direction matrix or a spacing applied to the wrong axis changes positions.
"""

from __future__ import annotations

import gzip
import random
from pathlib import Path

import nibabel
import nrrd
import numpy as np
import pydicom
import pytest
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

from stipple.errors import InputError, UsageError
from stipple.io.volume import Volume, from_array, list_dicom_series, load_volume

SAMPLE_DATA = Path(__file__).resolve().parents[1] / "src" / "stipple" / "data"  # built-in samples

NX, NY, NZ = 5, 6, 7
SPACING = (0.5, 0.75, 1.25)
ORIGIN = (-10.0, 20.0, 30.0)


def _rotation(z_degrees: float, x_degrees: float) -> np.ndarray:
    a, b = np.radians(z_degrees), np.radians(x_degrees)
    about_z = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    about_x = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return about_x @ about_z


# A proper rotation, so its third column is the cross product of the first two, as DICOM's
# slice normal is.
DIRECTION = _rotation(30.0, 10.0)


def distinct_volume(dtype: type = np.int16) -> np.ndarray:
    """[z, y, x] array where every voxel holds a different value."""
    return (np.arange(NX * NY * NZ).reshape(NZ, NY, NX) * 3 + 7).astype(dtype)


def lps_position(volume: Volume, x: int, y: int, z: int) -> np.ndarray:
    """Where a voxel lies in LPS mm, worked out from the documented meaning of the fields."""
    steps = np.asarray(volume.spacing) * np.array([x, y, z], dtype=float)
    return np.asarray(volume.origin) + np.asarray(volume.direction) @ steps


def assert_geometry(volume: Volume, spacing=SPACING, origin=ORIGIN, direction=DIRECTION) -> None:
    np.testing.assert_allclose(volume.spacing, spacing, rtol=1e-6)
    np.testing.assert_allclose(volume.origin, origin, atol=1e-5)
    np.testing.assert_allclose(volume.direction, direction, atol=1e-6)


def assert_one_line_error(info: pytest.ExceptionInfo, path: Path | str, *words: str) -> None:
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for word in words:
        assert word.lower() in message.lower(), f"{word!r} not in {message!r}"


# --- writers, each using the library that reads the format ---------------------------------


def write_nrrd_lps(path: Path, data: np.ndarray) -> None:
    header = {
        "space": "left-posterior-superior",
        # pynrrd wants one row per axis (x, y, z): the step in space of that index.
        "space directions": (DIRECTION * SPACING).T,
        "space origin": np.array(ORIGIN),
    }
    nrrd.write(str(path), data, header, index_order="C")


def lps_to_ras_affine() -> np.ndarray:
    affine = np.eye(4)
    affine[:3, :3] = DIRECTION * SPACING
    affine[:3, 3] = ORIGIN
    return np.diag([-1.0, -1.0, 1.0, 1.0]) @ affine


def write_nifti(path: Path, data_zyx: np.ndarray, extra_axes: tuple[int, ...] = ()) -> None:
    data_xyz = data_zyx.transpose(2, 1, 0)
    if extra_axes:
        data_xyz = np.broadcast_to(data_xyz[..., None], data_xyz.shape + extra_axes).copy()
    nibabel.save(nibabel.Nifti1Image(data_xyz, lps_to_ras_affine()), str(path))


def dicom_slice(
    pixels: np.ndarray,
    *,
    series_uid: str,
    description: str = "test series",
    position: np.ndarray | None,
    orientation: np.ndarray | None,
    instance_number: int,
    slope: float = 1.0,
    intercept: float = 0.0,
) -> FileDataset:
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CTImageStorage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    dataset = FileDataset("slice", {}, file_meta=meta, preamble=b"\0" * 128)
    dataset.SOPClassUID = CTImageStorage
    dataset.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    dataset.Modality = "CT"
    dataset.StudyInstanceUID = "1.2.3.4"
    dataset.SeriesInstanceUID = series_uid
    dataset.SeriesDescription = description
    dataset.InstanceNumber = instance_number
    if position is not None:
        dataset.ImagePositionPatient = [float(v) for v in position]
    if orientation is not None:
        dataset.ImageOrientationPatient = [float(v) for v in orientation]
    # (between rows, between columns) = (y, x)
    dataset.PixelSpacing = [SPACING[1], SPACING[0]]
    dataset.SliceThickness = SPACING[2]
    dataset.RescaleSlope = slope
    dataset.RescaleIntercept = intercept
    dataset.Rows, dataset.Columns = pixels.shape
    dataset.SamplesPerPixel = 1
    dataset.PhotometricInterpretation = "MONOCHROME2"
    dataset.BitsAllocated = 16
    dataset.BitsStored = 16
    dataset.HighBit = 15
    dataset.PixelRepresentation = 0
    dataset.PixelData = np.ascontiguousarray(pixels, dtype="<u2").tobytes()
    return dataset


def write_dicom_series(
    folder: Path,
    stored_zyx: np.ndarray,
    *,
    series_uid: str | None = None,
    description: str = "test series",
    slope: float = 1.0,
    intercept: float = 0.0,
    with_positions: bool = True,
    seed: int = 1,
) -> list[Path]:
    """One file per z slice, named in shuffled order and numbered against the z axis."""
    folder.mkdir(parents=True, exist_ok=True)
    series_uid = series_uid or generate_uid()
    depth = stored_zyx.shape[0]
    shuffled_names = list(range(depth))
    random.Random(seed).shuffle(shuffled_names)
    orientation = np.concatenate([DIRECTION[:, 0], DIRECTION[:, 1]])
    paths = []
    for z in range(depth):
        position = np.asarray(ORIGIN) + DIRECTION[:, 2] * SPACING[2] * z
        dataset = dicom_slice(
            stored_zyx[z],
            series_uid=series_uid,
            description=description,
            position=position if with_positions else None,
            orientation=orientation if with_positions else None,
            # Many scanners count from head to feet, against the normal; with positions the
            # loader must not trust this. Without positions it is all there is, so it counts
            # along z then.
            instance_number=(depth - z) if with_positions else z + 1,
            slope=slope,
            intercept=intercept,
        )
        path = folder / f"{series_uid[-6:]}_{shuffled_names[z]:03d}.dcm"
        dataset.save_as(path, enforce_file_format=True)
        paths.append(path)
    return paths


# --- round trips ---------------------------------------------------------------------------


def test_nrrd_round_trip_with_space_directions(tmp_path):
    path = tmp_path / "volume.nrrd"
    original = distinct_volume(np.int16)
    write_nrrd_lps(path, original)
    volume = load_volume(path)
    assert volume.data.dtype == np.int16
    assert volume.data.flags.c_contiguous
    np.testing.assert_array_equal(volume.data, original)
    assert volume.shape_xyz == (NX, NY, NZ)
    assert_geometry(volume)
    np.testing.assert_allclose(volume.physical_extent(), np.array([NX, NY, NZ]) * SPACING)
    assert volume.source == str(path)


def test_nrrd_in_ras_space_is_converted_to_lps(tmp_path):
    path = tmp_path / "ras.nrrd"
    to_ras = np.diag([-1.0, -1.0, 1.0])
    header = {
        "space": "right-anterior-superior",
        "space directions": (to_ras @ DIRECTION * SPACING).T,
        "space origin": to_ras @ np.array(ORIGIN),
    }
    nrrd.write(str(path), distinct_volume(np.float32), header, index_order="C")
    volume = load_volume(path)
    assert volume.data.dtype == np.float32
    assert_geometry(volume)


def test_nrrd_detached_header_and_spacings_field(tmp_path):
    path = tmp_path / "volume.nhdr"
    original = distinct_volume(np.uint16)
    nrrd.write(
        str(path), original, {"spacings": list(SPACING)}, index_order="C", detached_header=True
    )
    volume = load_volume(path)
    np.testing.assert_array_equal(volume.data, original)
    assert_geometry(volume, origin=(0, 0, 0), direction=np.eye(3))


def test_nrrd_big_endian_comes_back_in_native_byte_order(tmp_path):
    path = tmp_path / "big.nrrd"
    original = distinct_volume(np.int16)
    nrrd.write(str(path), original.astype(">i2"), {"encoding": "raw"}, index_order="C")
    volume = load_volume(path)
    assert volume.data.dtype == np.dtype(np.int16) and volume.data.dtype.isnative
    np.testing.assert_array_equal(volume.data, original)


@pytest.mark.parametrize("name", ["volume.nii", "volume.nii.gz"])
def test_nifti_round_trip_converts_ras_affine_to_lps(tmp_path, name):
    path = tmp_path / name
    original = distinct_volume(np.int16)
    write_nifti(path, original)
    volume = load_volume(path)
    assert volume.data.dtype == np.int16
    assert volume.data.flags.c_contiguous
    np.testing.assert_array_equal(volume.data, original)
    assert_geometry(volume)


def test_nifti_with_a_singleton_fourth_axis_is_one_volume(tmp_path):
    path = tmp_path / "single.nii.gz"
    original = distinct_volume(np.float32)
    write_nifti(path, original, extra_axes=(1,))
    volume = load_volume(path)
    np.testing.assert_array_equal(volume.data, original)


def test_dicom_series_round_trip_with_rescale_and_shuffled_files(tmp_path):
    folder = tmp_path / "series"
    hounsfield = distinct_volume(np.int64) - 600  # -593 .. 1226: negative, so no longer uint16
    write_dicom_series(folder, (hounsfield + 1024).astype(np.uint16), intercept=-1024.0)
    (folder / "README.txt").write_text("not a DICOM file\n")
    (folder / "subfolder").mkdir()
    volume = load_volume(folder)
    assert volume.data.dtype == np.int16
    np.testing.assert_array_equal(volume.data, hounsfield)
    assert_geometry(volume)
    assert volume.source == str(folder)


def test_dicom_fractional_rescale_gives_float32(tmp_path):
    folder = tmp_path / "series"
    stored = distinct_volume(np.uint16)
    write_dicom_series(folder, stored, slope=0.5, intercept=1.25)
    volume = load_volume(folder)
    assert volume.data.dtype == np.float32
    np.testing.assert_allclose(volume.data, stored * 0.5 + 1.25)


def test_dicom_without_positions_is_ordered_by_instance_number(tmp_path):
    folder = tmp_path / "series"
    stored = distinct_volume(np.uint16)
    write_dicom_series(folder, stored, with_positions=False)
    volume = load_volume(folder)
    np.testing.assert_array_equal(volume.data, stored)
    assert_geometry(volume, origin=(0, 0, 0), direction=np.eye(3))


def test_single_dicom_file_loads_its_whole_series(tmp_path):
    folder = tmp_path / "two"
    chosen = distinct_volume(np.uint16)
    paths = write_dicom_series(folder, chosen, series_uid="1.2.3.1", description="chosen")
    write_dicom_series(folder, chosen[:3] + 1, series_uid="1.2.3.2", description="other")
    volume = load_volume(paths[3])
    np.testing.assert_array_equal(volume.data, chosen)
    assert_geometry(volume)


def test_dicom_series_option_picks_one_of_several(tmp_path):
    folder = tmp_path / "two"
    chosen = distinct_volume(np.uint16)
    write_dicom_series(folder, chosen[:4] + 9, series_uid="1.2.3.1", description="scout")
    write_dicom_series(folder, chosen, series_uid="1.2.3.2", description="axial")
    assert list_dicom_series(folder) == [
        {"uid": "1.2.3.1", "description": "scout", "slices": 4},
        {"uid": "1.2.3.2", "description": "axial", "slices": NZ},
    ]
    np.testing.assert_array_equal(load_volume(folder, series="1.2.3.2").data, chosen)


def test_same_geometry_puts_a_voxel_at_the_same_place_in_every_format(tmp_path):
    data = distinct_volume(np.uint16)
    write_nrrd_lps(tmp_path / "v.nrrd", data)
    write_nifti(tmp_path / "v.nii.gz", data)
    write_dicom_series(tmp_path / "dicom", data)
    volumes = [
        load_volume(p) for p in (tmp_path / "v.nrrd", tmp_path / "v.nii.gz", tmp_path / "dicom")
    ]
    for x, y, z in [(0, 0, 0), (NX - 1, 0, 0), (0, NY - 1, 0), (0, 0, NZ - 1), (4, 2, 5)]:
        expected = np.asarray(ORIGIN) + DIRECTION @ (np.array(SPACING) * (x, y, z))
        for volume in volumes:
            np.testing.assert_allclose(lps_position(volume, x, y, z), expected, atol=1e-4)
            np.testing.assert_allclose(
                volume.index_to_lps @ (x, y, z, 1), np.append(expected, 1.0), atol=1e-4
            )
            assert volume.data[z, y, x] == data[z, y, x]


def test_npy_round_trip_with_spacing_option(tmp_path):
    path = tmp_path / "volume.npy"
    original = distinct_volume(np.uint16)
    np.save(path, original)
    volume = load_volume(path, spacing=SPACING)
    assert volume.data.dtype == np.uint16
    np.testing.assert_array_equal(volume.data, original)
    assert_geometry(volume, origin=(0, 0, 0), direction=np.eye(3))
    assert load_volume(path).spacing == (1.0, 1.0, 1.0)


def test_npy_big_endian_and_fortran_order_come_back_native_and_c_contiguous(tmp_path):
    path = tmp_path / "volume.npy"
    original = distinct_volume(np.float32)
    np.save(path, np.asfortranarray(original.astype(">f4")))
    volume = load_volume(path)
    assert volume.data.dtype.isnative and volume.data.flags.c_contiguous
    np.testing.assert_array_equal(volume.data, original)


def test_npz_with_a_single_array_of_any_name(tmp_path):
    path = tmp_path / "volume.npz"
    original = distinct_volume(np.int16)
    np.savez_compressed(path, scan=original)
    np.testing.assert_array_equal(load_volume(path).data, original)


@pytest.mark.parametrize("name", ["volume", "data"])
def test_npz_picks_the_array_named_volume_or_data(tmp_path, name):
    path = tmp_path / "several.npz"
    original = distinct_volume(np.int16)
    np.savez(path, labels=np.zeros(3), **{name: original})
    np.testing.assert_array_equal(load_volume(path).data, original)


@pytest.mark.parametrize("endian, code", [("little", "<"), ("big", ">")])
@pytest.mark.parametrize("dtype", ["int16", "float32", "uint8"])
def test_raw_round_trip_in_both_byte_orders(tmp_path, endian, code, dtype):
    path = tmp_path / "volume.raw"
    original = (
        distinct_volume(np.dtype(dtype).type)
        if dtype != "uint8"
        else distinct_volume(np.uint16) % 251
    )
    original = original.astype(dtype)
    original.astype(np.dtype(dtype).newbyteorder(code)).tofile(path)
    volume = load_volume(path, shape=(NX, NY, NZ), dtype=dtype, endian=endian, spacing=SPACING)
    assert volume.data.dtype == np.dtype(dtype) and volume.data.dtype.isnative
    np.testing.assert_array_equal(volume.data, original)
    assert_geometry(volume, origin=(0, 0, 0), direction=np.eye(3))


def test_any_extension_with_shape_is_raw(tmp_path):
    path = tmp_path / "volume.dat"
    original = distinct_volume(np.uint16)
    original.tofile(path)
    np.testing.assert_array_equal(
        load_volume(path, shape=(NX, NY, NZ), dtype="uint16").data, original
    )


def test_from_array_checks_and_wraps():
    original = distinct_volume(np.int16)
    volume = from_array(original, spacing=SPACING)
    np.testing.assert_array_equal(volume.data, original)
    assert volume.source == "array"
    assert_geometry(volume, origin=(0, 0, 0), direction=np.eye(3))
    with pytest.raises(InputError, match="nothing to draw"):
        from_array(np.zeros((2, 2, 2)))
    with pytest.raises(UsageError, match="spacing"):
        from_array(original, spacing=(1, 0, 1))


# --- real sample data ----------------------------------------------------------------------


def test_sample_stent_nrrd():
    path = SAMPLE_DATA / "stent.nrrd"  # committed and packaged: never skipped
    volume = load_volume(path)
    assert volume.data.shape == (256, 128, 128)
    assert volume.data.dtype == np.int16
    assert volume.spacing == (1.0, 1.0, 1.0)


def test_sample_skull_nrrd():
    path = SAMPLE_DATA / "skull.nrrd"  # committed and packaged: never skipped
    volume = load_volume(path)
    assert volume.data.shape == (64, 64, 64)
    assert volume.data.dtype == np.float32
    np.testing.assert_allclose(volume.spacing, (3.94, 3.94, 3.65), atol=0.01)


# --- bad input -----------------------------------------------------------------------------


def test_missing_path(tmp_path):
    path = tmp_path / "nowhere.nrrd"
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "no such file")


def test_unknown_extension_lists_the_known_ones(tmp_path):
    path = tmp_path / "volume.xyz"
    path.write_bytes(b"\1\2\3\4" * 100)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(
        info, path, "unknown volume format", ".xyz", ".nrrd", ".nii.gz", ".npy", "--shape"
    )


def test_raw_without_shape_is_a_usage_error(tmp_path):
    path = tmp_path / "volume.raw"
    distinct_volume().tofile(path)
    with pytest.raises(UsageError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "--shape")


def test_truncated_raw_says_expected_and_actual_bytes(tmp_path):
    path = tmp_path / "volume.raw"
    distinct_volume(np.int16).tofile(path)
    with open(path, "r+b") as stream:
        stream.truncate(100)
    with pytest.raises(InputError) as info:
        load_volume(path, shape=(NX, NY, NZ), dtype="int16")
    assert_one_line_error(info, path, "truncated", f"{NX * NY * NZ * 2} bytes", "100 bytes")


def test_raw_shape_not_matching_file_size_suggests_a_dtype(tmp_path):
    path = tmp_path / "volume.raw"
    distinct_volume(np.int16).tofile(path)
    with pytest.raises(InputError) as info:
        load_volume(path, shape=(NX, NY, NZ), dtype="uint8")
    assert_one_line_error(info, path, f"{NX * NY * NZ} bytes", f"{NX * NY * NZ * 2} bytes", "int16")


def test_unknown_raw_dtype_lists_the_known_ones(tmp_path):
    path = tmp_path / "volume.raw"
    distinct_volume(np.int16).tofile(path)
    with pytest.raises(UsageError) as info:
        load_volume(path, shape=(NX, NY, NZ), dtype="complex64")
    assert "complex64" in str(info.value)
    for known in ("uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64"):
        assert known in str(info.value)


@pytest.mark.parametrize("shape", [(5, 6), (5, 0, 7), (5, 6.5, 7), ("a", 6, 7)])
def test_bad_raw_shape_is_a_usage_error(tmp_path, shape):
    path = tmp_path / "volume.raw"
    distinct_volume(np.int16).tofile(path)
    with pytest.raises(UsageError, match="--shape"):
        load_volume(path, shape=shape, dtype="int16")


def test_bad_endian_and_spacing_options_are_usage_errors(tmp_path):
    path = tmp_path / "volume.npy"
    np.save(path, distinct_volume())
    with pytest.raises(UsageError, match="little or big"):
        load_volume(path, endian="middle")
    with pytest.raises(UsageError, match="--spacing"):
        load_volume(path, spacing=(1.0, -1.0, 1.0))
    with pytest.raises(UsageError, match="--spacing"):
        load_volume(path, spacing=(1.0, 1.0))


def test_shape_option_for_a_format_with_a_header_is_a_usage_error(tmp_path):
    path = tmp_path / "volume.nrrd"
    write_nrrd_lps(path, distinct_volume())
    with pytest.raises(UsageError, match="headerless raw"):
        load_volume(path, shape=(NX, NY, NZ))


@pytest.mark.parametrize(
    "array, words",
    [
        (np.zeros((0, 6, 5), dtype=np.int16), ["empty"]),
        (np.arange(30, dtype=np.int16).reshape(6, 5), ["not a 3D volume", "2 dimension"]),
        (np.arange(60, dtype=np.int16).reshape(2, 1, 6, 5), ["not a 3D volume", "4 dimension"]),
        (np.full((NZ, NY, NX), 42, dtype=np.int16), ["42", "nothing to draw"]),
        (np.where(distinct_volume() == 10, np.nan, distinct_volume()).astype(np.float32), ["NaN"]),
        (
            np.where(distinct_volume() == 10, -np.inf, distinct_volume()).astype(np.float64),
            ["infinite"],
        ),
        (distinct_volume().astype(np.complex64), ["not scalar"]),
    ],
)
def test_volumes_that_cannot_be_drawn(tmp_path, array, words):
    path = tmp_path / "bad.npy"
    np.save(path, array)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, *words)


def test_pickled_npy_is_refused(tmp_path):
    path = tmp_path / "objects.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "cannot read NumPy")


def test_npz_with_several_unnamed_arrays(tmp_path):
    path = tmp_path / "several.npz"
    np.savez(path, first=distinct_volume(), second=distinct_volume())
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "first", "second", "'volume'")


def test_corrupt_npy(tmp_path):
    path = tmp_path / "broken.npy"
    np.save(path, distinct_volume())
    path.write_bytes(path.read_bytes()[:150])
    with pytest.raises(InputError) as info:
        load_volume(path)
    # refused from the header, before numpy allocates for the array
    assert_one_line_error(info, path, "the header announces", "truncated")


def test_non_positive_spacing_in_a_nrrd(tmp_path):
    path = tmp_path / "flat.nrrd"
    nrrd.write(str(path), distinct_volume(), {"spacings": [1.0, 0.0, 1.0]}, index_order="C")
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "spacing", "positive")


def test_zero_axis_in_a_nifti_affine(tmp_path):
    path = tmp_path / "flat.nii"
    # Given a singular affine, nibabel refuses to derive a qform, so set only the sform.
    header = nibabel.Nifti1Header()
    header.set_data_dtype(np.int16)
    header["qform_code"], header["sform_code"] = 0, 1
    header["srow_x"], header["srow_y"], header["srow_z"] = [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]
    nibabel.save(
        nibabel.Nifti1Image(distinct_volume().transpose(2, 1, 0), None, header=header), str(path)
    )
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "zero-length")


def test_nrrd_with_four_axes_is_not_a_volume(tmp_path):
    path = tmp_path / "vectors.nrrd"
    nrrd.write(
        str(path),
        np.arange(2 * NZ * NY * NX, dtype=np.int16).reshape(NZ, NY, NX, 2),
        index_order="C",
    )
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "not a 3D volume")


@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_corrupt_nrrd(tmp_path, damage):
    path = tmp_path / "broken.nrrd"
    write_nrrd_lps(path, distinct_volume())
    content = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(content[: len(content) - 40])
    else:
        path.write_bytes(b"NRRD0005\ntype: int16\ndimension: three\n\n" + b"\0" * 50)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "cannot read NRRD")


def test_detached_nrrd_header_with_missing_data_file(tmp_path):
    path = tmp_path / "volume.nhdr"
    nrrd.write(str(path), distinct_volume(), index_order="C", detached_header=True)
    for data_file in tmp_path.iterdir():
        if data_file != path:
            data_file.unlink()
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "cannot read NRRD")


@pytest.mark.parametrize(
    "name, damage",
    [("broken.nii.gz", "truncate"), ("broken.nii", "truncate"), ("broken.nii", "garbage")],
)
def test_corrupt_nifti(tmp_path, name, damage):
    path = tmp_path / name
    write_nifti(path, distinct_volume())
    content = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(content[: len(content) // 2])
    else:
        path.write_bytes(b"definitely not a NIfTI header" * 20)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "cannot read NIfTI")


def test_gzip_that_is_not_nifti(tmp_path):
    path = tmp_path / "text.nii.gz"
    path.write_bytes(gzip.compress(b"hello" * 100))
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "cannot read NIfTI")


def test_true_4d_nifti_series_is_refused(tmp_path):
    path = tmp_path / "series.nii.gz"
    write_nifti(path, distinct_volume(), extra_axes=(3,))
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "4D", "3 volumes")


def test_folder_without_dicom_slices(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, tmp_path, "no DICOM")


def test_several_dicom_series_without_series_option(tmp_path):
    stored = distinct_volume(np.uint16)
    write_dicom_series(tmp_path, stored[:2] + 5, series_uid="1.2.3.1", description="localizer")
    write_dicom_series(tmp_path, stored, series_uid="1.2.3.2", description="abdomen")
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(
        info,
        tmp_path,
        "--series UID",
        "1.2.3.1",
        "localizer",
        "2 slices",
        "1.2.3.2",
        "abdomen",
        f"{NZ} slices",
    )


def test_unknown_series_option(tmp_path):
    write_dicom_series(tmp_path, distinct_volume(np.uint16), series_uid="1.2.3.1")
    with pytest.raises(InputError) as info:
        load_volume(tmp_path, series="9.9.9")
    assert_one_line_error(info, tmp_path, "9.9.9", "1.2.3.1")


def test_series_option_for_a_non_dicom_file(tmp_path):
    path = tmp_path / "volume.npy"
    np.save(path, distinct_volume())
    with pytest.raises(UsageError, match="--series"):
        load_volume(path, series="1.2.3")


def test_dicom_series_with_mixed_slice_shapes(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16), series_uid="1.2.3.1")
    odd = pydicom.dcmread(paths[2])
    odd.Rows, odd.Columns = NY - 1, NX
    odd.PixelData = np.ones((NY - 1, NX), dtype="<u2").tobytes()
    odd.save_as(paths[2], enforce_file_format=True)
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(
        info, tmp_path, "mixes slice sizes", f"{NY}x{NX}", f"{NY - 1}x{NX}", paths[2].name
    )


def test_dicom_series_with_two_slices_at_one_position(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16), series_uid="1.2.3.1")
    repeat = pydicom.dcmread(paths[1])
    repeat.ImagePositionPatient = pydicom.dcmread(paths[0]).ImagePositionPatient
    repeat.save_as(paths[1], enforce_file_format=True)
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, tmp_path, "same position")


def test_dicom_slice_with_truncated_pixel_data(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16))
    content = paths[4].read_bytes()
    paths[4].write_bytes(content[: len(content) - 10])
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, paths[4], "pixel data")


def test_dicom_slice_truncated_in_its_header(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16))
    paths[0].write_bytes(paths[0].read_bytes()[:300])
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, paths[0], "truncated")


def test_dicom_file_that_is_not_dicom(tmp_path):
    path = tmp_path / "fake.dcm"
    path.write_bytes(b"\0" * 500)
    with pytest.raises(InputError) as info:
        load_volume(path)
    assert_one_line_error(info, path, "not a DICOM file")


def test_dicom_series_that_is_all_one_value(tmp_path):
    write_dicom_series(tmp_path, np.full((3, NY, NX), 1000, dtype=np.uint16), intercept=-1000.0)
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, tmp_path, "nothing to draw")


def test_dicom_series_with_mixed_orientations(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16))
    tilted = pydicom.dcmread(paths[3])
    tilted.ImageOrientationPatient = [1.0, 0.0, 0.0, 0.0, 0.0, -1.0]  # a coronal localizer
    tilted.save_as(paths[3], enforce_file_format=True)
    with pytest.raises(InputError) as info:
        load_volume(tmp_path)
    assert_one_line_error(info, tmp_path, "orientations")


def test_dicom_slice_without_extension_is_recognised(tmp_path):
    paths = write_dicom_series(tmp_path, distinct_volume(np.uint16))
    bare = paths[0].with_suffix("")
    paths[0].rename(bare)
    volume = load_volume(bare)
    np.testing.assert_array_equal(volume.data, distinct_volume(np.uint16))


def test_spacing_option_replaces_a_header_spacing(tmp_path):
    path = tmp_path / "volume.nrrd"
    write_nrrd_lps(path, distinct_volume())
    volume = load_volume(path, spacing=(2.0, 3.0, 4.0))
    assert volume.spacing == (2.0, 3.0, 4.0)
    assert_geometry(volume, spacing=(2.0, 3.0, 4.0))


def test_option_errors_name_the_file(tmp_path):
    path = tmp_path / "volume.raw"
    distinct_volume(np.int16).tofile(path)
    for options in (
        {"shape": (NX, NY, NZ), "dtype": "float16"},
        {"shape": (NX, NY)},
        {"shape": (NX, NY, NZ), "spacing": (1, 1, 0)},
        {"shape": (NX, NY, NZ), "endian": "pdp"},
    ):
        with pytest.raises(UsageError) as info:
            load_volume(path, **options)
        assert_one_line_error(info, path)
