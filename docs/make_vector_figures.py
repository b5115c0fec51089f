"""Render the README's vector figures: the bunny as an SVG (the stipple preset with outlines,
as ``stipple demo`` writes it, at 480x360), and a close-up of the same drawing as the PNG
shows it and as the SVG draws at four times the size.

    python docs/make_vector_figures.py
"""

from __future__ import annotations

import io
from pathlib import Path

import cairosvg
from PIL import Image

import stipple
from stipple.demo import VECTOR_NAME, VECTOR_STYLE
from stipple.io.mesh import bunny

HERE = Path(__file__).parent / "images"
SIZE = (480, 360)
CLOSEUP = (100, 50, 240, 150)  # the head, in the picture's pixels
ZOOM = 4


def main() -> None:
    HERE.mkdir(exist_ok=True)
    drawing = stipple.render(bunny(), size=SIZE, vector=True, progress=False, **VECTOR_STYLE)
    print(drawing.save(HERE / VECTOR_NAME))
    raster = drawing.image.to_pil().crop(CLOSEUP)
    raster = raster.resize((raster.width * ZOOM, raster.height * ZOOM), Image.NEAREST)
    png = cairosvg.svg2png(bytestring=drawing.svg().encode(), scale=ZOOM,
                           background_color="white")
    vector = Image.open(io.BytesIO(png)).convert("L").crop(
        tuple(v * ZOOM for v in CLOSEUP))
    gap = 8
    closeup = Image.new("L", (raster.width * 2 + gap, raster.height), 255)
    closeup.paste(raster, (0, 0))
    closeup.paste(vector, (raster.width + gap, 0))
    path = HERE / "vector-closeup.png"
    closeup.save(path)
    print(path)


if __name__ == "__main__":
    main()
