"""Render the README's style pictures: the built-in bunny in every preset.

    python docs/make_style_figures.py
"""

from pathlib import Path

import stipple
from stipple.io.mesh import bunny

HERE = Path(__file__).parent / "images"


def main() -> None:
    HERE.mkdir(exist_ok=True)
    mesh = bunny()
    for name in stipple.preset_names():
        path = stipple.render(mesh, name, size=(480, 360)).save(HERE / f"bunny-{name}.png")
        print(path)


if __name__ == "__main__":
    main()
