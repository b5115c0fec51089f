"""Screen-space halftones of a shade image: the dithers a user might reach for instead of
stippling, which docs/quality.md and the coherence tests compare with. Both are fixed to the
screen, not to the object: under motion their pattern is drawn afresh every frame.

Shades are 0..1 (1 paper); results are uint8, 0 ink and 255 paper.
"""

from __future__ import annotations

import numpy as np


def bayer_matrix(order: int = 3) -> np.ndarray:
    """The 2^order x 2^order ordered-dither thresholds, (k + 0.5) / n^2 in Bayer's order."""
    matrix = np.zeros((1, 1), dtype=np.int64)
    for _ in range(order):
        matrix = np.block([[4 * matrix, 4 * matrix + 2], [4 * matrix + 3, 4 * matrix + 1]])
    return (matrix + 0.5) / matrix.size


def bayer(shade: np.ndarray, order: int = 3) -> np.ndarray:
    """Ordered (Bayer) dithering: paper where the shade exceeds the tiled threshold."""
    shade = np.asarray(shade, dtype=np.float64)
    thresholds = bayer_matrix(order)
    reps = (-(-shade.shape[0] // thresholds.shape[0]), -(-shade.shape[1] // thresholds.shape[1]))
    tiled = np.tile(thresholds, reps)[:shade.shape[0], :shade.shape[1]]
    return np.where(shade > tiled, 255, 0).astype(np.uint8)


def floyd_steinberg(shade: np.ndarray) -> np.ndarray:
    """Floyd-Steinberg error diffusion into black and white, rows left to right."""
    image = np.asarray(shade, dtype=np.float64).copy()
    height, width = image.shape
    out = np.empty((height, width), dtype=np.uint8)
    for y in range(height):
        row = image[y]
        below = image[y + 1] if y + 1 < height else None
        for x in range(width):
            old = row[x]
            new = 1.0 if old >= 0.5 else 0.0
            out[y, x] = 255 if new else 0
            error = old - new
            if x + 1 < width:
                row[x + 1] += error * 7 / 16
            if below is not None:
                if x > 0:
                    below[x - 1] += error * 3 / 16
                below[x] += error * 5 / 16
                if x + 1 < width:
                    below[x + 1] += error / 16
    return out
