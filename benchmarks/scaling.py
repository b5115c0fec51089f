"""Scaling: items per second of a 40-item batch and frames per second of a 120-frame turntable,
drawn by a shell loop of single `stipple render` calls, by `stipple batch` / `stipple
animate` with one and two local workers, and on Ray (a local instance of two CPUs, started
here once and joined by each run through RAY_ADDRESS), as JSON.

    python benchmarks/scaling.py -o docs/bench/scaling.json
    python docs/make_bench_tables.py          # the table in docs/scaling.md

Every run is a fresh `stipple` process, as a user would start it, timed by its wall clock
from start to exit; the machine's 1-minute load average is recorded before and after each.
The batch is 40 PLY files of the built-in bunny, each turned by its own angle (so each is a
file of its own to parse); the turntable is the bunny, 3 degrees a frame, written as PNG
frames, and its shell loop renders the same 120 views one `stipple render` call each.
Runs are interleaved over ``--repeat`` rounds and each mode reports its median.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ITEMS = 40
FRAMES = 120
SIZE = "800x600"
STIPPLE = [sys.executable, "-m", "stipple"]


def load() -> float:
    return round(os.getloadavg()[0], 2)


def timed(command: list[str], env: dict | None = None, shell: bool = False) -> dict:
    before = load()
    start = time.perf_counter()
    result = subprocess.run(command if not shell else command[0], env=env, shell=shell,
                            capture_output=True, text=True)
    wall = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit(f"benchmark run failed ({result.returncode}): {command}\n"
                         f"{result.stderr[-2000:]}")
    return {"wall_s": round(wall, 3), "load_before": before, "load_after": load()}


def make_inputs(folder: Path) -> tuple[list[Path], Path]:
    """40 turned bunnies as PLY, and the bunny itself for the turntable."""
    import numpy as np
    import trimesh

    from stipple.io.mesh import bunny

    mesh = bunny()
    folder.mkdir(parents=True, exist_ok=True)
    base = trimesh.Trimesh(mesh.positions, mesh.indices, process=False)
    base.export(folder / "bunny.ply")
    paths = []
    for i in range(ITEMS):
        turned = base.copy()
        turned.apply_transform(trimesh.transformations.rotation_matrix(
            np.radians(9.0 * i), (0.0, 1.0, 0.0)))
        path = folder / "items" / f"bunny-{i:02d}.ply"
        path.parent.mkdir(exist_ok=True)
        turned.export(path)
        paths.append(path)
    return paths, folder / "bunny.ply"


def shell_loop_batch(paths: list[Path], out: Path) -> list[str]:
    stipple = " ".join(STIPPLE)
    lines = [f'{stipple} render "{p}" -o "{out / (p.stem + ".png")}" --size {SIZE} -q'
             for p in paths]
    return ["set -e\n" + "\n".join(lines)]


def shell_loop_turntable(source: Path, out: Path) -> list[str]:
    stipple = " ".join(STIPPLE)
    lines = [f'{stipple} render "{source}" -o "{out / f"{i:04d}.png"}" --size {SIZE} '
             f'--view {360.0 * i / FRAMES:g},0 -q' for i in range(FRAMES)]
    return ["set -e\n" + "\n".join(lines)]


def main(argv: list[str] | None = None) -> int:
    global ITEMS, FRAMES
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, help="also write the JSON here")
    parser.add_argument("--repeat", type=int, default=1, help="interleaved rounds")
    parser.add_argument("--cases", default="batch,animate",
                        help="batch, animate or both (comma-separated)")
    parser.add_argument("--items", type=int, default=40,
                        help="items of the batch (fewer: a quick check that it runs)")
    parser.add_argument("--frames", type=int, default=120,
                        help="frames of the turntable (fewer: a quick check)")
    args = parser.parse_args(argv)
    ITEMS, FRAMES = args.items, args.frames
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]

    import ray

    from stipple.gpu.context import capabilities

    caps = capabilities()
    work = Path(tempfile.mkdtemp(prefix="stipple-scaling-"))
    ray_temp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")
    report = {
        "renderer": caps.renderer, "gl_version": caps.version, "cores": os.cpu_count(),
        "python": platform.python_version(), "ray": ray.__version__, "size": SIZE,
        "items": ITEMS, "frames": FRAMES, "repeat": args.repeat,
        "command": "python benchmarks/scaling.py" + "".join(
            f" --{name} {value}" for name, value, default in (
                ("repeat", args.repeat, 1), ("items", args.items, 40),
                ("frames", args.frames, 120), ("cases", args.cases, "batch,animate"))
            if value != default),
        "timing": "wall clock of each `stipple` process (or shell loop of them) from start "
                  "to exit; Ray runs join a local two-CPU instance started beforehand",
        "load_average_at_start": load(),
    }
    try:
        paths, bunny_ply = make_inputs(work / "inputs")
        start = time.perf_counter()
        ray.init(address="local", num_cpus=2, num_gpus=0, include_dashboard=False,
                 logging_level=logging.ERROR, log_to_driver=False, _temp_dir=ray_temp)
        report["ray_start_s"] = round(time.perf_counter() - start, 3)
        ray_env = dict(os.environ, RAY_ADDRESS=ray.get_runtime_context().gcs_address)

        modes = {}
        if "batch" in cases:
            modes.update({
                ("batch", "shell loop", 1): lambda out: (shell_loop_batch(paths, out), None,
                                                         True),
                ("batch", "local", 1): lambda out: (STIPPLE + [
                    "batch", str(paths[0].parent), "-o", str(out), "--size", SIZE, "-q"],
                    None, False),
                ("batch", "local", 2): lambda out: (STIPPLE + [
                    "batch", str(paths[0].parent), "-o", str(out), "--size", SIZE, "-q",
                    "--workers", "2"], None, False),
                ("batch", "ray", 2): lambda out: (STIPPLE + [
                    "batch", str(paths[0].parent), "-o", str(out), "--size", SIZE, "-q",
                    "--ray", "auto"], ray_env, False),
            })
        if "animate" in cases:
            turntable = ["animate", str(bunny_ply), "--frames", str(FRAMES), "--size", SIZE,
                         "-q"]
            modes.update({
                ("animate", "shell loop", 1): lambda out: (
                    shell_loop_turntable(bunny_ply, out), None, True),
                ("animate", "local", 1): lambda out: (
                    STIPPLE + turntable + ["-o", f"{out}/"], None, False),
                ("animate", "local", 2): lambda out: (
                    STIPPLE + turntable + ["-o", f"{out}/", "--workers", "2"], None, False),
                ("animate", "ray", 2): lambda out: (
                    STIPPLE + turntable + ["-o", f"{out}/", "--ray", "auto"], ray_env, False),
            })
        samples: dict = {key: [] for key in modes}
        for _round in range(args.repeat):
            for key, make in modes.items():
                out = work / "out" / "-".join(str(k) for k in key).replace(" ", "-")
                shutil.rmtree(out, ignore_errors=True)
                out.mkdir(parents=True)
                command, env, shell = make(out)
                run = timed(command, env, shell)
                written = len(list(out.glob("*.png")))
                count = ITEMS if key[0] == "batch" else FRAMES
                if written != count:
                    raise SystemExit(f"{key}: wrote {written} pictures, not {count}")
                if key[0] == "batch" and key[1] != "shell loop":
                    items = json.loads((out / "batch.json").read_text())["items"]
                    run["item_seconds_mean"] = round(statistics.mean(
                        e["seconds"] for e in items), 4)
                samples[key].append(run)
                print(f"{key}: {run}", file=sys.stderr, flush=True)
        runs = []
        for (case, mode, workers), values in samples.items():
            count = ITEMS if case == "batch" else FRAMES
            wall = statistics.median(v["wall_s"] for v in values)
            entry = {"case": case, "mode": mode, "workers": workers, "count": count,
                     "wall_s": round(wall, 3), "per_second": round(count / wall, 3),
                     "runs": values}
            if "item_seconds_mean" in values[0]:
                entry["item_seconds_mean"] = statistics.median(
                    v["item_seconds_mean"] for v in values)
            runs.append(entry)
        report["runs"] = runs
    finally:
        if ray.is_initialized():
            ray.shutdown()
        shutil.rmtree(work, ignore_errors=True)
        shutil.rmtree(ray_temp, ignore_errors=True)
    report["load_average_at_end"] = load()
    text = json.dumps(report, indent=2)
    if args.output is not None:
        args.output.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
