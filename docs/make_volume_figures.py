"""Render the pictures of docs/volumes.md: the built-in stent CT and the CGAL skull, each as an
iso surface and by direct volume rendering.

    python docs/make_volume_figures.py              # writes docs/images/volume-*.png
    python docs/make_volume_figures.py --print      # the equivalent `stipple volume` commands

The skull is the built-in src/stipple/data/skull.nrrd (CC0, CGAL 5.5 demo data).
"""

from __future__ import annotations

import sys
from pathlib import Path

import stipple
from stipple.samples import stent_ct
from stipple.volume import prepare_field

HERE = Path(__file__).parent / "images"
SKULL = Path(__file__).resolve().parents[1] / "src" / "stipple" / "data" / "skull.nrrd"

# name -> (volume, keyword arguments of stipple.render_volume); the same names as the flags
FIGURES = {
    "volume-stent-iso": ("stent", dict(ranges=["600:"], silhouettes=True, zoom=1.3,
                                       size=(480, 640))),
    "volume-stent-dvr": ("stent", dict(mode="dvr", ranges=["250:600=0.05", "600:=1.0"],
                                       zoom=1.3, size=(480, 640))),
    "volume-stent-vessels": ("stent", dict(ranges=["250:"], view=(90, 0), silhouettes=True,
                                           size=(480, 640))),
    "volume-skull-iso": ("skull", dict(view=(30, 10), silhouettes=True, size=(480, 480))),
    "volume-skull-dvr": ("skull", dict(mode="dvr", ranges=["1.5:3=0.04", "3:=0.6"],
                                       view=(30, 10), size=(480, 480))),
}


def command(name: str) -> str:
    """The `stipple volume` command line that draws figure ``name``."""
    source, options = FIGURES[name]
    words = ["stipple", "volume", "src/stipple/data/stent.nrrd" if source == "stent"
             else "src/stipple/data/skull.nrrd", "-o", f"{name}.png"]
    for key, value in options.items():
        flag = "--range" if key == "ranges" else "--" + key.replace("_", "-")
        if value is True:
            words.append(flag)
        elif key == "ranges":
            for item in value:
                words += [flag, item]
        elif key == "size":
            words += [flag, f"{value[0]}x{value[1]}"]
        elif isinstance(value, tuple):
            words += [flag, ",".join(f"{v:g}" for v in value)]
        else:
            words += [flag, f"{value:g}" if isinstance(value, float) else str(value)]
    return " ".join(words)


def main() -> None:
    if "--print" in sys.argv[1:]:
        for name in FIGURES:
            print(command(name))
        return
    HERE.mkdir(exist_ok=True)
    sources = {"stent": prepare_field(stent_ct())}
    if SKULL.exists():
        sources["skull"] = prepare_field(stipple.load_volume(SKULL))
    else:
        print(f"note: {SKULL} is missing: skipping the skull figures", file=sys.stderr)
    for name, (source, options) in FIGURES.items():
        if source in sources:
            image = stipple.render_volume(sources[source], progress=False, **options)
            print(image.save(HERE / f"{name}.png"))


if __name__ == "__main__":
    main()
