"""Render the README's pictures of the dots themselves:

- ``dots-1to1.png``: the same crop of the bunny at 1:1, the default round dots beside the
  paper's texel dots (the ``paper`` preset), each 360 x 240 pixels of an 800 x 600 render;
- ``dots-print.png``: a 1:1 crop of a print render, 600 dpi with 0.3 mm dots in the pen-ink
  preset (the render is 3200 x 2400 pixels, 13.5 x 10.2 cm; the crop 600 x 400 pixels,
  25 x 17 mm).

    python docs/make_dot_figures.py
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

import stipple
from stipple.io.mesh import bunny

HERE = Path(__file__).parent / "images"
GAP = 8  # white pixels between the two crops


def crop(picture, box) -> np.ndarray:
    x, y, width, height = box
    return np.asarray(picture)[y:y + height, x:x + width]


def labelled(pixels: np.ndarray, label: str) -> Image.Image:
    """The crop with a caption strip under it (PIL's default bitmap font, drawn at 1:1)."""
    height, width = pixels.shape
    canvas = Image.new("L", (width, height + 16), 255)
    canvas.paste(Image.fromarray(pixels), (0, 0))
    ImageDraw.Draw(canvas).text((2, height + 3), label, fill=0)
    return canvas


def main() -> None:
    HERE.mkdir(exist_ok=True)
    mesh = bunny()
    box = (300, 220, 360, 240)
    pictures = [(stipple.render(mesh, size=(800, 600)), "round dots (default), 3 px"),
                (stipple.render(mesh, "paper", size=(800, 600)),
                 "the paper's texel dots (--style paper)")]
    crops = [labelled(crop(picture, box), label) for picture, label in pictures]
    side = Image.new("L", (sum(c.width for c in crops) + GAP, crops[0].height), 255)
    side.paste(crops[0], (0, 0))
    side.paste(crops[1], (crops[0].width + GAP, 0))
    side.save(HERE / "dots-1to1.png")
    print(HERE / "dots-1to1.png")

    printed = stipple.render(mesh, "pen-ink", size=(3200, 2400), dpi=600, dot_size="0.3mm")
    labelled(crop(printed, (1450, 950, 600, 400)),
             "600 dpi, 0.3 mm dots, pen-ink: 25 x 17 mm at 1:1").save(HERE / "dots-print.png")
    print(HERE / "dots-print.png")


if __name__ == "__main__":
    main()
