"""Fuzz the readers through the command line: valid files of every format, mutated.

Each case takes a valid file (a small mesh, an 8x8x8 volume or a style file, written by the
format's own library), damages it in one of a few ways, and runs ``stipple render`` or
``stipple volume`` on it at a tiny size. The case passes when it ends in success (exit 0) or
in one ``error: ...`` line with exit 2 or 3; it fails on a traceback, exit 1 (an internal
error, or MemoryError), any other exit, more than one error line, a hang past ``--timeout``
seconds, or the worker's death. Workers run under an address-space limit (``--memory``), so
a file that makes a reader allocate beyond it fails as MemoryError rather than swapping.

    .venv/bin/python scripts/fuzz.py --cases 100000 --workers 2 -o docs/fuzz/fuzz.json

Cases are numbered and every mutation is drawn from a generator seeded by (seed, format,
number), so a failing case is reproduced by ``--format F --only N``. The JSON holds the
figures per format and outcome, and the first failures with their stderr;
``docs/make_reliability_table.py`` turns it into the table in docs/reliability.md.
"""

from __future__ import annotations

import argparse
import io
import json
import multiprocessing
import os
import platform
import random
import re
import shutil
import sys
import tempfile
import time
import traceback
from contextlib import redirect_stderr, redirect_stdout
from multiprocessing.connection import wait
from pathlib import Path

# format name -> (file name of the seed, command, extra arguments)
FORMATS = {
    "obj": ("mesh.obj", "render", []),
    "ply-ascii": ("mesh.ply", "render", []),
    "ply-binary": ("mesh.ply", "render", []),
    "stl-ascii": ("mesh.stl", "render", []),
    "stl-binary": ("mesh.stl", "render", []),
    "off": ("mesh.off", "render", []),
    "gltf": ("mesh.gltf", "render", []),
    "glb": ("mesh.glb", "render", []),
    "nrrd-raw": ("volume.nrrd", "volume", []),
    "nrrd-gzip": ("volume.nrrd", "volume", []),
    "nifti": ("volume.nii", "volume", []),
    "nifti-gz": ("volume.nii.gz", "volume", []),
    "dicom": ("slice0.dcm", "volume", []),
    "npy": ("volume.npy", "volume", []),
    "npz": ("volume.npz", "volume", []),
    "raw": ("volume.raw", "volume", ["--shape", "8,8,8", "--dtype", "int16"]),
    "style-toml": ("style.toml", "style", []),
    "style-json": ("style.json", "style", []),
}
MUTATIONS = ("truncate", "bit-flips", "overwrite", "huge-count", "wrong-type", "duplicate",
             "empty")
COMMON = ["--size", "24x24", "--noise-res", "16", "--quiet"]
PASSING = ("ok", "exit-2", "exit-3")


# -- seeds: one valid file per format -------------------------------------------------------

def write_seeds(folder: Path) -> None:
    """A valid file for every format, written by the library that reads it."""
    import nibabel
    import nrrd
    import numpy as np
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=1)
    for name in ("obj", "off", "gltf", "glb"):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
        mesh.export(folder / name / FORMATS[name][0])
    for name, encoding in (("ply-ascii", "ascii"), ("ply-binary", "binary")):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
        (folder / name / "mesh.ply").write_bytes(
            trimesh.exchange.ply.export_ply(mesh, encoding=encoding))
    for name, ascii_ in (("stl-ascii", True), ("stl-binary", False)):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
        data = trimesh.exchange.stl.export_stl_ascii(mesh) if ascii_ else \
            trimesh.exchange.stl.export_stl(mesh)
        (folder / name / "mesh.stl").write_bytes(data.encode() if isinstance(data, str)
                                                  else data)

    z, y, x = np.mgrid[:8, :8, :8].astype(np.float32)
    volume = (np.clip(3.5 - np.sqrt((x - 3.5) ** 2 + (y - 3.5) ** 2 + (z - 3.5) ** 2), 0, 2)
              * 500).astype(np.int16)
    for name, encoding in (("nrrd-raw", "raw"), ("nrrd-gzip", "gzip")):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
        nrrd.write(str(folder / name / "volume.nrrd"), volume, {
            "encoding": encoding, "space": "left-posterior-superior",
            "space directions": np.diag([1.0, 1.0, 1.5]), "space origin": [0.0, 0.0, 0.0]},
            index_order="C")
    for name in ("nifti", "nifti-gz"):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
        image = nibabel.Nifti1Image(volume.transpose(2, 1, 0), np.diag([1.0, 1.0, 1.5, 1.0]))
        nibabel.save(image, str(folder / name / FORMATS[name][0]))
    folder.joinpath("dicom").mkdir(parents=True, exist_ok=True)
    _write_dicom_series(folder / "dicom", volume[:3])
    for name in ("npy", "npz", "raw"):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
    np.save(folder / "npy" / "volume.npy", volume)
    np.savez_compressed(folder / "npz" / "volume.npz", volume=volume)
    (folder / "raw" / "volume.raw").write_bytes(volume.astype("<i2").tobytes())
    for name in ("style-toml", "style-json"):
        folder.joinpath(name).mkdir(parents=True, exist_ok=True)
    style = {"tone": "three-tone", "lighting": "gamma", "gamma": 2.0, "ambient": 0.1,
             "light": [-1.0, 1.0, 1.0], "silhouettes": True, "line_width": 1.5,
             "aa": "ssaa:2", "noise_res": 16, "seed": 3, "dot_size": "1.5px"}
    (folder / "style-json" / "style.json").write_text(json.dumps(style, indent=1))
    (folder / "style-toml" / "style.toml").write_text("".join(
        f"{k} = {json.dumps(v)}\n" for k, v in style.items()))
    mesh.export(folder / "style-mesh.obj")


def _write_dicom_series(folder: Path, stored) -> None:
    """Three CT slices; the fuzzed one is slice0.dcm, the others stay whole beside it."""
    import numpy as np
    from pydicom.dataset import FileDataset, FileMetaDataset
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian

    for z, pixels in enumerate(stored):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CTImageStorage
        meta.MediaStorageSOPInstanceUID = f"1.2.3.4.5.{z + 1}"
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = FileDataset("slice", {}, file_meta=meta, preamble=b"\0" * 128)
        ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
        ds.Modality, ds.StudyInstanceUID, ds.SeriesInstanceUID = "CT", "1.2.3.4", "1.2.3.4.5"
        ds.InstanceNumber = z + 1
        ds.ImagePositionPatient = [0.0, 0.0, float(z * 1.5)]
        ds.ImageOrientationPatient = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        ds.PixelSpacing = [1.0, 1.0]
        ds.SliceThickness = 1.5
        ds.RescaleSlope, ds.RescaleIntercept = 1.0, -1024.0
        ds.Rows, ds.Columns = pixels.shape
        ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
        ds.PixelData = np.ascontiguousarray(pixels.astype(np.int32) + 1024,
                                            dtype="<u2").tobytes()
        ds.save_as(folder / f"slice{z}.dcm", enforce_file_format=True)


# -- mutations ------------------------------------------------------------------------------

HUGE = (2**31 - 1, 2**32 - 1, 2**31, 2**63 - 1, 10**12, 10**18, 4096**3, 65535, 2**40)
WRONG = (b"nan", b"inf", b"-1", b"-inf", b"1e309", b"abc", b"\"x\"", b"[]", b"{}", b"true",
         b"0", b"-2147483649", b"0x10", b"1.5.2", b"", b"null", b"\xff\xfe")
_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def mutate(data: bytes, kind: str, rng: random.Random) -> bytes:
    """One damaged copy of ``data``."""
    if kind == "empty" or not data:
        return b""
    if kind == "truncate":
        return data[:rng.randrange(len(data))]
    if kind == "bit-flips":
        out = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            position = rng.randrange(len(out))
            out[position] ^= 1 << rng.randrange(8)
        return bytes(out)
    if kind == "overwrite":
        out = bytearray(data)
        start = rng.randrange(len(out))
        length = rng.randint(1, 16)
        out[start:start + length] = bytes(rng.randrange(256) for _ in range(length))
        return bytes(out)
    if kind == "duplicate":
        start = rng.randrange(len(data))
        end = min(len(data), start + rng.randint(1, 256))
        return data[:end] + data[start:end] * rng.randint(1, 4) + data[end:]
    if kind == "huge-count":
        return _huge_count(data, rng)
    if kind == "wrong-type":
        return _replace_number(data, rng, rng.choice(WRONG))
    raise ValueError(kind)


def _huge_count(data: bytes, rng: random.Random) -> bytes:
    """A count made huge: a number in a text header, or a binary integer where a header
    keeps one (an STL's triangle count, a GLB's lengths, a NIfTI's dims, an npy's shape)."""
    value = rng.choice(HUGE)
    head = data[:1024]
    text_numbers = list(_NUMBER.finditer(head))
    if text_numbers and rng.random() < 0.6:
        return _replace_number(data, rng, str(value).encode(), limit=1024)
    out = bytearray(data)
    width = rng.choice((2, 4, 8))
    # integers where the binary headers keep their counts and lengths
    offsets = [80, 8, 12, 16, 20, 40, 42, 44, 46, 48, 108, 128 + 8]
    offset = rng.choice(offsets + [rng.randrange(max(1, min(len(out), 512)))])
    if offset + width <= len(out):
        out[offset:offset + width] = (value % (1 << (8 * width))).to_bytes(width, "little")
    return bytes(out)


def _replace_number(data: bytes, rng: random.Random, replacement: bytes,
                    limit: int | None = None) -> bytes:
    numbers = list(_NUMBER.finditer(data if limit is None else data[:limit]))
    if not numbers:
        numbers = list(_NUMBER.finditer(data))
    if not numbers:
        return data + replacement
    match = rng.choice(numbers)
    return data[:match.start()] + replacement + data[match.end():]


def case_plan(seed: int, fmt: str, number: int) -> tuple[str, random.Random]:
    rng = random.Random(f"{seed}:{fmt}:{number}")
    return rng.choice(MUTATIONS), rng


# -- a worker: one process that runs cases through stipple.cli.main --------------------------

def _worker(conn, seeds: str, memory: int) -> None:
    """Runs cases sent by the parent, in-process, and sends back (outcome, exit, stderr)."""
    import resource

    from stipple.cli import main
    from stipple.gpu.context import get_context

    get_context()  # the GL context and its threads, before the address-space limit
    if memory:
        with open("/proc/self/status") as status:
            vm = next(int(line.split()[1]) * 1024 for line in status
                      if line.startswith("VmSize:"))
        resource.setrlimit(resource.RLIMIT_AS, (vm + memory, vm + memory))
    seeds_path = Path(seeds)
    work = Path(tempfile.mkdtemp(prefix="stipple-fuzz-"))
    try:
        while True:
            message = conn.recv()
            if message is None:
                break
            seed, fmt, number = message
            conn.send(_run_case(main, seeds_path, work, seed, fmt, number))
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _run_case(main, seeds: Path, work: Path, seed: int, fmt: str, number: int) -> dict:
    mutation, rng = case_plan(seed, fmt, number)
    name, command, extra = FORMATS[fmt]
    source = seeds / fmt / name
    folder = work / "case"
    shutil.rmtree(folder, ignore_errors=True)
    shutil.copytree(source.parent, folder)  # the DICOM slice keeps its series beside it
    target = folder / name
    target.write_bytes(mutate(source.read_bytes(), mutation, rng))
    out = work / "out.png"
    if out.exists():
        out.unlink()
    if command == "style":
        args = ["render", str(seeds / "style-mesh.obj"), "--style", str(target)]
    else:
        args = [command, str(target)] + extra
    args += ["-o", str(out), "--max-memory", "512M"] + COMMON
    stderr = io.StringIO()
    start = time.perf_counter()
    try:
        with redirect_stderr(stderr), redirect_stdout(io.StringIO()):
            code = main(args)
    except BaseException:  # anything escaping main is a traceback for a user
        return {"outcome": "traceback", "mutation": mutation,
                "stderr": traceback.format_exc()[-2000:]}
    seconds = time.perf_counter() - start
    text = stderr.getvalue()
    lines = [line for line in text.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error: ")]
    others = [line for line in lines if not line.startswith(("error: ", "warning: "))]
    if "Traceback" in text or others:
        outcome = "traceback"
    elif code == 0:
        outcome = "ok" if out.exists() and not errors else "no-output"
    elif code in (2, 3):
        outcome = f"exit-{code}" if len(errors) == 1 else "several-lines"
    else:
        outcome = f"exit-{code}"
    return {"outcome": outcome, "mutation": mutation, "stderr": text[-1000:],
            "seconds": round(seconds, 3)}


# -- the parent: cases out, results in, hung or dead workers replaced -------------------------

class Pool:
    def __init__(self, workers: int, seeds: Path, memory: int):
        self.context = multiprocessing.get_context("spawn")
        self.seeds, self.memory = str(seeds), memory
        self.slots = [self._spawn() for _ in range(workers)]

    def _spawn(self):
        parent, child = self.context.Pipe()
        process = self.context.Process(target=_worker, args=(child, self.seeds, self.memory),
                                       daemon=True)
        process.start()
        child.close()
        return {"process": process, "conn": parent, "case": None, "since": 0.0}

    def replace(self, slot) -> None:
        slot["process"].kill()
        slot["process"].join()
        slot["conn"].close()
        slot.update(self._spawn())

    def close(self) -> None:
        for slot in self.slots:
            try:
                slot["conn"].send(None)
            except OSError:
                pass
        for slot in self.slots:
            slot["process"].join(timeout=10)
            if slot["process"].is_alive():
                slot["process"].kill()


def run(cases: int, workers: int, seed: int, formats: list[str], timeout: float,
        memory: int, keep: Path | None = None, only: int | None = None,
        progress: bool = False) -> dict:
    seeds = Path(tempfile.mkdtemp(prefix="stipple-fuzz-seeds-"))
    write_seeds(seeds)
    queue = [(fmt, number) for number in range(cases // len(formats) + 1) for fmt in formats]
    queue = queue[:cases] if only is None else [(fmt, only) for fmt in formats]
    results: dict[str, dict[str, int]] = {fmt: {} for fmt in formats}
    mutations: dict[str, dict[str, int]] = {m: {} for m in MUTATIONS}
    failures: list[dict] = []
    slowest = 0.0
    started = time.time()
    pool = Pool(workers, seeds, memory)

    def record(fmt: str, number: int, result: dict) -> None:
        nonlocal slowest
        outcome = result["outcome"]
        results[fmt][outcome] = results[fmt].get(outcome, 0) + 1
        table = mutations[result.get("mutation") or case_plan(seed, fmt, number)[0]]
        table[outcome] = table.get(outcome, 0) + 1
        slowest = max(slowest, result.get("seconds", 0.0))
        if outcome not in PASSING:
            failures.append({"format": fmt, "case": number, **result})
            if keep is not None:
                mutation, rng = case_plan(seed, fmt, number)
                name = FORMATS[fmt][0]
                keep.mkdir(parents=True, exist_ok=True)
                (keep / f"{fmt}-{number}-{name}").write_bytes(
                    mutate((seeds / fmt / name).read_bytes(), mutation, rng))

    try:
        position, done = 0, 0
        while done < len(queue):
            for slot in pool.slots:
                if slot["case"] is None and position < len(queue):
                    fmt, number = queue[position]
                    position += 1
                    slot["case"], slot["since"] = (fmt, number), time.monotonic()
                    slot["conn"].send((seed, fmt, number))
            busy = [slot for slot in pool.slots if slot["case"] is not None]
            ready = wait([slot["conn"] for slot in busy], timeout=0.5)
            for slot in busy:
                fmt, number = slot["case"]
                if slot["conn"] in ready:
                    try:
                        result = slot["conn"].recv()
                    except (EOFError, OSError):  # the worker died: a crash
                        code = slot["process"].exitcode
                        result = {"outcome": "crash", "stderr": f"worker exit {code}"}
                        pool.replace(slot)
                elif time.monotonic() - slot["since"] > timeout:
                    result = {"outcome": "hang", "stderr": f"no result after {timeout} s"}
                    pool.replace(slot)
                else:
                    continue
                record(fmt, number, result)
                slot["case"] = None
                done += 1
                if progress and done % 1000 == 0:
                    print(f"{done} cases, {len(failures)} failures, "
                          f"{time.time() - started:.0f} s", file=sys.stderr, flush=True)
    finally:
        pool.close()
        shutil.rmtree(seeds, ignore_errors=True)
    totals: dict[str, int] = {}
    for table in results.values():
        for outcome, count in table.items():
            totals[outcome] = totals.get(outcome, 0) + count
    return {
        "command": "python scripts/fuzz.py " + " ".join(sys.argv[1:]) if sys.argv[1:] else
                   "python scripts/fuzz.py",
        "cases": len(queue), "seed": seed, "workers": workers, "timeout_s": timeout,
        "worker_memory_limit": memory, "max_memory_flag": "512M",
        "cores": os.cpu_count(), "python": platform.python_version(),
        "stipple_commit": _commit(),
        "seconds": round(time.time() - started, 1), "slowest_case_s": round(slowest, 3),
        "outcomes": totals, "formats": results, "mutations": mutations,
        "failures": failures[:200], "failure_count": len(failures),
        "passing_outcomes": list(PASSING),
    }


def _commit() -> str | None:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--format", action="append", choices=sorted(FORMATS),
                        help="only these formats (repeatable); default: every one")
    parser.add_argument("--only", type=int, default=None, help="run case number N alone")
    parser.add_argument("--timeout", type=float, default=10.0)
    parser.add_argument("--memory", type=int, default=2 << 30,
                        help="address space a worker may add after start-up, bytes")
    parser.add_argument("--keep", type=Path, default=None, help="save failing inputs here")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    report = run(args.cases, args.workers, args.seed, args.format or list(FORMATS),
                 args.timeout, args.memory, args.keep, args.only, progress=True)
    text = json.dumps(report, indent=1)
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text + "\n")
    print(json.dumps({k: report[k] for k in ("cases", "seconds", "outcomes",
                                              "failure_count")}, indent=1))
    return 0 if report["failure_count"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
