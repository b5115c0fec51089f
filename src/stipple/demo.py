"""``stipple demo``: the built-in samples into one folder: the bunny in every preset, the stent
CT as an iso surface and by direct volume rendering, and the skull CT as an iso surface."""

from __future__ import annotations

from pathlib import Path

from .camera import parse_size
from .errors import OutputError
from .progress import Progress, progress_for
from .render import render
from .samples import SKULL_VIEW, STENT_VIEWS, bunny, skull_ct, stent_ct
from .style import preset_names


def demo_pictures() -> list[str]:
    """The names of the pictures ``run_demo`` writes, in order (without .png)."""
    return ([f"bunny-{name}" for name in preset_names()] + list(STENT_VIEWS)
            + ["skull-iso"])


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
        overall = shown.task("demo", total=len(demo_pictures()))

        def save(image, name: str) -> None:
            written.append(image.save(folder / f"{name}.png"))
            overall.update(len(written))

        mesh = bunny()
        for name in preset_names():
            save(render(mesh, name, size=(width, height), progress=shown), f"bunny-{name}")
        field = prepare_field(stent_ct())  # loaded and normalised once for both views
        for name, view in STENT_VIEWS.items():
            save(render_volume(field, size=(width, height), progress=shown, **view), name)
        save(render_volume(skull_ct(), size=(width, height), progress=shown, **SKULL_VIEW),
             "skull-iso")
        overall.finish()
    return written
