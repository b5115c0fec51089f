"""A description of the look parameters for the viewer's panel, written from the dataclasses.

The panel is generated from this, so a field added to ``Style`` (or ``Camera``, or
``VolumeOptions``) appears in the viewer without code in two places: its name, flag, help, default
and what values it takes. ``defines`` holds, for every combination of the style fields that
change the shaders' compile-time switches, the switches ``passes.shading.style_defines`` gives,
so the page compiles the same variants as the Python renderer.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

from ..camera import camera_fields, parse_size
from ..passes.shading import style_defines
from ..style import (AA_COUNTS, AA_MODES, Style, load_style, option_flag, parse_aa, parse_bool,
                     parse_length, preset_description, preset_names, style_fields)

SCHEMA_VERSION = 1


def _json_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_json_value(v) for v in value]
    return value


def aa_values() -> list[str]:
    """Every normalised ``--aa`` value."""
    values = []
    for mode in AA_MODES:
        counts = AA_COUNTS.get(mode)
        values += [f"{mode}:{count}" for count in counts] if counts else [mode]
    return values


def describe_field(f: dataclasses.Field) -> dict[str, Any]:
    """Name, flag, help, default and the kind of value of one option field."""
    meta = f.metadata
    parse = meta["parse"]
    out: dict[str, Any] = {"name": f.name, "flag": option_flag(f), "help": meta["help"],
                           "metavar": meta["metavar"], "default": _json_value(f.default),
                           "negatable": bool(meta.get("negatable")),
                           "multiple": bool(meta.get("multiple"))}
    choices = getattr(parse, "choices", None)
    if choices:
        out.update(kind="choice", choices=list(choices))
    elif parse is parse_bool:
        out.update(kind="bool")
    elif parse is parse_length:
        out.update(kind="length")
    elif parse is parse_aa:
        out.update(kind="aa", choices=aa_values())
    elif parse is parse_size:
        out.update(kind="size")
    elif getattr(parse, "kind", None) in ("float", "int"):
        out.update(kind=parse.kind, min=parse.lo, max=parse.hi, min_open=bool(parse.lo_open))
    elif getattr(parse, "__name__", "") == "parse_window":  # stipple.volume: LO:HI or none
        out.update(kind="span")
    elif meta.get("multiple"):  # --range: repeatable text values
        out.update(kind="list")
    elif (isinstance(f.default, tuple) and f.default
          and all(isinstance(v, float) for v in f.default)):
        out.update(kind="vector", length=len(f.default))
    else:
        out.update(kind="text")
    return out


def _finite_values(description: dict[str, Any]) -> list[Any] | None:
    if description["kind"] in ("choice", "aa"):
        return list(description["choices"])
    if description["kind"] == "bool":
        return [False, True]
    return None


def _switches(style: Style) -> dict[str, Any]:
    """The defines of ``style`` that are set: True, or a value as the text ``define_lines``
    writes for it (``1.8``, ``64``), so the page's ``#define`` lines are Python's byte for byte
    (a float the page would print as an integer stays a float in GLSL)."""
    return {k: v if v is True else str(v) for k, v in style_defines(style).items()
            if v is not False and v is not None}


def define_table() -> dict[str, Any]:
    """The compile-time switches of every style, keyed by the fields that select them.

    A field takes part where changing it changes ``style_defines`` for the default style or a
    preset; the table then covers every combination of those fields' values."""
    described = {name: describe_field(f) for name, f in style_fields().items()}
    finite = {name: values for name, d in described.items()
              if (values := _finite_values(d)) is not None}
    bases = [Style()] + [load_style(name) for name in preset_names()]
    keys = [name for name, values in finite.items()
            if any(_switches(base.replace(**{name: v})) != _switches(base)
                   for base in bases for v in values)]
    table = {}
    for combination in itertools.product(*(finite[k] for k in keys)):
        style = Style().replace(**dict(zip(keys, combination)))
        table["|".join(str(v) for v in combination)] = _switches(style)
    return {"keys": keys, "table": table}


def viewer_schema() -> dict[str, Any]:
    """Everything the panel is generated from, and the constants the page's passes share with
    Python's."""
    from ..calibration import SIZES
    from ..passes.dots import BORDER, EMPTY, THIN_ROUNDS, TILE_ROOM
    from ..passes.shading import (DENSEST_SPACING, FINER_COPIES_FROM, FINEST_CELL_PIXELS,
                                  TONE_DEFINES, lattice_rotation)
    from ..pointset import CELLS
    from ..passes.volume_pass import MAX_RANGES
    from ..render import ZOOM_IN_ROOM
    from ..style import DOT_PIXELS_RANGE
    from ..volume import volume_fields
    from ..volume.field import BRICK_SIZE

    return {
        "version": SCHEMA_VERSION,
        "style": [describe_field(f) for f in style_fields().values()],
        "camera": [describe_field(f) for f in camera_fields().values()],
        "volume": [describe_field(f) for f in volume_fields().values()],
        "presets": {name: {"description": preset_description(name),
                           "style": _json_value(load_style(name).to_dict())}
                    for name in preset_names()},
        "defines": define_table(),
        # what the page's volume code and round-dot passes must agree with Python on
        "constants": {
            "MAX_RANGES": MAX_RANGES, "BRICK_SIZE": BRICK_SIZE,
            # passes/dots.py: the tile textures' empty border and empty value, the thinning
            # rounds, the share of a tile's room proposals may fill
            "DOT_BORDER": BORDER, "DOT_EMPTY": EMPTY, "THIN_ROUNDS": THIN_ROUNDS,
            "TILE_ROOM": TILE_ROOM,
            # passes/shading.py: the style's defines the dot passes get for lib/dot_tone.glsl
            "TONE_DEFINES": list(TONE_DEFINES),
            # passes/shading.py lattice_rotation, row-major; what render.py dot_cell picks the
            # finest cells from: the point set's cells per period, the finest spacing searched
            # (in pixels, and in dot diameters for large dots), the headroom for closer views;
            # and where render.py close_up starts the search's close-up variant
            "LATTICE_ROTATION": [float(v) for v in lattice_rotation().ravel()],
            "DOT_CELLS": CELLS, "FINEST_CELL_PIXELS": FINEST_CELL_PIXELS,
            "DENSEST_SPACING": DENSEST_SPACING, "ZOOM_IN_ROOM": ZOOM_IN_ROOM,
            "FINER_COPIES_FROM": FINER_COPIES_FROM,
            "DOT_PIXELS_RANGE": list(DOT_PIXELS_RANGE),
            # calibration.py: the dot sizes the tone is measured at
            "CALIBRATION_SIZES": [float(v) for v in SIZES],
        },
    }
