"""Plot order and line clean-up through vpype's library: ``linesort`` (its greedy nearest-
neighbour ordering, with reversal of lines) per layer for ``--plot-order``, with its two-opt
passes for ``--plot-two-opt``, and
``LineCollection.merge`` to join the traced pieces of one line end to end.

Coordinates stay output pixels; vpype takes plain numbers as pixels too.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .drawing import DotLayer, VectorDrawing


def _to_lines(polylines) -> list[np.ndarray]:
    return [np.asarray(p[:, 0] + 1j * p[:, 1], dtype=np.complex128) for p in polylines]


def _from_lines(lines) -> tuple[np.ndarray, ...]:
    return tuple(np.column_stack([line.real, line.imag]) for line in lines)


def _linesort(lines: list[np.ndarray], flip: bool, two_opt: bool = False) -> list[np.ndarray]:
    import vpype
    import vpype_cli

    if len(lines) < 2:
        return lines
    document = vpype.Document(vpype.LineCollection(lines))
    command = "linesort" + ("" if flip else " --no-flip") + (" --two-opt" if two_opt else "")
    document = vpype_cli.execute(command, document)
    return list(document.layers[1].lines)


def dot_order(centres: np.ndarray, two_opt: bool = False) -> np.ndarray:
    """The order that vpype's linesort draws dots at ``centres`` in, as indices: each dot a
    line of zero length, so the pen's travel is from centre to centre (a circle's outline
    starts and ends at the same point of it: the same travel)."""
    if len(centres) < 2:
        return np.arange(len(centres))
    points = centres[:, 0] + 1j * centres[:, 1]
    where = defaultdict(list)  # a centre to the dots there (two may share one)
    for index, point in enumerate(points.tolist()):
        where[point].append(index)
    for indices in where.values():
        indices.reverse()
    sorted_lines = _linesort([np.array([p, p]) for p in points], flip=False, two_opt=two_opt)
    return np.array([where[complex(line[0])].pop() for line in sorted_lines], dtype=np.int64)


def merge_lines(polylines, tolerance: float) -> tuple[np.ndarray, ...]:
    """Polylines whose ends lie within ``tolerance`` joined into one (reversing where that
    joins them), by vpype's linemerge."""
    import vpype

    collection = vpype.LineCollection(_to_lines(polylines))
    collection.merge(tolerance=tolerance, flip=True)
    return _from_lines(collection.lines)


def plot_ordered(drawing: VectorDrawing, two_opt: bool = False) -> VectorDrawing:
    """The drawing with each layer's dots and lines in vpype's plot order (``two_opt``: with
    its two-opt passes after the greedy sort)."""
    layers = {}
    for name in ("black", "grey"):
        layer: DotLayer = getattr(drawing, name)
        layers[name] = layer.take(dot_order(layer.centres, two_opt))
    lines = _from_lines(_linesort(_to_lines(drawing.lines), flip=True, two_opt=two_opt))
    return drawing.replace(lines=lines, **layers)
