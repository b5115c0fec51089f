"""Measurements shared by the anti-aliasing and silhouette tests: projected geometry of simple
meshes, distances of drawn pixels to it, and golden-image checks that also see the grey levels
and the outline (a blur alone cannot tell anti-aliased dots from black-and-white ones of the
same tone, and hardly sees a thin line)."""

from __future__ import annotations

import numpy as np
import pytest

import stipple
from conftest import GOLDEN, blurred_difference, compare_golden
from stipple.camera import Camera, frame
from stipple.io.mesh import load_mesh

# The cube's 12 edges as corner pairs, corners indexed by bits (x, y, z), and its 6 faces as
# (outward normal, the four corners).
CUBE_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
CUBE_FACES = [(axis, side) for axis in range(3) for side in (0, 1)]


def project(mesh, points: np.ndarray, **camera) -> np.ndarray:
    """Object points (in the unit-cube space of ``load_mesh``) to image pixels (x right, y
    down: the rows of the array a render returns), for the framing ``render`` uses."""
    data = load_mesh(mesh)
    framing = frame(Camera(**camera), data.centre, data.radius)
    size = Camera(**camera).size
    homogeneous = np.hstack([points, np.ones((len(points), 1))])
    clip = homogeneous @ (framing.projection @ framing.model_view).T
    ndc = clip[:, :2] / clip[:, 3:4]
    x = (ndc[:, 0] * 0.5 + 0.5) * size[0]
    y = (1.0 - (ndc[:, 1] * 0.5 + 0.5)) * size[1]
    return np.stack([x, y], axis=1)


def eye_position(mesh, **camera) -> np.ndarray:
    """The camera's position in the object's unit-cube space."""
    data = load_mesh(mesh)
    framing = frame(Camera(**camera), data.centre, data.radius)
    return (np.linalg.inv(framing.model_view) @ np.array([0.0, 0.0, 0.0, 1.0]))[:3]


def cube_edges_in_view(mesh, **camera) -> tuple[list, list]:
    """(outline, inner) edges of an axis-aligned box mesh as pixel segments: outline edges
    border one visible and one hidden face, inner edges two visible faces."""
    data = load_mesh(mesh)
    lo, hi = data.positions.min(axis=0).astype(float), data.positions.max(axis=0).astype(float)
    corners = np.array([[(hi if (i >> k) & 1 else lo)[k] for k in range(3)] for i in range(8)])
    eye = eye_position(mesh, **camera)
    visible = {}
    for axis, side in CUBE_FACES:
        plane = hi[axis] if side else lo[axis]
        visible[(axis, side)] = (eye[axis] > plane) if side else (eye[axis] < plane)
    pixels = project(mesh, corners, **camera)
    outline, inner = [], []
    for a, b in CUBE_EDGES:
        axis_along = int(np.log2(a ^ b))
        faces = [(axis, (a >> axis) & 1) for axis in range(3) if axis != axis_along]
        seen = [visible[f] for f in faces]
        segment = (pixels[a], pixels[b])
        if all(seen):
            inner.append(segment)
        elif any(seen):
            outline.append(segment)
    return outline, inner


def distance_to_segments(points: np.ndarray, segments) -> np.ndarray:
    """Euclidean distance (pixels) of each (x, y) point to the nearest segment."""
    best = np.full(len(points), np.inf)
    for a, b in segments:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        ab = b - a
        t = np.clip(((points - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
        nearest = a + t[:, None] * ab
        best = np.minimum(best, np.linalg.norm(points - nearest, axis=1))
    return best


def pixel_centres(mask: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    return np.stack([xs + 0.5, ys + 0.5], axis=1)


def segment_samples(segments, step: float = 1.0, skip_ends: float = 3.0) -> np.ndarray:
    """Points every ``step`` pixels along the segments, leaving out ``skip_ends`` at each end."""
    out = []
    for a, b in segments:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        length = np.linalg.norm(b - a)
        for s in np.arange(skip_ends, length - skip_ends, step):
            out.append(a + (b - a) * s / length)
    return np.array(out)


def grey_fraction(image: np.ndarray) -> float:
    """Share of the drawing's pixels (not bare paper) that are neither ink nor paper."""
    grey = np.asarray(image)
    grey = grey if grey.ndim == 2 else grey[..., 0]
    drawing = grey < 255
    if not drawing.any():
        return 0.0
    values = grey[drawing]
    return float(((values > 0) & (values < 255)).mean())


def bunny_render(size=(320, 240), **overrides) -> np.ndarray:
    from stipple.io.mesh import bunny
    return np.asarray(stipple.render(bunny(), size=size, **overrides))


GOLDEN_TOLERANCE = 0.035  # as tests/test_surface.py: a dot moving by a pixel stays far below
GREY_TOLERANCE = 0.06     # grey-pixel share: anti-aliasing on vs off differs by 0.25 or more
OUTLINE_TOLERANCE = 0.15  # ink along the outline: lines on vs off differ by 0.35 or more, a
                          # one-pixel shift by 0.1 at most


def outline_ring(expected: np.ndarray, width: int = 3) -> np.ndarray:
    """The pixels within ``width`` inside the drawing's outer edge (found on the golden)."""
    from scipy import ndimage
    drawing = ndimage.binary_fill_holes(ndimage.binary_closing(expected < 255, iterations=3))
    return drawing & ~ndimage.binary_erosion(drawing, iterations=width)


def outline_ink(image: np.ndarray, ring: np.ndarray) -> float:
    return float((1.0 - np.asarray(image, dtype=np.float64)[ring] / 255.0).mean())


def check_golden(name: str, image: np.ndarray) -> None:
    """The blurred picture matches tests/golden/<name>.png (tone and edges), and so does its
    share of grey pixels (the anti-aliasing)."""
    from PIL import Image
    difference = compare_golden(name, image, GOLDEN_TOLERANCE)
    assert difference <= GOLDEN_TOLERANCE, (
        f"{name}: blurred difference {difference:.4f} > {GOLDEN_TOLERANCE} "
        "(pictures in tests/output/)")
    expected = np.asarray(Image.open(GOLDEN / f"{name}.png"))
    assert grey_fraction(image) == pytest.approx(grey_fraction(expected), abs=GREY_TOLERANCE), (
        f"{name}: grey-pixel share {grey_fraction(image):.3f} != golden "
        f"{grey_fraction(expected):.3f}")
    ring = outline_ring(expected)
    assert outline_ink(image, ring) == pytest.approx(outline_ink(expected, ring),
                                                     abs=OUTLINE_TOLERANCE), (
        f"{name}: ink along the outline {outline_ink(image, ring):.3f} != golden "
        f"{outline_ink(expected, ring):.3f}")


def golden_mismatch(name: str, image: np.ndarray) -> bool:
    """Whether ``check_golden`` would fail for ``image`` (to show the checks catch a break)."""
    from PIL import Image
    expected = np.asarray(Image.open(GOLDEN / f"{name}.png"))
    ring = outline_ring(expected)
    return (blurred_difference(image, expected) > GOLDEN_TOLERANCE
            or abs(grey_fraction(image) - grey_fraction(expected)) > GREY_TOLERANCE
            or abs(outline_ink(image, ring) - outline_ink(expected, ring)) > OUTLINE_TOLERANCE)
