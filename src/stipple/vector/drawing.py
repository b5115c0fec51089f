"""``VectorDrawing``: a stipple drawing as geometry on the page, what the SVG and PDF writers
write (stipple/io/svg.py, stipple/io/pdf.py).

Coordinates are output pixels, x right and y down from the page's top-left corner (the raster
picture's own), so the drawing and the PNG of the same render lie on each other.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..image import StippleImage
from .options import VectorOptions


@dataclass(frozen=True)
class DotLayer:
    """Dots of one ink: centres (n, 2), the share of each disc the raster shows (0.5 to 1),
    and whether the outline cuts it (``clipped``: drawn clipped to the object's outline)."""

    centres: np.ndarray
    visible: np.ndarray
    clipped: np.ndarray

    @classmethod
    def empty(cls) -> "DotLayer":
        return cls(np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=bool))

    def __len__(self) -> int:
        return len(self.centres)

    def take(self, order: np.ndarray) -> "DotLayer":
        return DotLayer(self.centres[order], self.visible[order], self.clipped[order])

    def replace(self, **changes: Any) -> "DotLayer":
        return dataclasses.replace(self, **changes)


# Layers as Inkscape and vpype read them: (name, vpype layer number); written bottom to top in
# the order of LAYER_PAINT_ORDER.
LAYERS = {"dots": 1, "lines": 2, "grey": 3, "fills": 4}
LAYER_PAINT_ORDER = ("fills", "grey", "dots", "lines")


@dataclass(frozen=True)
class VectorDrawing:
    """The dots, lines and filled areas of one render, in output pixels.

    ``black`` and ``grey`` are the dot layers (grey: three-tone's light half); ``lines`` the
    silhouettes and creases as polylines, ``line_width`` wide, of brightness ``line_grey``
    (0 black); ``fills`` the areas of paper that are not white, by brightness: three-tone's
    grey paper (0.5) and solid ink in the deepest shadow (0.0), as outlines filled even-odd;
    ``outline`` the object's outline, which partly hidden dots are clipped to. ``image`` is
    the raster picture of the same draw.
    """

    size: tuple[int, int]
    dpi: float | None
    dot_diameter: float
    black: DotLayer
    grey: DotLayer = field(default_factory=DotLayer.empty)
    lines: tuple[np.ndarray, ...] = ()
    line_width: float = 0.0
    line_grey: float = 0.0
    fills: dict[float, tuple[np.ndarray, ...]] = field(default_factory=dict)
    outline: tuple[np.ndarray, ...] = ()
    image: StippleImage | None = None

    @property
    def circle_count(self) -> int:
        """Dots written, both inks."""
        return len(self.black) + len(self.grey)

    def replace(self, **changes: Any) -> "VectorDrawing":
        return dataclasses.replace(self, **changes)

    def page_size_mm(self) -> tuple[float, float] | None:
        """The page in millimetres, where the drawing has a DPI."""
        if not self.dpi:
            return None
        return (self.size[0] / self.dpi * 25.4, self.size[1] / self.dpi * 25.4)

    def svg(self, options: VectorOptions | None = None, **overrides: Any) -> str:
        """The drawing as SVG text (``VectorOptions`` fields as keywords)."""
        from ..io.svg import svg_text

        return svg_text(self, _options(options, overrides))

    def pdf(self, options: VectorOptions | None = None, **overrides: Any) -> bytes:
        """The drawing as a PDF document, of the page size ``svg`` gives."""
        from ..io.pdf import pdf_bytes

        return pdf_bytes(self, _options(options, overrides))

    def save(self, path: str | os.PathLike, dpi: float | None = None,
             options: VectorOptions | None = None, **overrides: Any) -> Path:
        """Write .svg or .pdf (the drawing), or .png/.tif/.tiff (the raster picture of the
        same draw), atomically; ``dpi`` replaces the drawing's own for the page size."""
        from ..io.writers import vector_writer, write_vector

        path = Path(path)
        writer = vector_writer(path)
        drawing = self if dpi is None else self.replace(dpi=dpi)
        if writer is None:
            if overrides or options is not None:
                raise_plot_options_need_vector(path)
            return self.image.save(path, dpi=dpi)
        return write_vector(drawing, path, _options(options, overrides))

    def __repr__(self) -> str:
        return (f"VectorDrawing({self.size[0]}x{self.size[1]}, {len(self.black)} dots, "
                f"{len(self.grey)} grey, {len(self.lines)} lines)")


def _options(options: VectorOptions | None, overrides: dict[str, Any]) -> VectorOptions:
    return (options or VectorOptions()).replace(**overrides)


def raise_plot_options_need_vector(path: Path) -> None:
    from ..errors import UsageError

    raise UsageError(f"--plot-order, --plot-two-opt and --plot-dot apply to .svg and .pdf "
                     f"output, not to {path}")
