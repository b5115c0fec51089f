"""``stipple demo``: the built-in samples in every preset, into one folder."""

from __future__ import annotations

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
    return written
