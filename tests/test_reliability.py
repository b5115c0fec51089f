"""Hostile and broken input: headers that announce more than a file or memory holds are refused
before anything is allocated; mutated files of every format end in success or one error line
with exit 2 or 3 (a few hundred fuzz cases here, the full run in scripts/fuzz.py); Ctrl-C
leaves no file; a write that fails midway leaves no temporary or partial file and an existing
output untouched; and property-based tests of the parsers and loaders (hypothesis)."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stipple.cli import main
from stipple.errors import InputError, OutputError, StippleError, UsageError

from conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


# -- resource limits before allocation -------------------------------------------------------

def npy_claiming(path: Path, shape, dtype="<f8", payload: bytes = b"\0" * 64) -> Path:
    """An .npy file whose header announces ``shape`` but holds only ``payload``."""
    header = {"descr": dtype, "fortran_order": False, "shape": tuple(shape)}
    with open(path, "wb") as stream:
        np.lib.format.write_array_header_1_0(stream, header)
        stream.write(payload)
    return path


def test_a_header_announcing_more_than_the_file_holds_is_refused_before_allocating(tmp_path):
    from stipple.io.volume import load_volume

    # 400^3 float64 is 512 MiB that numpy would allocate before finding the file short
    path = npy_claiming(tmp_path / "bomb.npy", (400, 400, 400))
    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="header announces 400x400x400 voxels") as info:
            load_volume(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 16 << 20, peak  # nothing near the announced size was allocated
    assert "\n" not in str(info.value) and "truncated" in str(info.value)


@pytest.mark.parametrize("name, content", [
    ("bomb.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
                 b"property float x\nproperty float y\nproperty float z\nelement face 2\n"
                 b"property list uchar int vertex_indices\nend_header\n" + b"\0" * 100),
    ("bomb-ascii.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                       b"property float y\nproperty float z\nelement face 4000000000\n"
                       b"property list uchar int vertex_indices\nend_header\n"
                       b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    ("bomb.stl", b"\0" * 80 + (2**32 - 1).to_bytes(4, "little") + b"\0" * 100),
    ("bomb.off", b"OFF\n900000000 900000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    ("bomb.nrrd", b"NRRD0004\ntype: short\ndimension: 3\nsizes: 4096 4096 4096\n"
                  b"encoding: raw\nendian: little\n\n" + b"\0" * 64),
])
def test_bombs_of_every_kind_exit_3_in_one_line(capsys, tmp_path, name, content):
    source = tmp_path / name
    source.write_bytes(content)
    command = "volume" if name.endswith(".nrrd") else "render"
    out = tmp_path / "out.png"
    code, _, err = run_cli(capsys, command, source, "-o", out, "--size", "32x32")
    assert code == 3
    assert "announces" in one_error_line(err)
    assert not out.exists() and not list(tmp_path.glob(".*.part"))


def test_a_compressed_volume_is_checked_against_memory(capsys, tmp_path):
    # gzip hides the size from the file: the memory budget is what refuses it
    import nrrd

    path = tmp_path / "big.nrrd"  # 96^3 float32: 3.4 MiB, and 3.4 MiB more to draw
    nrrd.write(str(path), np.zeros((96, 96, 96), np.float32) + np.arange(96, dtype=np.float32),
               {"encoding": "gzip"}, index_order="C")
    assert path.stat().st_size < 100_000
    out = tmp_path / "a.png"
    code, _, err = run_cli(capsys, "volume", path, "-o", out, "--max-memory", "2M",
                           "--size", "32x32")
    assert code == 3 and "--max-memory" in one_error_line(err) and not out.exists()
    code, _, err = run_cli(capsys, "volume", path, "-o", out, "--max-memory", "256M",
                           "--size", "32x32")
    assert code == 0, err


def test_max_memory_is_a_keyword_in_the_api_too(tmp_path):
    import stipple

    data = np.linspace(0, 1, 80 ** 3, dtype=np.float32).reshape(80, 80, 80)  # 2 MiB to draw
    with pytest.raises(InputError, match="more than the 1.0 MiB allowed"):
        stipple.render_volume(data, max_memory="1M", size=(32, 32), progress=False)
    with pytest.raises(UsageError, match="--max-memory"):
        stipple.render_volume(data, max_memory="lots", size=(32, 32), progress=False)
    import trimesh

    mesh = tmp_path / "sphere.ply"  # binary: 10242 vertices and 20480 faces, about 2 MiB
    trimesh.creation.icosphere(subdivisions=5).export(mesh)
    with pytest.raises(InputError, match="vertices"):
        stipple.load_mesh(mesh, max_memory="1M")
    assert stipple.load_mesh(mesh, max_memory="64M").triangle_count == 20480


def test_the_default_budget_admits_a_512_cubed_ct():
    from stipple.limits import check_volume, memory_budget, parse_memory

    assert parse_memory("4G") == 4 << 30 and parse_memory("1.5GiB") == 3 << 29
    assert parse_memory(64 << 20) == 64 << 20
    for bad in ("0", "12 parsecs", "-1G", True):
        with pytest.raises(UsageError):
            parse_memory(bad)
    # 512^3 int16 and what drawing it takes (the driver's two 16-bit textures), 0.75 GiB:
    # under the budget of a machine with the memory to draw it (the bench's volume512 case
    # draws one)
    need = 512 ** 3 * 6
    assert need < 1 << 30
    if memory_budget() >= need:
        check_volume((512, 512, 512), 2, "512^3")
    with pytest.raises(InputError, match="512x512x512 voxels would take 768.0 MiB"):
        check_volume((512, 512, 512), 2, "512^3", max_memory="512M")


# -- fuzzing: a few hundred cases of scripts/fuzz.py -----------------------------------------

def _fuzz_module():
    # imported by its name from scripts/, so the fuzzer's spawned workers find it too
    if str(ROOT / "scripts") not in sys.path:
        sys.path.insert(0, str(ROOT / "scripts"))
    import fuzz

    return fuzz


def test_mutated_files_of_every_format_end_in_success_or_one_error_line():
    fuzz = _fuzz_module()
    formats = list(fuzz.FORMATS)
    report = fuzz.run(cases=18 * len(formats), workers=2, seed=12, formats=formats,
                      timeout=10.0, memory=2 << 30)
    assert report["failure_count"] == 0, report["failures"][:3]
    assert report["cases"] == 18 * len(formats)
    for fmt, outcomes in report["formats"].items():
        assert sum(outcomes.values()) == 18, fmt
        # the mutations bite: every format saw errors, and most saw survivors too
        assert outcomes.get("exit-2", 0) + outcomes.get("exit-3", 0) > 0, (fmt, outcomes)
    assert sum(o.get("ok", 0) for o in report["formats"].values()) > 18


def test_the_fuzz_seeds_are_valid_files(tmp_path):
    # a case passes when it is refused, so the seeds must draw when undamaged
    fuzz = _fuzz_module()
    fuzz.write_seeds(tmp_path)
    from stipple.cli import main as cli

    for fmt, (name, command, extra) in fuzz.FORMATS.items():
        out = tmp_path / f"{fmt}.png"
        if command == "style":
            args = ["render", str(tmp_path / "style-mesh.obj"), "--style",
                    str(tmp_path / fmt / name)]
        else:
            args = [command, str(tmp_path / fmt / name)] + extra
        assert cli(args + ["-o", str(out)] + fuzz.COMMON) == 0, fmt
        assert out.exists()


# -- interruption ----------------------------------------------------------------------------

def _wait_for(predicate, timeout: float = 60.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def _open_files(pid: int) -> list[str]:
    try:
        return [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
    except OSError:
        return []


def _thread_names(pid: int) -> list[str]:
    names = []
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/comm") as comm:
                names.append(comm.read().strip())
    except OSError:
        pass
    return names


def _interrupted(args, tmp_path: Path, ready) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    process = subprocess.Popen([sys.executable, "-m", "stipple", *map(str, args)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert _wait_for(lambda: ready(process.pid) or process.poll() is not None)
        assert process.poll() is None, "finished before it could be interrupted"
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    return subprocess.CompletedProcess(args, process.returncode, stdout, stderr)


def test_ctrl_c_during_a_load_leaves_no_file_and_exits_130(tmp_path):
    # a DICOM series of many slices: the reader opens them one after another for a while
    folder = tmp_path / "ct"
    folder.mkdir()
    _fuzz_module()._write_dicom_series(folder, np.zeros((400, 16, 16), np.int16) +
                                       np.arange(16, dtype=np.int16))
    out = tmp_path / "ct.png"
    result = _interrupted(["volume", folder, "-o", out, "--size", "64x64"], tmp_path,
                          lambda pid: any(str(folder) in f for f in _open_files(pid)))
    assert result.returncode == 130, result.stderr
    assert one_error_line(result.stderr) == "error: interrupted"
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["ct"]


def test_ctrl_c_during_a_render_leaves_no_file_and_exits_130(tmp_path):
    z, y, x = np.mgrid[:96, :96, :96].astype(np.float32)
    np.save(tmp_path / "ball.npy", (np.hypot(np.hypot(x - 48, y - 48), z - 48) < 40) * 1000.0)
    out = tmp_path / "ball.png"
    out.write_bytes(b"an older picture")
    # the GL context (llvmpipe's threads) is made once the volume is loaded: then it draws,
    # with a step fine enough to take seconds
    result = _interrupted(["volume", tmp_path / "ball.npy", "-o", out, "--size", "1200x900",
                           "--step", "0.05", "--aa", "ssaa:2"], tmp_path,
                          lambda pid: any(n.startswith("llvmpipe") for n in _thread_names(pid)))
    assert result.returncode == 130, result.stderr
    assert one_error_line(result.stderr) == "error: interrupted"
    assert out.read_bytes() == b"an older picture"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ball.npy", "ball.png"]


# -- the atomic write's clean-up -------------------------------------------------------------

@pytest.fixture
def picture():
    from stipple.image import StippleImage

    return StippleImage(np.tile(np.arange(256, dtype=np.uint8), (64, 1)))


def _folder_after(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_full_disk_midway_leaves_no_partial_file(monkeypatch, tmp_path, picture):
    import stipple.image as image_module

    out = tmp_path / "out.png"
    out.write_bytes(b"precious")
    real_fdopen = os.fdopen
    written = []

    class FillsUp:
        """A file that takes half of what it is given, then finds the disk full."""

        def __init__(self, handle):
            self.handle = handle

        def write(self, data):
            self.handle.write(data[:len(data) // 2])
            self.handle.flush()
            written.append(len(data) // 2)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __getattr__(self, name):
            return getattr(self.handle, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.handle.close()

    monkeypatch.setattr(image_module.os, "fdopen", lambda *a, **k: FillsUp(real_fdopen(*a, **k)))
    with pytest.raises(OutputError, match="No space left on device"):
        picture.save(out)
    assert written and written[0] > 0  # a partial temporary file did exist
    assert _folder_after(tmp_path) == ["out.png"] and out.read_bytes() == b"precious"


def test_a_permission_change_before_the_rename_leaves_no_file(monkeypatch, tmp_path, picture):
    import stipple.image as image_module

    out = tmp_path / "out.png"
    out.write_bytes(b"precious")

    def refused(source, target):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(target))

    monkeypatch.setattr(image_module.os, "replace", refused)
    with pytest.raises(OutputError, match="Permission denied"):
        picture.save(out)
    assert _folder_after(tmp_path) == ["out.png"] and out.read_bytes() == b"precious"
    # and through the command line: exit 5, one line
    monkeypatch.setattr(image_module.os, "replace", refused)
    import trimesh

    mesh = tmp_path / "box.obj"
    trimesh.creation.box().export(mesh)
    code = main(["render", str(mesh), "-o", str(out), "--size", "32x32", "--quiet"])
    assert code == 5
    assert _folder_after(tmp_path) == ["box.obj", "out.png"] and out.read_bytes() == b"precious"


def test_an_encoder_failure_and_an_interrupt_mid_write_leave_no_file(monkeypatch, tmp_path,
                                                                    picture):
    import PIL.Image

    import stipple.image as image_module

    out = tmp_path / "out.tif"
    out.write_bytes(b"precious")

    def broken_encoder(self, *args, **kwargs):
        raise OSError("encoder error -2 when writing image file")

    monkeypatch.setattr(PIL.Image.Image, "save", broken_encoder)
    with pytest.raises(OSError, match="encoder"):
        picture.save(out)
    assert _folder_after(tmp_path) == ["out.tif"] and out.read_bytes() == b"precious"
    monkeypatch.undo()

    real_fsync = os.fsync

    def interrupted(fd):
        real_fsync(fd)
        raise KeyboardInterrupt

    monkeypatch.setattr(image_module.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        picture.save(out)
    assert _folder_after(tmp_path) == ["out.tif"] and out.read_bytes() == b"precious"


# -- properties (hypothesis) -----------------------------------------------------------------

PROPERTY = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

FIELD_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                         st.floats(allow_nan=True, allow_infinity=True),
                         st.text(max_size=12), st.lists(st.floats(-5, 5), max_size=4))


@PROPERTY
@given(st.dictionaries(st.sampled_from(["tone", "lighting", "gamma", "ambient", "diffuse",
                                        "light", "noise_res", "dot_size", "seed", "aa",
                                        "line_width", "edge_depth", "flat"]),
                       FIELD_VALUES, max_size=5))
def test_a_style_is_valid_or_refused_as_usage_and_survives_its_own_dict(values):
    from stipple.style import Style

    try:
        style = Style(**values)
    except UsageError as exc:
        assert "\n" not in str(exc)
        return
    again = Style(**style.to_dict())
    assert again == style
    assert style.lighting in ("linear", "gamma") and style.gamma > 0


@PROPERTY
@given(st.text(alphabet="0123456789:.=-e inf", max_size=14))
def test_a_range_is_parsed_to_lo_below_hi_or_refused(text):
    from stipple.volume import parse_ranges

    try:
        ((lo, hi, opacity),) = parse_ranges(text, "--range")
    except UsageError:
        return
    assert lo < hi and (opacity is None or 0.0 <= opacity <= 1.0)


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    folder = tmp_path_factory.mktemp("seeds")
    _fuzz_module().write_seeds(folder)
    return folder


@PROPERTY
@given(fmt=st.sampled_from(["obj", "ply-binary", "stl-binary", "off", "glb", "nrrd-raw",
                            "nifti", "npy", "npz"]),
       cut=st.floats(0.0, 1.0), flips=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 7)),
                                               max_size=6))
def test_damaged_files_load_or_fail_as_bad_input(seeds, tmp_path_factory, fmt, cut, flips):
    from stipple.io.mesh import load_mesh
    from stipple.io.volume import load_volume

    fuzz = _fuzz_module()
    name = fuzz.FORMATS[fmt][0]
    data = bytearray((seeds / fmt / name).read_bytes())
    data = data[:max(1, int(len(data) * cut))]
    for where, bit in flips:
        data[min(len(data) - 1, int(where * len(data)))] ^= 1 << bit
    path = tmp_path_factory.mktemp("case") / name
    path.write_bytes(bytes(data))
    load = load_volume if fuzz.FORMATS[fmt][1] == "volume" else load_mesh
    try:
        loaded = load(path, max_memory="256M")
    except StippleError as exc:
        assert exc.exit_code in (2, 3) and "\n" not in str(exc)
        return
    assert loaded is not None


@pytest.mark.parametrize("fmt, number", [("dicom", 914), ("dicom", 3552), ("obj", 5346)])
def test_the_cases_the_full_fuzz_run_found_pass(fmt, number):
    # seed 0 of `scripts/fuzz.py --cases 100000`: a bit flip in a DICOM file meta's value
    # representation (pydicom raised NotImplementedError on access), and an OBJ coordinate
    # beyond float32 (a RuntimeWarning line beside the error)
    report = _fuzz_module().run(cases=1, workers=1, seed=0, formats=[fmt], timeout=10.0,
                                memory=2 << 30, only=number)
    assert report["failure_count"] == 0, report["failures"]
    assert report["outcomes"] == {"exit-3": 1}
