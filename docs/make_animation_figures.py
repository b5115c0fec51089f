"""Render the README's turntable: the built-in bunny as a looping GIF, as `stipple demo`
writes it.

    python docs/make_animation_figures.py
"""

from pathlib import Path

from stipple.demo import turntable_gif
from stipple.samples import bunny

HERE = Path(__file__).parent / "images"


def main() -> None:
    HERE.mkdir(exist_ok=True)
    print(turntable_gif(bunny(), HERE / "bunny-turntable.gif", (400, 300)))


if __name__ == "__main__":
    main()
