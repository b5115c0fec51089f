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

import platform
import statistics
import sys
import time
from typing import Callable

from .camera import Camera, parse_size
from .gpu.context import capabilities
from .io.mesh import bunny
from .render import Renderer, SurfaceRenderer, resolve

PLAIN = "plain"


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
                     tick: Callable[[], None] | None = None) -> dict[str, list[float]]:
    for renderer in renderers.values():  # warm-up: compile, upload, first-touch the targets
        time_frame(renderer)
    samples: dict[str, list[float]] = {name: [] for name in renderers}
    for _ in range(repeat):
        for name, renderer in renderers.items():
            samples[name].append(time_frame(renderer))
        if tick:
            tick()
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
    """Mode name -> Style/Camera overrides, for the surface cases."""
    return {
        PLAIN: {"tone": "plain"},
        "stipple": {},
        "stipple-linear": {"noise_filter": "linear"},
    }


def bench_surface(mesh, name: str, size: tuple[int, int], repeat: int, progress: bool) -> dict:
    renderers = {}
    for mode, overrides in surface_modes(size).items():
        style, camera = resolve("stipple", Camera(size=size), **overrides)
        renderers[mode] = SurfaceRenderer(mesh, style, camera)
    tick = (lambda: print(".", end="", file=sys.stderr, flush=True)) if progress else None
    try:
        samples = time_interleaved(renderers, repeat, tick)
        extra = time_readback(renderers["stipple"], max(3, repeat // 3))
    finally:
        for renderer in renderers.values():
            renderer.release()
    if progress:
        print(file=sys.stderr)
    return {"mesh": name, "triangles": mesh.triangle_count, "modes": mode_report(samples),
            **extra}


def run_bench(repeat: int = 15, size: str = "1600x1200", progress: bool = False) -> dict:
    dims = parse_size(size)
    caps = capabilities()
    report = {
        "renderer": caps.renderer,
        "gl_version": caps.version,
        "python": platform.python_version(),
        "size": f"{dims[0]}x{dims[1]}",
        "repeat": repeat,
        "timing": "wall clock around ctx.finish(), modes interleaved",
        "cases": [bench_surface(bunny(), "bunny", dims, repeat, progress)],
    }
    return report
