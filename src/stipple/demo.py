"""``stipple demo``: the built-in samples into one folder: the bunny in every preset, and the
stent CT as an iso surface and by direct volume rendering, and the skull CT as an iso surface."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .camera import parse_size
from .errors import OutputError
from .io.mesh import bunny
from .render import render
from .style import preset_names


def run_demo(folder: Path, size: str = "1600x1200") -> list[Path]:
    width, height = parse_size(size)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {folder}: {exc.strerror}") from None
    written = []
    mesh = bunny()
    for name in preset_names():
        image = render(mesh, name, size=(width, height))
        written.append(image.save(folder / f"bunny-{name}.png"))
    from .volume import STENT_VIEWS, prepare_field, render_volume, stent_ct

    field = prepare_field(stent_ct())  # loaded and normalised once for both views
    for name, view in STENT_VIEWS.items():
        image = render_volume(field, size=(width, height), **view)
        written.append(image.save(folder / f"{name}.png"))
    skull = resources.files("stipple").joinpath("data", "skull.nrrd")
    with resources.as_file(skull) as path:
        image = render_volume(path, size=(width, height), view=(30, 10), silhouettes=True)
    written.append(image.save(folder / "skull-iso.png"))
    return written
