"""Option fields: a dataclass field that carries what the CLI needs to expose it (parser, help,
metavar, flag), the ``__post_init__`` that runs the parsers, and the value parsers themselves.

``Style``, ``Camera`` and ``VolumeOptions`` are built from these, and ``stipple.cli`` generates
its flags from the same fields, so a parameter, its check and its flag are written once.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import field
from typing import Any, Callable

from .errors import UsageError


# -- value parsers shared by the CLI, the style files and the API -----------------------------

def parse_vector(text: Any, n: int, what: str) -> tuple[float, ...]:
    """``"x,y,z"`` (or a sequence) to a tuple of ``n`` finite floats."""
    if isinstance(text, str):
        parts = [p.strip() for p in text.split(",")]
    elif isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        raise UsageError(f"{what} must be {n} comma-separated numbers, got {text!r}")
    try:
        values = tuple(float(p) for p in parts)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise UsageError(f"{what} must be {n} comma-separated finite numbers, got {text!r}")
    return values


def parse_choice(choices: tuple[str, ...]) -> Callable[[Any, str], str]:
    def parse(value: Any, what: str) -> str:
        if value not in choices:
            raise UsageError(f"{what} must be one of {', '.join(choices)}, got {value!r}")
        return value
    parse.choices = choices
    return parse


def parse_number(kind: type, lo: float | None = None, hi: float | None = None,
                 lo_open: bool = False) -> Callable[[Any, str], Any]:
    def parse(value: Any, what: str):
        if isinstance(value, bool):
            raise UsageError(f"{what} must be a number, got {value!r}")
        try:
            number = kind(value) if kind is float else int(str(value), 10)
        except (TypeError, ValueError):
            raise UsageError(f"{what} must be {'an integer' if kind is int else 'a number'}, "
                             f"got {value!r}") from None
        if kind is float and not math.isfinite(number):
            raise UsageError(f"{what} must be finite, got {value!r}")
        if lo is not None and (number < lo or (lo_open and number == lo)):
            raise UsageError(f"{what} must be {'>' if lo_open else '>='} {lo:g}, got {value}")
        if hi is not None and number > hi:
            raise UsageError(f"{what} must be <= {hi:g}, got {value}")
        return number
    # what the bounds are, for a description of the fields (the viewer's panel)
    parse.kind, parse.lo, parse.hi, parse.lo_open = kind.__name__, lo, hi, lo_open
    return parse


def parse_bool(value: Any, what: str) -> bool:
    if isinstance(value, bool):
        return value
    raise UsageError(f"{what} must be true or false, got {value!r}")


_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(px|mm|in)?\s*$")


def parse_length(value: Any, what: str) -> float | str:
    """A length in output pixels (``1.5``, ``"1.5px"``) or in print units (``"0.2mm"``,
    ``"0.01in"``), which need a DPI to become pixels."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        text = repr(float(value))
    elif isinstance(value, str):
        text = value
    else:
        raise UsageError(f"{what} must be a length such as 1.5, 1.5px or 0.2mm, got {value!r}")
    match = _LENGTH.match(text)
    if not match or float(match.group(1)) <= 0:
        raise UsageError(f"{what} must be a positive length such as 1.5, 1.5px or 0.2mm, "
                         f"got {value!r}")
    number, unit = float(match.group(1)), match.group(2) or "px"
    return number if unit == "px" else f"{match.group(1)}{unit}"


def length_to_pixels(value: float | str, dpi: float | None, what: str) -> float:
    if isinstance(value, (int, float)):
        return float(value)
    number, unit = float(value[:-2]), value[-2:]
    if dpi is None:
        raise UsageError(f"{what} {value} is in print units: give --dpi to turn it into pixels")
    return number / 25.4 * dpi if unit == "mm" else number * dpi


# -- option fields ------------------------------------------------------------------------

def option(default: Any, parse: Callable[[Any, str], Any], help: str, metavar: str = "",
           flag: str | None = None, negatable: bool = False, multiple: bool = False):
    """A field of Style, Camera or VolumeOptions with what the CLI needs to expose it: its
    parser, help text and metavar; ``flag`` where it is not ``--field-name``, ``negatable``
    for a --x/--no-x pair, ``multiple`` for a repeatable flag."""
    return field(default=default, metadata={
        "parse": parse, "help": help, "metavar": metavar, "flag": flag, "negatable": negatable,
        "multiple": multiple})


def parse_option_fields(options: Any) -> None:
    """Run every field's parser on its value, naming the flag in errors; for the frozen
    dataclasses' ``__post_init__``. A field left at a default of None stays None."""
    for f in dataclasses.fields(options):
        value = getattr(options, f.name)
        if value is None and f.default is None:
            continue
        object.__setattr__(options, f.name, f.metadata["parse"](value, option_flag(f)))


def option_name(field_name: str) -> str:
    return "--" + field_name.replace("_", "-")


def option_flag(f: dataclasses.Field) -> str:
    """The CLI flag of an option field."""
    return f.metadata.get("flag") or option_name(f.name)
