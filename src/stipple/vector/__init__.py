"""Vector output for pen plotters and print: a render's visible dots as circles, its lines as
stroked paths, written as SVG or PDF (``render(..., vector=True)`` gives a ``VectorDrawing``).
"""

from .drawing import LAYERS, DotLayer, VectorDrawing
from .options import PLOT_DOTS, VectorOptions, vector_fields

__all__ = ["LAYERS", "DotLayer", "PLOT_DOTS", "VectorDrawing", "VectorOptions",
           "vector_fields", "vector_drawing", "check_vector_style"]


def __getattr__(name):
    # extraction pulls in moderngl and scikit-image: only when a drawing is made
    if name in ("vector_drawing", "check_vector_style"):
        from . import extract
        return getattr(extract, name)
    raise AttributeError(name)
