"""Render the pictures of docs/antialiasing-and-silhouettes.md: the anti-aliasing modes side by
side on a close-up of the bunny, and the silhouette pass on the bunny and on a cube.

    PYTHONPATH=src python docs/make_aa_figures.py
"""

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

import stipple
from stipple.io.mesh import bunny

HERE = Path(__file__).parent / "images"
MODES = ["none", "ssaa:3", "msaa:4", "tangent:8", "analytic"]
# the modes anti-alias the paper's texel dots (msaa and tangent do not apply to round dots)
TEXEL = "paper"


def labelled(tiles: list[np.ndarray], labels: list[str], gap: int = 6) -> Image.Image:
    """Tiles in a row with a caption strip under each, on white."""
    height = max(t.shape[0] for t in tiles)
    width = sum(t.shape[1] for t in tiles) + gap * (len(tiles) - 1)
    sheet = Image.new("L", (width, height + 20), 255)
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=13)  # a scalable font: the bitmap default drops spaces
    x = 0
    for tile, label in zip(tiles, labels):
        sheet.paste(Image.fromarray(tile), (x, 0))
        draw.text((x + 4, height + 3), label, fill=0, font=font)
        x += tile.shape[1] + gap
    return sheet


def aa_strip(mesh) -> Image.Image:
    """A 110x110 close-up of the bunny's back (rendered at 640x480), magnified 2x with nearest
    neighbours so each pixel's grey level can be seen."""
    tiles = []
    for aa in MODES:
        image = np.asarray(stipple.render(mesh, TEXEL, size=(640, 480), aa=aa,
                                          silhouettes=True))
        crop = image[168:278, 280:390]
        tiles.append(np.repeat(np.repeat(crop, 2, axis=0), 2, axis=1))
    return labelled(tiles, [f"--aa {aa}" for aa in MODES])


def aa_full(mesh) -> Image.Image:
    tiles = [np.asarray(stipple.render(mesh, TEXEL, size=(320, 240), aa=aa, silhouettes=True))
             for aa in MODES]
    return labelled(tiles, [f"--aa {aa}" for aa in MODES])


def silhouette_sheet(mesh) -> Image.Image:
    import trimesh
    box = trimesh.creation.box()
    size = (360, 270)
    tiles = [
        np.asarray(stipple.render(mesh, size=size)),
        np.asarray(stipple.render(mesh, size=size, silhouettes=True)),
        np.asarray(stipple.render(mesh, size=size, silhouettes=True, ambient=1.0, diffuse=0.0)),
        np.asarray(stipple.render((box.vertices, box.faces), size=size, flat=True,
                                  silhouettes=True, view=(35, 28), aa="ssaa:3",
                                  ambient=0.35, diffuse=0.65)),
    ]
    return labelled(tiles, ["stipple", "--silhouettes", "lines alone (shade 1)",
                            "cube, --flat --aa ssaa:3"])


def main() -> None:
    HERE.mkdir(exist_ok=True)
    mesh = bunny()
    for name, picture in (("aa-closeup.png", aa_strip(mesh)), ("aa-modes.png", aa_full(mesh)),
                          ("silhouettes.png", silhouette_sheet(mesh))):
        path = HERE / name
        picture.save(path, optimize=True)
        print(path)


if __name__ == "__main__":
    main()
