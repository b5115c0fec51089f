"""``VolumeOptions``: how scalar values become a picture, and the parsers of its values.

Like ``Style``, its fields carry the CLI's help and parsers (``stipple.options``), so
``stipple volume`` builds its flags from them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..errors import UsageError
from ..options import option, parse_bool, parse_choice, parse_number, parse_option_fields
from ..passes.volume_pass import MAX_RANGES

MODES = ("iso", "dvr")


# -- value parsers -------------------------------------------------------------------------

def _number(text: str, what: str, original: Any) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{what} must be LO:HI with numbers, got {original!r}") from None
    if math.isnan(value):
        raise UsageError(f"{what} must be LO:HI with numbers, got {original!r}")
    return value


def parse_span(value: Any, what: str, open_ends: bool) -> tuple[float, float]:
    """``"LO:HI"`` (or a pair) to two floats with LO < HI; with ``open_ends`` an empty side is
    unbounded (``"300:"`` is everything from 300 up)."""
    if isinstance(value, str):
        parts = value.split(":")
        if len(parts) != 2:
            raise UsageError(f"{what} must be LO:HI, got {value!r}")
        texts = [p.strip() for p in parts]
        if open_ends:
            lo = -math.inf if texts[0] == "" else _number(texts[0], what, value)
            hi = math.inf if texts[1] == "" else _number(texts[1], what, value)
        else:
            lo, hi = (_number(t, what, value) for t in texts)
    elif isinstance(value, (list, tuple)) and len(value) == 2:
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise UsageError(f"{what} must be LO:HI with numbers, got {value!r}") from None
        if math.isnan(lo) or math.isnan(hi):
            raise UsageError(f"{what} must be LO:HI with numbers, got {value!r}")
    else:
        raise UsageError(f"{what} must be LO:HI, got {value!r}")
    if not open_ends and not (math.isfinite(lo) and math.isfinite(hi)):
        raise UsageError(f"{what} must be LO:HI with finite numbers, got {value!r}")
    if not lo < hi:
        raise UsageError(f"{what} must have LO < HI, got {value!r}")
    return lo, hi


def parse_window(value: Any, what: str) -> tuple[float, float] | None:
    return None if value is None else parse_span(value, what, open_ends=False)


Range = tuple[float, float, "float | None"]


def _parse_range(value: Any, what: str) -> Range:
    opacity = None
    if isinstance(value, str):
        span, _, alpha = value.partition("=")
        if _:
            opacity = parse_number(float, 0.0, 1.0)(alpha.strip(), f"{what} opacity")
        lo, hi = parse_span(span, what, open_ends=True)
    elif isinstance(value, (list, tuple)) and len(value) in (2, 3):
        lo, hi = parse_span(tuple(value[:2]), what, open_ends=True)
        if len(value) == 3 and value[2] is not None:
            opacity = parse_number(float, 0.0, 1.0)(value[2], f"{what} opacity")
    else:
        raise UsageError(f"{what} must be LO:HI or LO:HI=OPACITY, got {value!r}")
    return lo, hi, opacity


def parse_ranges(value: Any, what: str) -> tuple[Range, ...]:
    """One range (``"300:3000"``, ``"300:3000=0.8"``, ``(300, 3000)``, ``(300, 3000, 0.8)``)
    or a sequence of them."""
    if value is None:
        return ()
    if isinstance(value, str):
        items = [value]
    elif (isinstance(value, (list, tuple)) and len(value) in (2, 3)
          and all(isinstance(v, (int, float)) or v is None for v in value)
          and not isinstance(value[0], bool)):
        items = [value]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        raise UsageError(f"{what} must be LO:HI or LO:HI=OPACITY, got {value!r}")
    if len(items) > MAX_RANGES:
        raise UsageError(f"at most {MAX_RANGES} {what} options, got {len(items)}")
    return tuple(_parse_range(item, what) for item in items)


@dataclass(frozen=True)
class VolumeOptions:
    """How scalar values become a picture. Values are in the data's own units (Hounsfield
    units for a CT)."""

    mode: str = option("iso", parse_choice(MODES),
                       "iso: the first entry of each ray into the ranges, drawn as a surface; "
                       "dvr: direct volume rendering, one stipple test at half opacity", "MODE")
    iso: float | None = option(None, parse_number(float),
                               "iso mode: the surface value [default: the lower end of the first "
                               "range, else the middle of the window]", "VALUE")
    window: tuple[float, float] | None = option(
        None, parse_window, "the values of interest, LO:HI: iso mode's default surface is at "
        "its middle, and dvr without ranges ramps opacity from its middle to HI [default: the "
        "data's 1st to 99th percentile]", "LO:HI")
    ranges: tuple[Range, ...] = option(
        (), parse_ranges, "a scalar range that carries stipples, repeatable; LO: or :HI are open; "
        "in dvr it may carry its own opacity, 300:3000=0.8", "LO:HI[=OPACITY]", flag="--range",
        multiple=True)
    opacity: float = option(0.3, parse_number(float, 0.0, 1.0),
                            "dvr: opacity per voxel of ranges without their own, and at the top "
                            "of the ramp used when no range is given", "ALPHA")
    step: float = option(0.5, parse_number(float, 0.05, 4.0),
                         "ray step in voxels (smaller: finer and slower)", "VOXELS")
    smooth: float = option(1.0, parse_number(float, 0.0, 4.0),
                           "blur (Gaussian sigma in voxels) of the copy that normals are taken "
                           "from, so a scan's noise does not speckle the shading; 0: the data "
                           "itself", "SIGMA")
    composite: bool = option(False, parse_bool,
                             "dvr: stipple every sample and composite them into greys, instead "
                             "of one black-or-white test per pixel", negatable=True)

    def __post_init__(self):
        parse_option_fields(self)

    def replace(self, **changes: Any) -> "VolumeOptions":
        unknown = sorted(set(changes) - set(volume_fields()))
        if unknown:
            raise UsageError(f"unknown volume parameter {unknown[0]!r}")
        return dataclasses.replace(self, **changes)


def volume_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(VolumeOptions)}


def split_overrides(overrides: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(VolumeOptions fields, the rest: Style and Camera fields)."""
    keys = set(volume_fields())
    return ({k: v for k, v in overrides.items() if k in keys},
            {k: v for k, v in overrides.items() if k not in keys})
