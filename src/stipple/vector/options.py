"""``VectorOptions``: how a vector drawing is written for a pen plotter (``--plot-order``,
``--plot-two-opt``, ``--plot-dot``). Like ``Style`` its fields carry the CLI's help and
parsers, so ``stipple render`` and ``stipple volume`` build these flags from them; they apply
to .svg and .pdf only.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import UsageError
from ..options import option, parse_bool, parse_choice, parse_option_fields

PLOT_DOTS = ("circle", "point")


@dataclass(frozen=True)
class VectorOptions:
    """How the dots and lines of a ``VectorDrawing`` are written."""

    plot_order: bool = option(
        False, parse_bool,
        ".svg/.pdf: order the dots and lines of each layer to shorten the pen's travel between "
        "them (vpype's linesort), instead of the renderer's tile order", negatable=True)
    plot_two_opt: bool = option(
        False, parse_bool,
        ".svg/.pdf: the plot order, then vpype's two-opt passes over it (linesort --two-opt): "
        "a shorter route still, for minutes where the plot order alone takes seconds on a "
        "large drawing", negatable=True)
    plot_dot: str = option(
        "circle", parse_choice(PLOT_DOTS),
        ".svg/.pdf: each dot as a filled circle of the dot's size (a plotter draws its "
        "outline), or point: a short round-capped stroke that a pen turns into a dot",
        "|".join(PLOT_DOTS))

    def __post_init__(self):
        parse_option_fields(self)

    def replace(self, **changes: Any) -> "VectorOptions":
        unknown = sorted(set(changes) - set(vector_fields()))
        if unknown:
            raise UsageError(f"unknown vector output parameter {unknown[0]!r}")
        return dataclasses.replace(self, **changes)


def vector_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(VectorOptions)}
