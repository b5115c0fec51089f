"""The look of a drawing: one ``Style`` dataclass, the single source of truth for every parameter.

The CLI builds its flags from these fields (name, help text, parser), the presets in
``stipple/presets`` are TOML files of the same fields, and a viewer can read the same names, so a
parameter is defined once, here.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import UsageError
from .noise import NOISE_RES_RANGE
# The option machinery and value parsers, re-exported for code that imported them from here.
from .options import (length_to_pixels, option, option_flag, option_name,  # noqa: F401
                      parse_bool, parse_choice, parse_length, parse_number,
                      parse_option_fields, parse_vector)


# Anti-aliasing modes (paper section 3.2 and beyond) and the sample counts each accepts.
AA_COUNTS = {"ssaa": (2, 3, 4), "msaa": (2, 4, 8, 16), "tangent": (4, 8, 16)}
AA_DEFAULT_COUNT = {"ssaa": 2, "msaa": 4, "tangent": 8}
AA_MODES = ("none", "ssaa", "msaa", "tangent", "analytic")


def parse_aa(value: Any, what: str) -> str:
    """``none``, ``ssaa:K``, ``msaa:K``, ``tangent:N`` or ``analytic``, normalised (a bare
    ``ssaa`` gets its default count)."""
    usage = "none, ssaa:K (K 2-4), msaa:K, tangent:N (N 4, 8 or 16) or analytic"
    if not isinstance(value, str):
        raise UsageError(f"{what} must be {usage}, got {value!r}")
    text = value.strip().lower()
    mode, _, count = text.partition(":")
    if mode not in AA_MODES:
        raise UsageError(f"{what} must be {usage}, got {value!r}")
    if mode in ("none", "analytic"):
        if count:
            raise UsageError(f"{what} {mode} takes no count, got {value!r}")
        return mode
    if not count:
        return f"{mode}:{AA_DEFAULT_COUNT[mode]}"
    if not count.isdigit() or int(count) not in AA_COUNTS[mode]:
        allowed = ", ".join(str(c) for c in AA_COUNTS[mode])
        raise UsageError(f"{what} {mode}:K needs K in {allowed}, got {value!r}")
    return f"{mode}:{int(count)}"


def aa_mode(aa: str) -> tuple[str, int]:
    """``"ssaa:3"`` -> ``("ssaa", 3)``; modes without a count give 1."""
    mode, _, count = aa.partition(":")
    return mode, int(count) if count else 1


TONES = ("stipple", "three-tone", "plain")
DOT_KINDS = ("round", "texel")
NOISE_KINDS = ("blue", "white")
DOT_SCALINGS = ("screen", "object")
DOT_PIXELS_RANGE = (1.0, 64.0)
LIGHTING_MODELS = ("linear", "gamma")
SHADING = ("fragment", "vertex")
NOISE_FILTERS = ("nearest", "linear")
DEFAULT_GAMMA = 1.0


@dataclass(frozen=True)
class Style:
    """Every parameter of the look. Defaults: round blue-noise dots of one size on the page,
    with the linear lighting of paper section 3.1 (the ``paper`` preset is the bare method)."""

    tone: str = option("stipple", parse_choice(TONES),
                       "stipple: black dots; three-tone: paper, grey and ink; plain: the "
                       "continuous shade, unstippled", "MODE")
    # lighting and gamma default to None, "not given": __post_init__ makes them linear and
    # 1.0, or the gamma model where a gamma is given without a model (Style(gamma=2.7))
    lighting: str = option(None, parse_choice(LIGHTING_MODELS),
                           "linear: I = a + max(L.N,0) d; gamma: I = a + ((L.N+1)/2)^alpha d",
                           "MODEL")
    gamma: float = option(None, parse_number(float, 0.0, 20.0, lo_open=True),
                          "alpha of the gamma lighting model (giving it selects that model)",
                          "ALPHA")
    ambient: float = option(0.1, parse_number(float, 0.0, 1.0), "ambient product a", "A")
    diffuse: float = option(0.9, parse_number(float, 0.0, 1.0), "diffuse product d", "D")
    light: tuple[float, float, float] = option(
        (-1.0, 1.0, 1.0), lambda v, w: parse_vector(v, 3, w),
        "direction toward the light in camera space (x right, y up, z toward the viewer)",
        "X,Y,Z")
    shading: str = option("fragment", parse_choice(SHADING),
                          "evaluate lighting per fragment or per vertex (Gouraud)", "WHERE")
    flat: bool = option(False, parse_bool, "shade with face normals instead of smooth ones",
                        negatable=True)
    dots: str = option("round", parse_choice(DOT_KINDS),
                       "round: discs of one size on the page, centred on points fixed to the "
                       "object; texel: the paper's stipple test per texel of the solid noise",
                       "KIND")
    noise: str = option("blue", parse_choice(NOISE_KINDS),
                        "blue: evenly spaced dots (a relaxed point set with progressive ranks, "
                        "or a blue-noise texture for texel dots); white: independent random "
                        "values, as in the paper", "KIND")
    dot_scaling: str = option("screen", parse_choice(DOT_SCALINGS),
                              "screen: dots keep their size on the page at any distance, "
                              "added or removed as the object grows or shrinks; object: dots "
                              "scale with the object, as in the paper", "HOW")
    noise_res: int = option(128, parse_number(int, *NOISE_RES_RANGE),
                            "texel dots: noise texture resolution N (N^3 texels, 8..256)", "N")
    noise_filter: str = option("nearest", parse_choice(NOISE_FILTERS),
                               "texel dots: noise texture filtering", "FILTER")
    noise_scale: float | None = option(None, parse_number(float, 0.0, 1e6, lo_open=True),
                                       "texel dots: texels across the object; overrides "
                                       "--dot-size", "TEXELS")
    dot_size: float | str = option(3.0, parse_length,
                                   "round dots: the diameter of a dot; texel dots: one noise "
                                   "texel (at the default framing with --dot-scaling object); in "
                                   "pixels (1 to 64) or with a unit (0.3mm, needs --dpi)",
                                   "LENGTH")
    seed: int = option(0, parse_number(int, 0, 2**32 - 1), "noise seed", "SEED")
    transparent: bool = option(False, parse_bool, "transparent background instead of white paper",
                               negatable=True)
    aa: str = option("none", parse_aa,
                     "anti-aliased dots: ssaa:K renders K times larger and filters down (K 2-4); "
                     "msaa:K the driver's multisampling, shaded per sample; tangent:N averages N "
                     "stipple tests on a disc in the tangent plane (N 4, 8, 16; paper section "
                     "3.2); analytic filters each dot over the pixel's footprint in the noise",
                     "none|ssaa:K|msaa:K|tangent:N|analytic")
    aa_radius: float = option(0.5, parse_number(float, 0.0, 8.0, lo_open=True),
                              "radius of the tangent-plane disc of --aa tangent:N, in noise texels",
                              "TEXELS")
    silhouettes: bool = option(False, parse_bool,
                               "outlines and creases from the normal and depth maps (paper "
                               "section 4)", negatable=True)
    line_width: float | str = option(1.5, parse_length,
                                     "outline width in output pixels, or with a unit (0.2mm, "
                                     "needs --dpi)", "LENGTH")
    line_darkness: float = option(1.0, parse_number(float, 0.0, 1.0),
                                  "ink of the outlines: 1 black, 0 none", "D")
    edge_normal: float = option(1.0, parse_number(float, 0.0, 2.0, lo_open=True),
                                "crease threshold: length of the difference of the unit normals "
                                "across a line (1 is 60 degrees, 1.41 a right angle)", "T")
    edge_depth: float = option(0.02, parse_number(float, 0.0, 10.0, lo_open=True),
                               "occlusion threshold: distance off the neighbour's tangent plane, "
                               "relative to the depth (grazing planes draw no lines)", "T")

    def __post_init__(self):
        if self.lighting is None:  # a gamma given alone selects the gamma model
            object.__setattr__(self, "lighting", "linear" if self.gamma is None else "gamma")
        if self.gamma is None:
            object.__setattr__(self, "gamma", DEFAULT_GAMMA)
        parse_option_fields(self)

    def replace(self, **changes: Any) -> "Style":
        """A copy with some fields changed; ``gamma`` alone also selects the gamma model, by
        the same rule as the constructor's."""
        unknown = sorted(set(changes) - set(style_fields()))
        if unknown:
            raise UsageError(f"unknown style parameter {unknown[0]!r}")
        if "gamma" in changes:
            changes.setdefault("lighting", None)  # "not given": __post_init__ decides
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


def style_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(Style)}


# -- presets and style files -----------------------------------------------------------------

def preset_names() -> list[str]:
    folder = resources.files("stipple").joinpath("presets")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _style_from_mapping(data: Any, where: str) -> Style:
    if not isinstance(data, dict):
        raise UsageError(f"{where}: a style file must hold a table of parameters")
    data = {str(k).replace("-", "_"): v for k, v in data.items()}
    data.pop("description", None)
    known = style_fields()
    for key in data:
        if key not in known:
            raise UsageError(f"{where}: unknown style parameter {key!r} "
                             f"(known: {', '.join(sorted(known))})")
    try:
        return Style(**data)  # a lone gamma selects the gamma model
    except UsageError as exc:
        raise UsageError(f"{where}: {exc}") from None


def looks_like_path(name: str) -> bool:
    return "/" in name or "\\" in name or name.endswith((".toml", ".json"))


def load_style(name_or_path: str | Path | Style | None) -> Style:
    """A preset by name, a TOML/JSON style file by path, or a Style as it is."""
    if name_or_path is None:
        return Style()
    if isinstance(name_or_path, Style):
        return name_or_path
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or looks_like_path(text):
        path = Path(text)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            raise UsageError(f"style file not found: {path}") from None
        except OSError as exc:
            raise UsageError(f"cannot read style file {path}: {exc.strerror}") from None
        try:
            if path.suffix == ".json":
                data = json.loads(raw.decode("utf-8"))
            else:
                data = tomllib.loads(raw.decode("utf-8"))
        except (ValueError, UnicodeDecodeError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise UsageError(f"malformed style file {path}: {first}") from None
        return _style_from_mapping(data, str(path))
    if text not in preset_names():
        raise UsageError(f"unknown style {text!r} (presets: {', '.join(preset_names())}; "
                         "or give a path to a .toml or .json file)")
    return _style_from_mapping(_preset_data(text), f"preset {text}")


def _preset_data(name: str) -> dict[str, Any]:
    return tomllib.loads(resources.files("stipple").joinpath("presets", f"{name}.toml")
                         .read_text(encoding="utf-8"))


def preset_description(name: str) -> str:
    return str(_preset_data(name).get("description", ""))
