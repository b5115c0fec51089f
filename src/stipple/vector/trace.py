"""Pixels to paths: the centre lines of the silhouette pass's line pixels, and the outlines of
regions (the object, three-tone's grey paper, solid ink).

Coordinates are those of the picture, x right and y down, in pixels, a pixel's centre at
half-integers: (col + 0.5, row + 0.5). scikit-image does the image work (the skeleton of the
lines, the marching-squares contours of the regions, Douglas-Peucker simplification) and scipy
the smoothing; what is done here is to read the skeleton's pixels off as polylines between its
ends and junctions.
"""

from __future__ import annotations

import numpy as np

# Neighbours of a skeleton pixel, (drow, dcol): the four sides first, then the corners.
SIDES = ((-1, 0), (1, 0), (0, -1), (0, 1))
CORNERS = ((-1, -1), (-1, 1), (1, -1), (1, 1))


def _neighbour_pairs(skeleton: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The links between skeleton pixels as (pixel, neighbour) flat-index arrays, once per
    direction. A corner link is made only where neither pixel beside both is on the skeleton:
    otherwise an L-turn of three pixels would be a triangle of links, and every corner a
    junction."""
    height, width = skeleton.shape
    padded = np.pad(skeleton, 1)
    rows, cols = np.nonzero(skeleton)
    pairs = []

    def on(drow, dcol):
        return padded[rows + 1 + drow, cols + 1 + dcol]

    for drow, dcol in SIDES + CORNERS:
        linked = on(drow, dcol)
        if drow and dcol:
            linked &= ~on(drow, 0) & ~on(0, dcol)
        here = rows[linked] * width + cols[linked]
        there = (rows[linked] + drow) * width + cols[linked] + dcol
        pairs.append((here, there))
    return pairs


def skeleton_paths(mask: np.ndarray) -> list[np.ndarray]:
    """The centre lines of the pixels of ``mask`` (H×W bool, row 0 at the top) as polylines,
    each an (n, 2) array of (x, y): one polyline between two ends or junctions of the
    skeleton, or around a loop (first point repeated last). Junction pixels end every
    polyline that meets there, so merging by end points (vpype's linemerge) joins them."""
    from skimage.morphology import skeletonize

    skeleton = skeletonize(np.asarray(mask, dtype=bool))
    width = skeleton.shape[1]
    pairs = _neighbour_pairs(skeleton)
    here = np.concatenate([p[0] for p in pairs])
    there = np.concatenate([p[1] for p in pairs])
    order = np.argsort(here, kind="stable")
    here, there = here[order], there[order]
    nodes, starts, degree = np.unique(here, return_index=True, return_counts=True)
    neighbours = {int(n): there[s:s + d].tolist() for n, s, d in zip(nodes, starts, degree)}
    used: set[tuple[int, int]] = set()

    def walk(start: int, first: int) -> list[int]:
        path, previous, current = [start, first], start, first
        used.add((start, first))
        used.add((first, start))
        while len(neighbours[current]) == 2 and current != start:
            following = next((n for n in neighbours[current] if (current, n) not in used),
                             None)
            if following is None:
                break
            used.add((current, following))
            used.add((following, current))
            path.append(following)
            previous, current = current, following
        return path

    paths = []
    ends = [n for n, links in neighbours.items() if len(links) != 2]
    for node in ends:  # polylines between ends and junctions
        for neighbour in neighbours[node]:
            if (node, neighbour) not in used:
                paths.append(walk(node, neighbour))
    for node, links in neighbours.items():  # what is left are loops
        if (node, links[0]) not in used:
            paths.append(walk(node, links[0]))
    out = []
    for path in paths:
        flat = np.asarray(path)
        out.append(np.column_stack([flat % width + 0.5, flat // width + 0.5]))
    return out


def region_outlines(mask: np.ndarray) -> list[np.ndarray]:
    """The outlines of the pixels of ``mask`` as closed polygons of (x, y) along the pixels'
    edges (marching squares at half height, so a lone pixel is a diamond through its edges'
    midpoints), outer boundaries and holes alike: fill them with the even-odd rule."""
    from skimage.measure import find_contours

    padded = np.pad(np.asarray(mask, dtype=np.float32), 1)  # every contour closes
    return [np.column_stack([c[:, 1] - 0.5, c[:, 0] - 0.5])
            for c in find_contours(padded, 0.5) if len(c) >= 4]


def smooth(polyline: np.ndarray, sigma: float) -> np.ndarray:
    """The polyline's points averaged along it with a Gaussian of ``sigma`` points, which
    irons out the pixel stairs of a traced line; a loop (first point repeated last) stays
    closed, an open line keeps its ends."""
    from scipy.ndimage import gaussian_filter1d

    points = np.asarray(polyline, dtype=np.float64)
    if len(points) < 3 or sigma <= 0:
        return points
    if np.array_equal(points[0], points[-1]):
        ring = gaussian_filter1d(points[:-1], sigma, axis=0, mode="wrap")
        return np.vstack([ring, ring[:1]])
    smoothed = gaussian_filter1d(points, sigma, axis=0, mode="nearest")
    smoothed[0], smoothed[-1] = points[0], points[-1]
    return smoothed


def simplify(polyline: np.ndarray, tolerance: float) -> np.ndarray:
    """Douglas-Peucker: the fewest points that stay within ``tolerance`` of ``polyline``."""
    from skimage.measure import approximate_polygon

    return approximate_polygon(np.asarray(polyline, dtype=np.float64), tolerance)


def polyline_length(polyline: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(polyline, axis=0), axis=1).sum())
