"""``stipple bench``: frame times of the render modes, as JSON.

Modes are timed interleaved (plain, stipple, plain, stipple, ...) so that a machine getting
slower or faster during the run affects every mode alike; each mode reports its median and
spread, and modes are compared as ratios of medians within one run. A frame is the passes up to
``ctx.finish()``: read-back and PNG encoding are timed on their own.

On llvmpipe, GPU timer queries do not cover rasterisation, so the wall clock around
``finish()`` is the measure; on a real GPU the same numbers are reported and timer queries may
be added beside them.
"""

from __future__ import annotations

import os
import platform
import statistics
import time

from .bench_vector import PLOT_CASE, VECTOR_CASE
from .camera import Camera, parse_size
from .errors import StippleError, UsageError
from .gpu.context import capabilities
from .io.mesh import MeshData, bunny, mesh_from_arrays
from .progress import Progress, Task, progress_for
from .render import MeshScene, Renderer, resolve

PLAIN = "plain"

# The dense case: an icosphere of 20 * 4^8 = 1,310,720 triangles, where per-vertex work dominates
# and a per-pixel pass weighs less.
DENSE_SUBDIVISIONS = 8
# Volume cases: the built-in stent CT, and a generated 512^3 16-bit volume.
VOLUME_CASES = ("stent", "volume512")
CASES = ("bunny", "dense") + VOLUME_CASES

# Added-cost targets on llvmpipe, (t_mode - t_stipple) / t_plain, per case.
TARGETS = {
    "bunny": {"silhouettes": 0.6, "tangent:8": 1.0, "analytic": 0.35},
    "dense": {"silhouettes": 0.25, "tangent:8": 1.0, "analytic": 0.35},
}


def summarize(samples: list[float]) -> dict[str, float]:
    ms = sorted(s * 1000 for s in samples)
    q = statistics.quantiles(ms, n=4) if len(ms) >= 4 else [ms[0], statistics.median(ms), ms[-1]]
    return {"median_ms": round(statistics.median(ms), 3), "iqr_ms": round(q[2] - q[0], 3),
            "min_ms": round(ms[0], 3), "max_ms": round(ms[-1], 3), "n": len(ms)}


def time_frame(renderer: Renderer) -> float:
    start = time.perf_counter()
    renderer.draw()
    renderer.finish()
    return time.perf_counter() - start


def time_interleaved(renderers: dict[str, Renderer], repeat: int,
                     progress: Task | None = None) -> dict[str, list[float]]:
    """Frame times of every renderer, ``repeat`` rounds; ``progress`` is told of each round."""
    for renderer in renderers.values():  # warm-up: compile, upload, first-touch the targets
        time_frame(renderer)
    samples: dict[str, list[float]] = {name: [] for name in renderers}
    for done in range(repeat):
        for name, renderer in renderers.items():
            samples[name].append(time_frame(renderer))
        if progress is not None:
            progress.update(done + 1, repeat)
    return samples


def mode_report(samples: dict[str, list[float]], baseline: str = PLAIN,
                reference: str = "stipple") -> dict[str, dict]:
    """Median and spread per mode, its ratio to ``baseline`` and, for modes that add a pass on
    top of ``reference``, the added cost (t_mode - t_reference) / t_baseline."""
    out = {}
    base = statistics.median(samples[baseline])
    ref = statistics.median(samples[reference]) if reference in samples else None
    for name, values in samples.items():
        entry = summarize(values)
        entry["ratio_to_plain"] = round(statistics.median(values) / base, 3)
        if ref is not None and name not in (baseline, reference):
            entry["added_cost"] = round((statistics.median(values) - ref) / base, 3)
        out[name] = entry
    return out


def time_readback(renderer: Renderer, repeat: int) -> dict[str, dict]:
    read, encode = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        image = renderer.read()
        read.append(time.perf_counter() - start)
        start = time.perf_counter()
        image._repr_png_()
        encode.append(time.perf_counter() - start)
    return {"readback": summarize(read), "png_encode": summarize(encode)}


def surface_modes(base_size: tuple[int, int]) -> dict[str, dict]:
    """Mode name -> Style/Camera overrides (and ``style``, the preset they apply to), for the
    surface cases. The paper's texel dots (preset ``paper``) under their names of old; the
    round dots of the ``stipple`` preset as ``round...``; then the presets as they ship."""
    texel = {
        PLAIN: {"tone": "plain"},
        "stipple": {},
        "stipple-linear": {"noise_filter": "linear"},
        "silhouettes": {"silhouettes": True},
        "ssaa:2": {"aa": "ssaa:2"},
        "ssaa:3": {"aa": "ssaa:3"},
        "ssaa:4": {"aa": "ssaa:4"},
        "msaa:4": {"aa": "msaa:4"},
        "tangent:4": {"aa": "tangent:4"},
        "tangent:8": {"aa": "tangent:8"},
        "tangent:16": {"aa": "tangent:16"},
        "analytic": {"aa": "analytic"},
        "analytic-linear": {"aa": "analytic", "noise_filter": "linear"},
    }
    modes = {name: {"style": "paper", **overrides} for name, overrides in texel.items()}
    modes.update({
        "round": {"style": "stipple"},
        "round-white": {"style": "stipple", "noise": "white"},
        "round-4px": {"style": "stipple", "dot_size": 4.0},
        "round-silhouettes": {"style": "stipple", "silhouettes": True},
        "round-analytic": {"style": "stipple", "aa": "analytic"},
        "round-ssaa:2": {"style": "stipple", "aa": "ssaa:2"},
    })
    for preset in ("charcoal", "pen-ink", "three-tone"):
        modes[f"{preset}-preset"] = {"style": preset}
    return modes


def time_passes(renderers: dict[str, Renderer], repeat: int) -> dict[str, dict]:
    """Each pass of each mode timed on its own (``finish`` after every pass), interleaved:
    median ms, the megapixels it writes, and ms per megapixel."""
    samples: dict[str, dict[str, list[float]]] = {
        name: {stage: [] for stage, _run, _mp in r.passes()} for name, r in renderers.items()}
    for _ in range(repeat):
        for name, renderer in renderers.items():
            renderer.finish()
            for stage, run, _mp in renderer.passes():
                start = time.perf_counter()
                run()
                renderer.finish()
                samples[name][stage].append(time.perf_counter() - start)
    out = {}
    for name, renderer in renderers.items():
        out[name] = {}
        for stage, _run, megapixels in renderer.passes():
            median = statistics.median(samples[name][stage]) * 1000
            out[name][stage] = {"median_ms": round(median, 3),
                                "megapixels": round(megapixels, 3),
                                "ms_per_megapixel": round(median / megapixels, 3)}
    return out


class _PassFloor:
    """The round dots' pass floor (Renderer.pass_floor) as time_passes times a mode: timed in
    the same rounds as the passes it is the floor of, after the mode it borrows has drawn."""

    def __init__(self, renderer: Renderer):
        self.renderer = renderer
        run, megapixels = renderer.pass_floor()
        self._passes = [("pass_floor", run, megapixels)]

    def passes(self):
        return self._passes

    def finish(self) -> None:
        self.renderer.finish()


# What the pass floor is, for the JSON beside its time.
PASS_FLOOR = ("a full-resolution pass that reads one texel of the scene's colour and writes it, "
              "drawn as dots_search and dots_fill are (target cleared, depth test where the "
              "scene drew, the object's box): the fixed cost of such a pass on this driver")


def dense_mesh() -> MeshData:
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=DENSE_SUBDIVISIONS)
    return mesh_from_arrays(sphere.vertices, sphere.faces,
                            source=f"icosphere({DENSE_SUBDIVISIONS})")


# Frame time over plain shading's on llvmpipe: the paper's texel stipple test (nearest
# filtering), and the round dots of the default style (the aim is 1.3).
STIPPLE_RATIO_TARGET = 1.15
ROUND_RATIO_TARGET = 1.6


def check_targets(case: str, modes: dict[str, dict]) -> dict[str, dict]:
    out = {}
    for mode, target in (("stipple", STIPPLE_RATIO_TARGET), ("round", ROUND_RATIO_TARGET)):
        if mode in modes and case in TARGETS:
            ratio = modes[mode]["ratio_to_plain"]
            out[mode] = {"ratio_to_plain": ratio, "target": target, "met": ratio <= target}
    for mode, target in TARGETS.get(case, {}).items():
        if mode in modes and "added_cost" in modes[mode]:
            cost = modes[mode]["added_cost"]
            out[mode] = {"added_cost": cost, "target": target, "met": cost <= target}
    return out


def bench_surface(mesh, name: str, size: tuple[int, int], repeat: int,
                  progress: Task | None = None, modes: dict[str, dict] | None = None) -> dict:
    renderers, skipped = {}, {}
    scene = MeshScene(mesh)
    modes = modes if modes is not None else surface_modes(size)
    try:
        for mode, overrides in modes.items():
            overrides = dict(overrides)
            preset = overrides.pop("style", "paper")
            style, camera = resolve(preset, Camera(size=size), **overrides)
            try:
                renderers[mode] = scene.renderer(style, camera)
            except StippleError as exc:  # e.g. msaa without sample shading: say so
                if mode in (PLAIN, "stipple"):
                    raise
                skipped[mode] = str(exc)
        samples = time_interleaved(renderers, repeat, progress)
        timed = dict(renderers)
        if "round" in renderers:  # the floor after the mode whose targets it draws on
            timed["round-floor"] = _PassFloor(renderers["round"])
        passes = time_passes(timed, max(3, repeat // 3))
        extra = time_readback(renderers["stipple"], max(3, repeat // 3))
    finally:
        for renderer in renderers.values():
            renderer.release()
    report = mode_report(samples)
    for mode, entry in report.items():
        entry["passes"] = passes[mode]
    result = {"mesh": name, "triangles": mesh.triangle_count, "modes": report,
              "targets": check_targets(name, report), **extra}
    if "round-floor" in passes:
        result["pass_floor"] = {**passes["round-floor"]["pass_floor"], "what": PASS_FLOOR}
    if skipped:
        result["skipped"] = skipped
    return result


# -- volumes ------------------------------------------------------------------------------------

# Stippling's added cost on llvmpipe, t_stipple / t_plain - 1 per mode.
VOLUME_TARGET = 0.2


def generated_volume(n: int = 512):
    """A 16-bit CT-like test volume of n^3 voxels: a hollow ball (1200), a bar through it (800),
    and noise (sigma 30) everywhere, so rays cross air, thin walls and noisy empty space."""
    import numpy as np

    from .io.volume import from_array

    data = np.empty((n, n, n), dtype=np.int16)
    y, x = (np.mgrid[:n, :n].astype(np.float32) + 0.5) / n - 0.5
    rng = np.random.default_rng(4)
    for z in range(n):
        r = np.sqrt(x * x + y * y + ((z + 0.5) / n - 0.5) ** 2)
        shell = np.clip(1.0 - np.abs(r - 0.35) / 0.03, 0.0, 1.0) * 1200.0
        bar = ((np.abs(x - 0.1) < 0.05) & (np.abs(y) < 0.05)) * 800.0
        data[z] = shell + bar + rng.normal(0.0, 30.0, (n, n)).astype(np.float32)
    return from_array(data, source=f"generated {n}^3 int16")


def volume_modes(case: str) -> dict[str, tuple[dict, dict]]:
    """Mode name -> (VolumeOptions fields, Style fields, with ``style`` the preset); each mode's
    plain twin is unstippled, ``-round`` draws the default round dots (the other modes the
    paper's texel dots), and on the stent the skipping-off twins show what empty-space skipping
    saves."""
    ranges = {"stent": {"iso": ["600:"], "dvr": ["250:600=0.05", "600:=1.0"]},
              "volume512": {"iso": ["600:"], "dvr": ["300:=0.3"]}}[case]
    modes = {}
    for mode in ("iso", "dvr"):
        options = {"mode": mode, "ranges": ranges[mode]}
        modes[f"{mode}-plain"] = (options, {"style": "paper", "tone": "plain"})
        modes[mode] = (options, {"style": "paper"})
        modes[f"{mode}-round"] = (options, {"style": "stipple"})
        if case == "stent":
            modes[f"{mode}-no-skipping"] = (dict(options, skip_empty=False), {"style": "paper"})
    return modes


def bench_volume(case: str, size: tuple[int, int], repeat: int,
                 progress: Task | None = None) -> dict:
    """Frame times of iso and dvr, each against its plain (unstippled) twin. A volume's frames
    take seconds on llvmpipe, so each mode runs max(3, repeat // 3) times, interleaved."""
    from .samples import stent_ct
    from .volume import VolumeOptions, VolumeScene, prepare_field

    volume = stent_ct() if case == "stent" else generated_volume()
    start = time.perf_counter()
    field = prepare_field(volume)
    prepare_s = time.perf_counter() - start
    runs = max(3, repeat // 3)
    renderers = {}
    try:
        for name, (options, style_changes) in volume_modes(case).items():
            options, style_changes = dict(options), dict(style_changes)
            skip = options.pop("skip_empty", True)
            preset = style_changes.pop("style")
            style, camera = resolve(preset, Camera(size=size, up="z"), **style_changes)
            scene = VolumeScene(field, VolumeOptions(**options), skip_empty=skip)
            renderers[name] = scene.renderer(style, camera)
        samples = time_interleaved(renderers, runs, progress)
    finally:
        for renderer in renderers.values():
            renderer.release()
    modes, targets = {}, {}
    for name, values in samples.items():
        base_mode = name.split("-")[0]
        plain = statistics.median(samples[f"{base_mode}-plain"])
        entry = summarize(values)
        entry["ratio_to_plain"] = round(statistics.median(values) / plain, 3)
        if name.endswith("-no-skipping"):
            entry["ratio_to_skipping"] = round(statistics.median(values)
                                               / statistics.median(samples[base_mode]), 3)
        modes[name] = entry
    for mode in ("iso", "dvr"):
        added = round(modes[mode]["ratio_to_plain"] - 1.0, 3)
        targets[mode] = {"stipple_added": added, "target": VOLUME_TARGET,
                         "met": added <= VOLUME_TARGET}
        targets[f"{mode}-round"] = {"stipple_added": round(
            modes[f"{mode}-round"]["ratio_to_plain"] - 1.0, 3)}
    nx, ny, nz = field.dims
    return {"volume": volume.source, "voxels": f"{nx}x{ny}x{nz} {volume.data.dtype}",
            "prepare_s": round(prepare_s, 3), "repeat": runs, "modes": modes,
            "targets": targets, "stipple_added": "t_stipple / t_plain - 1, per mode"}


# -- scale: a scan of ten million triangles, a gigabyte volume ----------------------------------

SCALE_CASE = "scale"
SCALE50_CASE = "scale50"
# Two icospheres of 20 * 4^9 = 5,242,880 triangles: 10,485,760 triangles, 189 MB of float32
# vertices and int32 faces. scale50: ten of them side by side, 52,428,800 triangles.
SCALE_SUBDIVISIONS = 9
SCALE_SPHERES = {SCALE_CASE: 2, SCALE50_CASE: 10}
SCALE_VOLUME = (512, 1024, 1024)  # [z, y, x] int16: 1 GiB
# the later frames' views: five for the mesh (a median that one slow frame does not move), the
# first two for the volumes (a frame of tens of seconds each on llvmpipe)
SCALE_VIEWS = ((40.0, 20.0), (120.0, -10.0), (250.0, 35.0), (320.0, 5.0), (180.0, 60.0))
# Targets on llvmpipe, 2 cores, 1600x1200: the 10.5M-triangle mesh's first frame from arrays,
# a later frame after a camera change, the memory added over the raw arrays; volumes: the
# memory added over the raw voxels.
SCALE_TARGETS = {"first_frame_s": 8.0, "later_frame_s": 2.0, "mesh_memory_ratio": 3.0,
                 "volume_memory_ratio": 2.5}


def scale_mesh_arrays(spheres: int, subdivisions: int = SCALE_SUBDIVISIONS) -> tuple:
    """``spheres`` icospheres of ``subdivisions`` in a row, as float32 vertices and int32
    faces (one sphere made by trimesh, the others translated copies of it)."""
    import numpy as np
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    vertices = np.asarray(sphere.vertices, dtype=np.float32)
    faces = np.asarray(sphere.faces, dtype=np.int32)
    del sphere
    all_vertices = np.empty((spheres * len(vertices), 3), dtype=np.float32)
    all_faces = np.empty((spheres * len(faces), 3), dtype=np.int32)
    for k in range(spheres):
        all_vertices[k * len(vertices):(k + 1) * len(vertices)] = vertices + [2.2 * k, 0, 0]
        all_faces[k * len(faces):(k + 1) * len(faces)] = faces + k * len(vertices)
    return all_vertices, all_faces


def scale_volume(shape: tuple[int, int, int] = SCALE_VOLUME):
    """A CT-like int16 volume [z, y, x] like ``generated_volume``'s, in voxel units of its x
    side: a hollow ball (1200) cut by the z faces, a bar (800) and noise (sigma 30)."""
    import numpy as np

    nz, ny, nx = shape
    data = np.empty(shape, dtype=np.int16)
    y, x = (np.mgrid[:ny, :nx].astype(np.float32) + 0.5)
    x, y = x / nx - 0.5, y / nx - 0.5 * ny / nx
    rng = np.random.default_rng(4)
    bar = ((np.abs(x - 0.1) < 0.05) & (np.abs(y) < 0.05)) * np.float32(800.0)
    for z in range(nz):
        zz = (z + 0.5) / nx - 0.5 * nz / nx
        r = np.sqrt(x * x + y * y + zz * zz)
        shell = np.clip(1.0 - np.abs(r - 0.35) / 0.03, 0.0, 1.0) * np.float32(1200.0)
        data[z] = shell + bar + rng.standard_normal((ny, nx), dtype=np.float32) * 30
    return data


def _memory_status() -> dict[str, int] | None:
    """This process's resident and peak resident bytes (Linux), or None."""
    try:
        values = {}
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                key, _, rest = line.partition(":")
                if key in ("VmRSS", "VmHWM"):
                    values[key] = int(rest.split()[0]) * 1024
        return values if len(values) == 2 else None
    except OSError:
        return None


def _reset_peak() -> bool:
    """Start the peak resident size afresh (Linux: /proc/self/clear_refs)."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as refs:
            refs.write("5")
        return True
    except OSError:
        return False


def _measure_mesh(path: str, size: tuple[int, int]) -> dict:
    """In a fresh process: the first frame of the arrays at ``path`` (load, upload, draw, read
    back, as ``stipple.render`` does), later frames after camera changes, the memory added."""
    import numpy as np

    from .io.mesh import load_mesh

    with np.load(path) as archive:
        vertices, faces = archive["vertices"], archive["faces"]
    style, camera = resolve("stipple", Camera(size=size))
    with MeshScene(bunny()).renderer(style, camera) as warm:  # compile the programs first
        warm.draw()
        warm.read()
    import gc

    gc.collect()
    peak_known = _reset_peak()
    before = _memory_status()
    start = time.perf_counter()
    mesh = load_mesh((vertices, faces))
    loaded = time.perf_counter()
    renderer = MeshScene(mesh).renderer(style, camera)
    uploaded = time.perf_counter()
    renderer.draw()
    renderer.read()
    first = time.perf_counter()
    writes = []
    for buffer in (renderer.surface.positions, renderer.surface.normals, renderer.surface.ibo):
        buffer.write = lambda *args, **kwargs: writes.append(1)  # nothing may upload again
    later = []
    for view in SCALE_VIEWS:
        renderer.set_camera(camera.replace(view=view))
        t0 = time.perf_counter()
        renderer.draw()
        renderer.finish()
        later.append(time.perf_counter() - t0)
    after = _memory_status()
    renderer.release()
    raw = vertices.nbytes + faces.nbytes
    result = {"triangles": int(len(faces)), "vertices": int(len(vertices)),
              "raw_bytes": int(raw), "first_frame_s": round(first - start, 3),
              "load_s": round(loaded - start, 3), "upload_s": round(uploaded - loaded, 3),
              "first_draw_and_read_s": round(first - uploaded, 3),
              "later_frames_s": [round(t, 3) for t in later],
              "later_frame_s": round(statistics.median(later), 3),
              "uploads_after_first_frame": len(writes)}
    if peak_known and before and after:
        added = after["VmHWM"] - before["VmRSS"]
        result.update(peak_added_bytes=int(added), memory_ratio=round(added / raw, 3))
    return result


def _measure_volume(path: str, mode: str, size: tuple[int, int]) -> dict:
    """In a fresh process: the first frame of the volume at ``path`` in ``mode`` (prepare,
    upload, draw, read back), later frames after camera changes, the memory added."""
    import numpy as np

    from .io.volume import from_array
    from .volume import VolumeOptions, VolumeScene, prepare_field

    data = np.load(path)
    options = VolumeOptions(mode=mode, ranges={"iso": ["600:"], "dvr": ["300:=0.3"]}[mode])
    style, camera = resolve("stipple", Camera(size=size, up="z"))
    small = prepare_field(from_array(scale_volume((32, 32, 32)), source="generated"))
    with VolumeScene(small, options).renderer(style, camera) as warm:  # compile the programs
        warm.draw()
        warm.read()
    del small
    import gc

    gc.collect()
    peak_known = _reset_peak()
    before = _memory_status()
    start = time.perf_counter()
    field = prepare_field(from_array(data, source="generated"))
    prepared = time.perf_counter()
    renderer = VolumeScene(field, options).renderer(style, camera)
    uploaded = time.perf_counter()
    renderer.draw()
    renderer.read()
    first = time.perf_counter()
    later = []
    for view in SCALE_VIEWS[:2]:
        renderer.set_camera(camera.replace(view=view))
        t0 = time.perf_counter()
        renderer.draw()
        renderer.finish()
        later.append(time.perf_counter() - t0)
    after = _memory_status()
    volume_pass = renderer.volume_pass
    result = {"mode": mode, "voxels": "x".join(str(n) for n in data.shape[::-1]) + " int16",
              "raw_bytes": int(data.nbytes), "first_frame_s": round(first - start, 3),
              "prepare_s": round(prepared - start, 3), "upload_s": round(uploaded - prepared, 3),
              "first_draw_and_read_s": round(first - uploaded, 3),
              "later_frames_s": [round(t, 3) for t in later],
              "later_frame_s": round(statistics.median(later), 3),
              "bricked": volume_pass.bricked,
              "bricks_uploaded": len(volume_pass.bricks) if volume_pass.bricked else None,
              "bricks": getattr(volume_pass, "brick_count", None),
              "downsampled": [int(v) for v in field.downsampled]}
    renderer.release()
    if peak_known and before and after:
        added = after["VmHWM"] - before["VmRSS"]
        result.update(peak_added_bytes=int(added), memory_ratio=round(added / data.nbytes, 3))
    return result


def _in_fresh_process(function, *args) -> dict:
    """``function(*args)`` in a spawned process of its own, so its peak memory is its own; a
    process the system ends (out of memory) or a MemoryError is reported, not raised."""
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    import multiprocessing

    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        try:
            return pool.submit(function, *args).result()
        except BrokenProcessPool:
            return {"failed": "the measuring process was ended by the system (out of memory?)"}
        except MemoryError:
            return {"failed": "out of memory"}


def _room_for(need: int) -> dict | None:
    """None where ``need`` bytes fit in the memory the system reports available, else the
    reason a run is skipped."""
    from .limits import available_memory

    available = available_memory()
    if available is None or need <= available:
        return None
    return {"skipped": f"needs about {need / 2**30:.1f} GiB, {available / 2**30:.1f} GiB "
                       "available"}


def scale_mesh_need(triangles: int, vertices: int) -> int:
    """Bytes a scale mesh run takes at most: the raw arrays and what preparing and drawing
    them takes (the lean readers' per-vertex and per-face constants)."""
    from .limits import LEAN_MESH_BYTES_PER_FACE, LEAN_MESH_BYTES_PER_VERTEX

    return (triangles * (12 + LEAN_MESH_BYTES_PER_FACE)
            + vertices * (12 + LEAN_MESH_BYTES_PER_VERTEX))


def scale_volume_need(shape: tuple[int, int, int]) -> int:
    """Bytes a scale volume run takes at most: the raw voxels twice (the generated volume and
    the measuring process's copy) and the driver's textures."""
    from .limits import VOLUME_DRAW_BYTES_PER_VOXEL

    voxels = shape[0] * shape[1] * shape[2]
    return voxels * (2 * 2 + VOLUME_DRAW_BYTES_PER_VOXEL)


def bench_scale(case: str, size: tuple[int, int], progress: Task | None = None,
                subdivisions: int = SCALE_SUBDIVISIONS,
                volume_shape: tuple[int, int, int] = SCALE_VOLUME) -> dict:
    """The scale case: the ten-million-triangle mesh from float32/int32 arrays, and (``scale``
    only) the 1024x1024x512 int16 volume in iso and dvr, each measured in a fresh process.
    A run the memory available cannot hold is reported as skipped, one that runs out of
    memory as failed; ``subdivisions`` and ``volume_shape`` make a small run of the same."""
    import tempfile
    from pathlib import Path

    import numpy as np

    spheres = SCALE_SPHERES[case]
    steps = 1 + (2 if case == SCALE_CASE else 0)
    sphere_faces = 20 * 4 ** subdivisions
    sphere_vertices = sphere_faces // 2 + 2
    result: dict = {"case": case, "size": f"{size[0]}x{size[1]}",
                    "mesh": f"{spheres} icospheres of subdivision {subdivisions}, "
                            f"{spheres * sphere_faces:,} triangles, float32 vertices, int32 "
                            "faces, passed as arrays",
                    "targets": SCALE_TARGETS,
                    "memory": "peak resident size added over the process's size after a warm-up frame "
                              "of a small scene at the same size (VmHWM after "
                              "/proc/self/clear_refs), over the raw arrays",
                    "frames": "first: load, upload, draw and read back; later: set_camera, "
                              "draw, finish; each run in a fresh process"}
    with tempfile.TemporaryDirectory() as folder:
        skipped = _room_for(scale_mesh_need(spheres * sphere_faces, spheres * sphere_vertices))
        if skipped:
            result["mesh_run"] = skipped
        else:
            mesh_path = str(Path(folder) / "mesh.npz")
            vertices, faces = scale_mesh_arrays(spheres, subdivisions)
            np.savez(mesh_path, vertices=vertices, faces=faces)
            del vertices, faces
            result["mesh_run"] = _in_fresh_process(_measure_mesh, mesh_path, size)
            Path(mesh_path).unlink()
        if progress is not None:
            progress(1, steps)
        if case == SCALE_CASE:
            nz, ny, nx = volume_shape
            result["volume"] = (f"generated {nx}x{ny}x{nz} int16: a hollow ball cut by the z "
                                "faces, a bar, noise")
            result["volume_runs"] = []
            skipped = _room_for(scale_volume_need(volume_shape))
            if not skipped:
                volume_path = str(Path(folder) / "volume.npy")
                np.save(volume_path, scale_volume(volume_shape))
            for done, mode in enumerate(("iso", "dvr"), 2):
                run = ({"mode": mode, **skipped} if skipped else
                       _in_fresh_process(_measure_volume, volume_path, mode, size))
                result["volume_runs"].append({"mode": mode, **run})
                if progress is not None:
                    progress(done, steps)
    result["met"] = scale_targets_met(result)
    return result


def scale_targets_met(result: dict) -> dict[str, bool]:
    """Each of SCALE_TARGETS that a scale result measured, and whether it was met; for
    scale50, whether it rendered at all (not skipped, not ended by the system)."""
    targets = {}
    mesh = result["mesh_run"]
    if result["case"] == SCALE_CASE:  # the frame times are the 10.5M-triangle mesh's targets
        for key in ("first_frame_s", "later_frame_s"):
            if key in mesh:
                targets[key] = mesh[key] <= SCALE_TARGETS[key]
    else:  # the 52M-triangle mesh's target: it renders in the memory there is
        targets["renders"] = "first_frame_s" in mesh
    if "memory_ratio" in mesh:
        targets["mesh_memory_ratio"] = mesh["memory_ratio"] <= SCALE_TARGETS["mesh_memory_ratio"]
    for run in result.get("volume_runs", []):
        if "memory_ratio" in run:
            targets[f"volume_{run['mode']}_memory_ratio"] = (
                run["memory_ratio"] <= SCALE_TARGETS["volume_memory_ratio"])
    return targets


# -- animation ----------------------------------------------------------------------------------

ANIMATE_CASE = "animate"
# cases not in "all": minutes of work each
EXTRA_CASES = (ANIMATE_CASE, VECTOR_CASE, PLOT_CASE, SCALE_CASE, SCALE50_CASE)
ANIMATE_FRAMES = 120
ANIMATE_SIZES = ((800, 600), (1600, 1200))
ANIMATE_FORMATS = ("mp4", "gif")
ANIMATE_WORKERS = (1, 2)
# Targets on llvmpipe, 2 cores: frames per second at 800x600 to MP4 with one worker, and a
# whole run's time over the sum of its frames' bench frame times (draw up to finish()).
ANIMATE_FPS_TARGET = 10.0
ANIMATE_OVERHEAD_TARGET = 3.0


def bench_frame_times(scene, style, views) -> list[float]:
    """Each view's bench frame time (draw up to ``finish()``, as ``time_frame``) with one warm
    renderer: what a run's wall time is compared with."""
    times = []
    with scene.renderer(style, views[0].camera) as renderer:
        time_frame(renderer)  # warm-up
        for view in views:
            renderer.set_camera(view.camera)
            renderer.set_light(view.light)
            times.append(time_frame(renderer))
    return times


def bench_animate(progress: Task | None = None) -> dict:
    """A 120-frame turntable of the bunny at 800x600 and 1600x1200, to MP4 and to GIF, with one
    worker and two: frames per second, the time split into render (draw up to finish),
    read-back and encoding, and the run over the sum of its frames' bench frame times."""
    import tempfile
    from pathlib import Path

    from .animation import camera_views, AnimationOptions
    from .animation.frames import write_frames
    from .animation.output import check_output, open_output

    scene = MeshScene(bunny())
    runs = []
    total_runs = len(ANIMATE_SIZES) * len(ANIMATE_FORMATS) * len(ANIMATE_WORKERS)
    for size in ANIMATE_SIZES:
        style, camera = resolve("stipple", Camera(size=size))
        views = camera_views(AnimationOptions(frames=ANIMATE_FRAMES), camera, style.light)
        frame_sum = sum(bench_frame_times(scene, style, views))
        for fmt in ANIMATE_FORMATS:
            for workers in ANIMATE_WORKERS:
                with tempfile.TemporaryDirectory() as folder:
                    path = Path(folder) / f"turntable.{fmt}"
                    kind = check_output(path, size)
                    sink = open_output(path, kind, size, 30.0, len(views))
                    timings = write_frames(scene, style, views, sink, meta={}, workers=workers,
                                           progress=False)
                    file_bytes = path.stat().st_size
                fps = timings.frames / timings.wall_s
                overhead = timings.wall_s / frame_sum
                run = {"size": f"{size[0]}x{size[1]}", "format": fmt, "workers": workers,
                       "frames": timings.frames, "wall_s": round(timings.wall_s, 3),
                       "fps": round(fps, 2), "render_s": round(timings.render_s, 3),
                       "readback_s": round(timings.readback_s, 3),
                       "encode_s": round(timings.encode_s, 3),
                       "frame_times_sum_s": round(frame_sum, 3),
                       "run_over_frame_times": round(overhead, 3),
                       "file_bytes": file_bytes,
                       "overhead_target": ANIMATE_OVERHEAD_TARGET,
                       "overhead_met": overhead <= ANIMATE_OVERHEAD_TARGET}
                if size == ANIMATE_SIZES[0] and fmt == "mp4" and workers == 1:
                    run.update(fps_target=ANIMATE_FPS_TARGET,
                               fps_met=fps >= ANIMATE_FPS_TARGET)
                runs.append(run)
                if progress is not None:
                    progress(len(runs), total_runs)
    return {"animation": f"bunny turntable, {ANIMATE_FRAMES} frames, stipple preset",
            "timing": "wall clock of the whole write (renderers made, frames drawn, read back "
                      "and encoded, file moved into place); with two workers render and "
                      "read-back are summed over the workers' frames, encoding is the parent's",
            "runs": runs}


def run_bench(repeat: int = 15, size: str = "1600x1200",
              progress: bool | Progress | None = False,
              cases: tuple[str, ...] = CASES) -> dict:
    from .bench_vector import bench_plot_order, bench_vector

    dims = parse_size(size)
    known = CASES + EXTRA_CASES
    unknown = [c for c in cases if c not in known]
    if unknown:
        raise UsageError(f"--case must be one of {', '.join(known)} or all, "
                         f"got {unknown[0]!r}")
    caps = capabilities()
    meshes = {"bunny": bunny, "dense": dense_mesh}
    report = {
        "renderer": caps.renderer,
        "gl_version": caps.version,
        "python": platform.python_version(),
        "cores": os.cpu_count(),
        # what else the machine was doing: runs at a load above its cores are noisy
        "load_average_at_start": round(os.getloadavg()[0], 2),
        "size": f"{dims[0]}x{dims[1]}",
        "repeat": repeat,
        "cases_run": list(cases),
        "timing": "wall clock around ctx.finish(), modes interleaved; passes timed alone with "
                  "finish() after each",
        "added_cost": "(t_mode - t_stipple) / t_plain",
        "cases": [],
    }
    with progress_for(progress) as shown:
        for case in cases:
            with shown.task(f"bench {case}") as task:
                if case in VOLUME_CASES:
                    result = bench_volume(case, dims, repeat, task)
                elif case == ANIMATE_CASE:
                    result = bench_animate(task)
                elif case == VECTOR_CASE:
                    result = bench_vector(dims, repeat, task)
                elif case == PLOT_CASE:
                    result = bench_plot_order(dims, task)
                elif case in SCALE_SPHERES:
                    result = bench_scale(case, dims, task)
                else:
                    result = bench_surface(meshes[case](), case, dims, repeat, task)
            report["cases"].append(result)
    report["load_average_at_end"] = round(os.getloadavg()[0], 2)
    return report
