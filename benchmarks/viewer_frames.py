"""Frame times of the viewer in headless Chromium: ``python benchmarks/viewer_frames.py``.

The built-in bunny at 1280x720 (``--size``), served by ``stipple view``, drawn by the page in
each mode; modes are interleaved (a few frames of each, round after round) so that a machine
getting slower or faster affects all alike. A frame is every pass of the page up to a one-pixel
read that waits for the GPU (the wall clock); beside it, the page's GPU timer query
(EXT_disjoint_timer_query_webgl2) where the browser offers one. The modes are those of
``stipple bench``: round dots of the ``stipple`` preset (the default look) and their variants,
the paper's texel dots (preset ``paper``), the other presets as they ship; for the round-dot
modes each pass is also timed on its own (where the time goes). Prints JSON (medians, spreads,
frames per second, ratios to plain shading); ``-o`` also writes it to a file; ``--readme`` puts
the table generated from a JSON file into README.md, between its viewer-bench markers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

# mode -> the preset (``style``, default ``stipple``) and the Style fields set on top of it
MODES = {
    "plain": {"tone": "plain"},
    "round": {},
    "round-white": {"noise": "white"},
    "round-silhouettes": {"silhouettes": True},
    "round-analytic": {"aa": "analytic"},
    "round-ssaa:2": {"aa": "ssaa:2"},
    "texel": {"style": "paper"},
    "texel-tangent:8": {"style": "paper", "aa": "tangent:8"},
    "charcoal-preset": {"style": "charcoal"},
    "pen-ink-preset": {"style": "pen-ink"},
    "three-tone-preset": {"style": "three-tone"},
    # everything on that keeps one G-buffer the output's size: round dots with analytic edges,
    # silhouettes, gamma lighting
    "everything": {"silhouettes": True, "aa": "analytic", "lighting": "gamma", "gamma": 2.0},
}
PASS_MODES = ("round", "round-silhouettes", "everything")  # timed pass by pass too
TARGET_FPS = 15


def preset_and_fields(mode: str) -> tuple[str, dict]:
    fields = dict(MODES[mode])
    return fields.pop("style", "stipple"), fields


def summarize(ms: list[float]) -> dict:
    ms = sorted(ms)
    q = statistics.quantiles(ms, n=4)
    median = statistics.median(ms)
    return {"median_ms": round(median, 2), "iqr_ms": round(q[2] - q[0], 2),
            "fps": round(1000.0 / median, 1), "n": len(ms)}


def python_renderers(size: tuple[int, int]) -> dict:
    """The Python renderer on the same mesh, style and size, as a baseline measured in the same
    rounds (its ratio to the viewer holds however busy the machine is)."""
    from stipple.io.mesh import bunny
    from stipple.render import SurfaceRenderer, resolve

    mesh = bunny()
    renderers = {}
    for mode in MODES:
        preset, fields = preset_and_fields(mode)
        style, camera = resolve(preset, None, size=size, **fields)
        renderers[mode] = SurfaceRenderer(mesh, style, camera)
    return renderers


def time_python(renderer, frames: int) -> list[float]:
    import time

    times = []
    for _ in range(frames):
        start = time.perf_counter()
        renderer.draw()
        renderer.finish()
        times.append((time.perf_counter() - start) * 1000)
    return times


def run(size: tuple[int, int], rounds: int, frames: int) -> dict:
    from viewer_browser import ViewerPage, chromium, stipple_view

    wall = {mode: [] for mode in MODES}
    gpu = {mode: [] for mode in MODES}
    python = {mode: [] for mode in MODES}
    passes = {mode: {} for mode in PASS_MODES}
    load_at_start = os.getloadavg()  # before the run's own browser and renderers load it
    baseline = python_renderers(size)
    for renderer in baseline.values():
        time_python(renderer, 1)  # warm-up
    with stipple_view() as (_process, url), chromium(viewport=size) as context:
        page = ViewerPage(context, url, size)
        renderer = page.js("""() => {
            const gl = window.stipple.viewer.gl;
            const info = gl.getExtension('WEBGL_debug_renderer_info');
            return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
        }""")
        browser = context.browser.version if context.browser else ""
        timer = page.js("() => window.stipple.viewer.timer.kind")
        for mode in MODES:  # warm-up: compile every variant, make every target
            apply(page, mode)
            page.js("n => window.stipple.timeFrames(n)", 2)
        for _ in range(rounds):
            for mode in MODES:
                apply(page, mode)
                page.js("n => window.stipple.timeFrames(n)", 1)  # a new pipeline's first frame
                times = page.js("n => window.stipple.timeFrames(n)", frames)
                wall[mode] += times["wall"]
                if times["gpu"] is not None:
                    gpu[mode].append(times["gpu"])
                python[mode] += time_python(baseline[mode], frames)
                if mode in PASS_MODES:
                    for name, ms in page.js("n => window.stipple.passTimes(n)", frames).items():
                        passes[mode].setdefault(name, []).extend(ms)
        errors = page.errors
    report_modes = {}
    plain = statistics.median(wall["plain"])
    for mode in MODES:
        entry = summarize(wall[mode])
        entry["ratio_to_plain"] = round(statistics.median(wall[mode]) / plain, 3)
        if gpu[mode]:
            entry["gpu_timer_median_ms"] = round(statistics.median(gpu[mode]), 2)
        entry["python_median_ms"] = round(statistics.median(python[mode]), 2)
        entry["ratio_to_python"] = round(statistics.median(wall[mode])
                                         / statistics.median(python[mode]), 3)
        entry["style"] = MODES[mode]
        if mode in passes:  # each pass waited for on its own: their sum exceeds the frame's
            entry["passes_median_ms"] = {name: round(statistics.median(ms), 2)
                                         for name, ms in passes[mode].items()}
        report_modes[mode] = entry
    everything = report_modes["everything"]["fps"]
    return {
        "case": "built-in bunny (75,408 triangles), default framing",
        "size": f"{size[0]}x{size[1]}",
        "rounds": rounds, "frames_per_round": frames,
        "browser": f"Chromium {browser}".strip(), "renderer": renderer, "timer": timer,
        "cpus": os.cpu_count(), "machine": platform.machine(),
        "load_average": [round(v, 2) for v in load_at_start],
        "load_average_at_end": [round(v, 2) for v in os.getloadavg()],
        "modes": report_modes,
        "target": {"everything_fps_at_least": TARGET_FPS, "met": everything >= TARGET_FPS},
        "console_errors": errors,
    }


def apply(page, mode: str) -> None:
    preset, fields = preset_and_fields(mode)
    page.js("name => window.stipple.viewer.applyPreset(name)", preset)
    page.set_style(**fields)


# -- the README's table, generated from a result file ----------------------------------------

START, END = "<!-- viewer-bench:start -->", "<!-- viewer-bench:end -->"


def table(report: dict) -> str:
    lines = [
        f"Measured with `python benchmarks/viewer_frames.py -o docs/viewer-bench.json` "
        f"(`make bench-viewer`): {report['case']} at {report['size']}, {report['browser']}, "
        f"headless, WebGL2 on {report['renderer']}, {report['cpus']} cores; "
        f"{report['rounds']} interleaved rounds of {report['frames_per_round']} frames per mode, "
        "each frame waited for. Beside the viewer, the Python renderer draws the same mesh, "
        "style and size in the same rounds (EGL on the same llvmpipe)."
        + (f" Load average when it started: {', '.join(f'{v:g}' for v in report['load_average'])}"
           + (f"; when it ended: {', '.join(f'{v:g}' for v in report['load_average_at_end'])}"
              if "load_average_at_end" in report else "")
           + (" (a machine busy with other work: the figures are noisy)."
              if max(report["load_average"][0], report.get("load_average_at_end", [0])[0])
              > report["cpus"] + 1 else ".")
           if "load_average" in report else ""),
        "",
        "| mode | style | median ms (IQR) | frames per second | ratio to plain | GPU timer ms "
        "| `stipple.render` ms, same rounds |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for mode, entry in report["modes"].items():
        gpu = entry.get("gpu_timer_median_ms")
        fields = dict(entry["style"])
        what = ", ".join([f"`{fields.pop('style', 'stipple')}`"]
                         + [f"{k}={v}" for k, v in fields.items()])
        lines.append(f"| `{mode}` | {what} | {entry['median_ms']:.1f} ({entry['iqr_ms']:.1f}) | "
                     f"{entry['fps']:.1f} | {entry['ratio_to_plain']:.2f} | "
                     f"{'–' if gpu is None else f'{gpu:.1f}'} | "
                     f"{entry['python_median_ms']:.1f} |")
    passes = [(mode, entry["passes_median_ms"]) for mode, entry in report["modes"].items()
              if "passes_median_ms" in entry]
    if passes:
        lines += ["", "Where the time goes, each pass waited for on its own (median ms): "
                  + "; ".join(f"`{mode}`: " + ", ".join(f"{name} {ms:.1f}"
                                                        for name, ms in timed.items())
                              for mode, timed in passes) + "."]
    met = "met" if report["target"]["met"] else "not met"
    everything = report["modes"]["everything"]
    lines += ["", f"Target: at least {report['target']['everything_fps_at_least']} frames per "
              f"second with everything on ({met} in this run: {everything['fps']:.1f}). "
              f"With everything on the page takes {everything['ratio_to_python']:.2f}× the "
              "time of the Python renderer for the same frame in the same rounds "
              f"({everything['median_ms']:.1f} against {everything['python_median_ms']:.1f} ms)"
              + (": the frame is bound by the software rasteriser, not by the browser."
                 if everything["ratio_to_python"] < 1.15 else ".")]
    return "\n".join(lines)


def update_readme(report_path: Path, readme: Path = ROOT / "README.md") -> None:
    report = json.loads(report_path.read_text())
    text = readme.read_text()
    start, end = text.index(START) + len(START), text.index(END)
    readme.write_text(text[:start] + "\n" + table(report) + "\n" + text[end:])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("-o", "--output", type=Path)
    parser.add_argument("--readme", type=Path, metavar="JSON",
                        help="only write the table from this result file into README.md")
    args = parser.parse_args()
    if args.readme is not None:
        update_readme(args.readme)
        return 0
    width, height = (int(v) for v in args.size.lower().split("x"))
    report = run((width, height), args.rounds, args.frames)
    text = json.dumps(report, indent=2)
    if args.output is not None:
        args.output.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
