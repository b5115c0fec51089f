"""``stipple demo``: the built-in samples into one folder: the bunny in every preset, as an SVG
for plotters and print (``bunny-stipple.svg``: the stipple preset with outlines, its dots as
circles and its lines as paths) and as a turntable GIF, the stent CT as an iso surface and by direct volume rendering, and the
skull CT as an iso surface."""

from __future__ import annotations

from pathlib import Path

from .camera import parse_size
from .errors import OutputError
from .progress import Progress, progress_for
from .render import render
from .samples import SKULL_VIEW, STENT_VIEWS, bunny, skull_ct, stent_ct
from .style import preset_names

# The turntable: one turn in 60 frames at 20 per second (3 s, looping), a quarter of the
# stills' width and height, so the GIF stays small.
TURNTABLE = {"frames": 60, "fps": 20.0}
TURNTABLE_NAME = "bunny-turntable.gif"
VECTOR_NAME = "bunny-stipple.svg"
VECTOR_STYLE = {"style": "stipple", "silhouettes": True}  # as the README's figure


def demo_pictures() -> list[str]:
    """The names of the stills ``run_demo`` writes, in order (without .png); the SVG of
    bunny (``VECTOR_NAME``) and the turntable GIF (``TURNTABLE_NAME``) follow them."""
    return ([f"bunny-{name}" for name in preset_names()] + list(STENT_VIEWS)
            + ["skull-iso"])


def turntable_gif(mesh, path: Path, size: tuple[int, int],
                  progress: bool | Progress | None = False) -> Path:
    """A looping GIF of ``mesh`` turning once about its up axis, in the default style."""
    from .animation import animate

    animate(mesh, size=size, view=(0.0, 10.0), **TURNTABLE).save(path, progress=progress)
    return path


def run_demo(folder: Path, size: str = "1600x1200",
             progress: bool | Progress | None = None) -> list[Path]:
    from .volume import prepare_field, render_volume

    width, height = parse_size(size)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {folder}: {exc.strerror}") from None
    written = []
    with progress_for(progress) as shown:
        overall = shown.task("demo", total=len(demo_pictures()) + 2)

        def save(image, name: str) -> None:
            written.append(image.save(folder / f"{name}.png"))
            overall.update(len(written))

        mesh = bunny()
        for name in preset_names():
            save(render(mesh, name, size=(width, height), progress=shown), f"bunny-{name}")
        written.append(render(mesh, size=(width, height), progress=shown, vector=True,
                              **VECTOR_STYLE).save(folder / VECTOR_NAME))
        overall.update(len(written))
        small = (max(16, width // 4 // 2 * 2), max(16, height // 4 // 2 * 2))
        written.append(turntable_gif(mesh, folder / TURNTABLE_NAME, small, progress=shown))
        overall.update(len(written))
        field = prepare_field(stent_ct())  # loaded and normalised once for both views
        for name, view in STENT_VIEWS.items():
            save(render_volume(field, size=(width, height), progress=shown, **view), name)
        save(render_volume(skull_ct(), size=(width, height), progress=shown, **SKULL_VIEW),
             "skull-iso")
        overall.finish()
    return written
