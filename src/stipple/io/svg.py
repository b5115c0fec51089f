"""SVG writer for ``VectorDrawing``: dots as ``<circle>`` elements (or short round-capped
strokes with ``plot_dot="point"``), lines as stroked paths, non-white paper as filled paths,
in Inkscape layer groups that vpype reads as its layers (``LAYERS``: dots 1, lines 2, grey 3,
fills 4).

The page is ``width`` × ``height`` in millimetres where the drawing has a DPI, in px
otherwise, over a ``viewBox`` in output pixels, so the file scales and its coordinates are the
raster picture's. Numbers are written to 1/100 of a pixel; the same drawing and options give
the same bytes.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from ..vector.drawing import LAYER_PAINT_ORDER, LAYERS, DotLayer, VectorDrawing
from ..vector.options import VectorOptions

SVG_NS = "http://www.w3.org/2000/svg"
INKSCAPE_NS = "http://www.inkscape.org/namespaces/inkscape"
CLIP_ID = "outline"
# plot_dot="point": the stroke's length over the dot diameter; long enough that a plotter
# lowers the pen, short enough that the round caps make a disc
POINT_STROKE = 0.05


def _number(value: float) -> str:
    text = f"{round(float(value), 2) + 0.0:.2f}".rstrip("0").rstrip(".")
    return text if text != "-0" else "0"


def _numbers(values: np.ndarray) -> list[str]:
    rounded = np.round(np.asarray(values, dtype=np.float64), 2) + 0.0  # no -0
    return [f"{v:.2f}".rstrip("0").rstrip(".") for v in rounded.ravel().tolist()]


def _colour(brightness: float) -> str:
    level = int(round(min(max(brightness, 0.0), 1.0) * 255))
    return f"#{level:02x}{level:02x}{level:02x}"


def path_data(polylines: Iterable[np.ndarray], closed: bool = False) -> str:
    """``d`` for polylines: ``M x y L x y x y ...`` each (``Z`` closing each where closed)."""
    parts = []
    for line in polylines:
        numbers = _numbers(line)
        points = [f"{numbers[i]} {numbers[i + 1]}" for i in range(0, len(numbers), 2)]
        parts.append("M" + points[0] + ("L" + " ".join(points[1:]) if len(points) > 1 else "")
                     + ("Z" if closed else ""))
    return "".join(parts)


def _layer(name: str, body: list[str], attributes: str = "") -> list[str]:
    if not body:
        return []
    head = (f'<g id="layer{LAYERS[name]}" inkscape:groupmode="layer" '
            f'inkscape:label="{name}"{attributes}>')
    return [head, *body, "</g>"]


def _dots(layer: DotLayer, diameter: float, plot_dot: str) -> list[str]:
    centres = _numbers(layer.centres)
    clip = f' clip-path="url(#{CLIP_ID})"'
    out = []
    if plot_dot == "circle":
        radius = _number(diameter / 2.0)
        for i, clipped in enumerate(layer.clipped.tolist()):
            out.append(f'<circle cx="{centres[2 * i]}" cy="{centres[2 * i + 1]}" r="{radius}"'
                       f'{clip if clipped else ""}/>')
    else:
        length = _number(diameter * POINT_STROKE)
        for i, clipped in enumerate(layer.clipped.tolist()):
            out.append(f'<path d="M{centres[2 * i]} {centres[2 * i + 1]}h{length}"'
                       f'{clip if clipped else ""}/>')
    return out


def _dot_attributes(colour: str, diameter: float, plot_dot: str) -> str:
    if plot_dot == "circle":
        return f' fill="{colour}" stroke="none"'
    return (f' fill="none" stroke="{colour}" stroke-width="{_number(diameter)}" '
            'stroke-linecap="round"')


def svg_text(drawing: VectorDrawing, options: VectorOptions) -> str:
    if options.plot_order or options.plot_two_opt:
        from ..vector.order import plot_ordered

        drawing = plot_ordered(drawing, two_opt=options.plot_two_opt)
    width, height = drawing.size
    page = drawing.page_size_mm()
    if page is not None:
        page_width, page_height = (f"{page[0]:.3f}mm", f"{page[1]:.3f}mm")
    else:
        page_width, page_height = f"{width}px", f"{height}px"
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<svg xmlns="{SVG_NS}" xmlns:inkscape="{INKSCAPE_NS}" version="1.1" '
             f'width="{page_width}" height="{page_height}" viewBox="0 0 {width} {height}">']
    if drawing.black.clipped.any() or drawing.grey.clipped.any():
        lines += [f'<defs><clipPath id="{CLIP_ID}" clipPathUnits="userSpaceOnUse">',
                  f'<path d="{path_data(drawing.outline, closed=True)}" '
                  'clip-rule="evenodd"/>', "</clipPath></defs>"]
    diameter = drawing.dot_diameter
    layers = {
        "fills": [f'<path d="{path_data(outlines, closed=True)}" fill="{_colour(brightness)}" '
                  'fill-rule="evenodd" stroke="none"/>'
                  for brightness, outlines in sorted(drawing.fills.items(), reverse=True)
                  if outlines],
        "grey": _dots(drawing.grey, diameter, options.plot_dot),
        "dots": _dots(drawing.black, diameter, options.plot_dot),
        "lines": [f'<path d="{path_data([line])}"/>' for line in drawing.lines],
    }
    attributes = {
        "fills": "",
        "grey": _dot_attributes(_colour(0.5), diameter, options.plot_dot),
        "dots": _dot_attributes(_colour(0.0), diameter, options.plot_dot),
        "lines": (f' fill="none" stroke="{_colour(drawing.line_grey)}" '
                  f'stroke-width="{_number(drawing.line_width)}" stroke-linecap="round" '
                  'stroke-linejoin="round"'),
    }
    for name in LAYER_PAINT_ORDER:
        lines += _layer(name, layers[name], attributes[name])
    lines.append("</svg>")
    return "\n".join(lines) + "\n"


def svg_bytes(drawing: VectorDrawing, options: VectorOptions) -> bytes:
    return svg_text(drawing, options).encode("utf-8")
