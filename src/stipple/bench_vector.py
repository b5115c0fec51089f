"""``stipple bench --case svg``: the time to write the bunny as SVG (and PDF) against the time
to write it as PNG, from one warm renderer per style.

A path's time is one whole export with the renderer made and warm: draw, ``finish``, then for
PNG read back, encode and write; for SVG the vector drawing (ID pass, tiles read back, lines
traced) and the SVG text, written; for PDF the same converted by CairoSVG. PNG and SVG are
timed interleaved, ``repeat`` rounds; the plot-ordered SVG and the PDF, which take seconds,
``max(3, repeat // 5)`` rounds after them.

``stipple bench --case plot``: how far ``--plot-order`` and ``--plot-two-opt`` cut the pen's
travel between strokes (vpype's pen-up length of the written SVG, every layer) against the
renderer's tile order, with the dots' minimum spanning tree, which no order can beat, and the
seconds each order took; one drawing of the bunny with silhouettes.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from .camera import Camera
from .io.mesh import bunny
from .render import MeshScene, resolve

VECTOR_CASE = "svg"
PLOT_CASE = "plot"
# pen-up travel of the tile order over the plot order's, at least (issue: vector output)
PLOT_CUT_TARGET = 3.0
# SVG export time over the PNG path's, at most (issue: vector output)
SVG_RATIO_TARGET = 3.0
# (style overrides of the stipple preset) per style benchmarked
VECTOR_STYLES = {"stipple": {}, "silhouettes": {"silhouettes": True}}


def _export(renderer, kind: str, folder: Path) -> tuple[float, dict]:
    """One export of the drawn picture: seconds, and what it wrote."""
    from .vector import vector_drawing

    start = time.perf_counter()
    renderer.draw()
    renderer.finish()
    drawn = time.perf_counter()
    if kind == "png":
        path = renderer.read().save(folder / "drawing.png")
        return time.perf_counter() - start, {"bytes": path.stat().st_size}
    drawing = vector_drawing(renderer)
    traced = time.perf_counter()
    suffix = "pdf" if kind == "pdf" else "svg"
    path = drawing.save(folder / f"drawing.{suffix}", plot_order=kind == "svg-plot-order")
    end = time.perf_counter()
    return end - start, {"bytes": path.stat().st_size, "circles": drawing.circle_count,
                         "lines": len(drawing.lines), "draw_s": drawn - start,
                         "vector_drawing_s": traced - drawn, "write_s": end - traced}


def _summary(samples: list[float]) -> dict:
    ms = sorted(s * 1000 for s in samples)
    return {"median_ms": round(statistics.median(ms), 1), "min_ms": round(ms[0], 1),
            "max_ms": round(ms[-1], 1), "n": len(ms)}


def bench_vector(size: tuple[int, int], repeat: int, progress=None) -> dict:
    scene = MeshScene(bunny())
    slow_runs = max(3, repeat // 5)
    styles = {}
    with tempfile.TemporaryDirectory() as folder:
        for done, (name, overrides) in enumerate(VECTOR_STYLES.items()):
            style, camera = resolve("stipple", Camera(size=size), **overrides)
            with scene.renderer(style, camera) as renderer:
                for kind in ("png", "svg"):  # warm-up: compile, first touch, imports
                    _export(renderer, kind, Path(folder))
                samples = {"png": [], "svg": [], "svg-plot-order": [], "pdf": []}
                written = {}
                for _ in range(repeat):
                    for kind in ("png", "svg"):
                        seconds, written[kind] = _export(renderer, kind, Path(folder))
                        samples[kind].append(seconds)
                for _ in range(slow_runs):
                    for kind in ("svg-plot-order", "pdf"):
                        seconds, written[kind] = _export(renderer, kind, Path(folder))
                        samples[kind].append(seconds)
            png = statistics.median(samples["png"])
            paths = {}
            for kind, values in samples.items():
                entry = _summary(values)
                entry["ratio_to_png"] = round(statistics.median(values) / png, 3)
                entry["bytes"] = written[kind]["bytes"]
                paths[kind] = entry
            svg = written["svg"]
            styles[name] = {
                "overrides": overrides, "circles": svg["circles"], "lines": svg["lines"],
                "paths": paths,
                "svg_split_ms": {k[:-2]: round(svg[k] * 1000, 1)
                                 for k in ("draw_s", "vector_drawing_s", "write_s")},
                "target": {"svg_ratio_to_png": paths["svg"]["ratio_to_png"],
                           "target": SVG_RATIO_TARGET,
                           "met": paths["svg"]["ratio_to_png"] <= SVG_RATIO_TARGET}}
            if progress is not None:
                progress(done + 1, len(VECTOR_STYLES))
    return {"mesh": "bunny", "preset": "stipple", "repeat": repeat, "slow_repeat": slow_runs,
            "timing": "one export with the renderer warm: draw and finish, then PNG read back, "
                      "encoded and written, or the vector drawing made and SVG (PDF) written; "
                      "png and svg interleaved, svg-plot-order and pdf after them",
            "styles": styles}


def spanning_tree_length(points) -> float:
    """The length of the minimum spanning tree of ``points`` (n, 2): a route through all of them
    is a spanning tree, so no order of the dots travels less (its edges are Delaunay edges)."""
    import numpy as np
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial import Delaunay

    points = np.unique(np.asarray(points, dtype=np.float64), axis=0)
    triangles = Delaunay(points).simplices
    edges = np.unique(np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]],
                                         triangles[:, [0, 2]]]), axis=1), axis=0)
    lengths = np.hypot(*(points[edges[:, 0]] - points[edges[:, 1]]).T)
    graph = coo_matrix((lengths, (edges[:, 0], edges[:, 1])), shape=(len(points),) * 2)
    return float(minimum_spanning_tree(graph).sum())


def pen_up_travel(path: Path) -> float:
    """vpype's pen-up travel of the SVG at ``path``, over every layer, in pixels."""
    import vpype

    document = vpype.read_multilayer_svg(str(path), quantization=0.1)
    return float(sum(layer.pen_up_length()[0] for layer in document.layers.values()))


def bench_plot_order(size: tuple[int, int], progress=None) -> dict:
    from .vector import vector_drawing

    style, camera = resolve("stipple", Camera(size=size), silhouettes=True)
    orders = {"tile order": {}, "plot order": {"plot_order": True},
              "plot order and two-opt": {"plot_two_opt": True}}
    runs = {}
    with tempfile.TemporaryDirectory() as folder, \
            MeshScene(bunny()).renderer(style, camera) as renderer:
        renderer.draw()
        drawing = vector_drawing(renderer)
        for done, (name, flags) in enumerate(orders.items()):
            start = time.perf_counter()
            path = drawing.save(Path(folder) / "drawing.svg", **flags)
            seconds = time.perf_counter() - start
            runs[name] = {"flags": flags, "pen_up_px": round(pen_up_travel(path), 1),
                          "write_s": round(seconds, 2)}
            if progress is not None:
                progress(done + 1, len(orders))
    tile = runs["tile order"]["pen_up_px"]
    for run in runs.values():
        run["cut"] = round(tile / run["pen_up_px"], 3)
    bound = spanning_tree_length(drawing.black.centres)
    best = max(run["cut"] for run in runs.values())
    return {"mesh": "bunny", "preset": "stipple", "overrides": {"silhouettes": True},
            "circles": drawing.circle_count, "lines": len(drawing.lines), "orders": runs,
            "spanning_tree_px": round(bound, 1), "spanning_tree_cut": round(tile / bound, 3),
            "target": {"cut": best, "target": PLOT_CUT_TARGET, "met": best >= PLOT_CUT_TARGET},
            "timing": "one save of the same drawing per order: the order made and the SVG "
                      "written"}
