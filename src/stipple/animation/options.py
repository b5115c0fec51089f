"""``AnimationOptions``: how the camera moves, and how fast the animation plays. Like ``Style``
its fields carry the CLI's help and parsers, so ``stipple animate`` builds its flags from them.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

from ..errors import UsageError
from ..options import option, parse_choice, parse_number, parse_option_fields
from .path import LIGHT_FOLLOWS

DEFAULT_FRAMES = 120
DEFAULT_ORBIT = 360.0


def _path_file(value: Any, what: str) -> str:
    if not isinstance(value, (str, os.PathLike)):
        raise UsageError(f"{what} must be a file name, got {value!r}")
    return os.fspath(value)


@dataclass(frozen=True)
class AnimationOptions:
    """How the camera moves, and how fast the animation plays."""

    frames: int | None = option(
        None, parse_number(int, 1, 100000),
        f"number of frames [default: {DEFAULT_FRAMES}, or with --path from its first keyframe "
        "to its last at --fps]", "N")
    fps: float = option(30.0, parse_number(float, 0.0, 1000.0, lo_open=True),
                        "frames per second of the video", "F")
    orbit: float | None = option(
        None, parse_number(float, -36000.0, 36000.0),
        f"turntable: degrees of azimuth turned about the --up axis over the animation "
        f"[default: {DEFAULT_ORBIT:g}]", "DEG")
    elevation_to: float | None = option(
        None, parse_number(float, -90.0, 90.0),
        "turntable: sweep the elevation from --view's to EL by the last frame", "EL")
    zoom_to: float | None = option(
        None, parse_number(float, 0.0, 1000.0, lo_open=True),
        "turntable: dolly from --zoom to Z by the last frame", "Z")
    path: str | None = option(
        None, _path_file,
        "camera keyframes, a TOML or JSON file of [[keyframes]] with time (seconds), view "
        "(AZ,EL), and optionally zoom and light; instead of a turntable", "FILE")
    light_follows: str = option(
        "camera", parse_choice(LIGHT_FOLLOWS),
        "camera: the light stays where --light puts it in camera space; object: it stays "
        "fixed on the object as lit in the first frame", "camera|object")

    def __post_init__(self):
        parse_option_fields(self)
        if self.path is not None:
            given = [f for f in ("orbit", "elevation_to", "zoom_to")
                     if getattr(self, f) is not None]
            if given:
                raise UsageError(f"--{given[0].replace('_', '-')} describes a turntable: "
                                 "give it or --path, not both")

    def replace(self, **changes: Any) -> "AnimationOptions":
        return dataclasses.replace(self, **changes)


def animation_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(AnimationOptions)}


