"""``stipple demo``: the built-in samples into one folder: the bunny in every preset and as a
turntable GIF, the stent CT as an iso surface and by direct volume rendering, and the skull CT
as an iso surface."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .camera import parse_size
from .errors import OutputError
from .io.mesh import bunny
from .render import render
from .style import preset_names


# The turntable: one turn in 60 frames at 20 per second (3 s, looping), a quarter of the
# stills' width and height, so the GIF stays small.
TURNTABLE = {"frames": 60, "fps": 20.0}


def turntable_gif(mesh, path: Path, size: tuple[int, int]) -> Path:
    """A looping GIF of ``mesh`` turning once about its up axis, in the default style."""
    from .animation import animate

    animate(mesh, size=size, view=(0.0, 10.0), **TURNTABLE).save(path)
    return path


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
    small = (max(16, width // 4 // 2 * 2), max(16, height // 4 // 2 * 2))
    written.append(turntable_gif(mesh, folder / "bunny-turntable.gif", small))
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
