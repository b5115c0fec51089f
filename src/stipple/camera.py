"""Framing, orbit and projection.

Objects arrive normalised into the unit cube (see ``io.mesh``). The camera orbits the centre of
the object's bounding sphere; at zoom 1 the sphere just fits the frame, so any view of any object
is fully in the picture.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import UsageError
from .options import option, parse_choice, parse_number, parse_option_fields, parse_vector

PROJECTIONS = ("perspective", "ortho")
UP_AXES = ("x", "y", "z")

# Object axes to frame axes, so that the object's up axis becomes the frame's +y. Both are
# rotations (determinant +1): the model stays right-handed and keeps its winding.
_UP_ROTATIONS = {
    "y": np.eye(3),
    "z": np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=float),   # z -> y, y -> -z
    "x": np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], dtype=float),   # x -> y, y -> -x
}

_SIZE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_size(value: Any, what: str = "--size") -> tuple[int, int]:
    if isinstance(value, str):
        match = _SIZE.match(value)
        if not match:
            raise UsageError(f"{what} must be WIDTHxHEIGHT, e.g. 1600x1200, got {value!r}")
        width, height = int(match.group(1)), int(match.group(2))
    else:
        try:
            width, height = (int(v) for v in value)
        except (TypeError, ValueError):
            raise UsageError(f"{what} must be WIDTHxHEIGHT, got {value!r}") from None
    if width < 1 or height < 1:
        raise UsageError(f"{what} must be at least 1x1, got {width}x{height}")
    return width, height


@dataclass(frozen=True)
class Camera:
    view: tuple[float, float] = option(
        (0.0, 0.0), lambda v, w: parse_vector(v, 2, w),
        "azimuth,elevation in degrees; 0,0 looks at the object from its +z side, positive "
        "azimuth turns toward +x, positive elevation raises toward +y", "AZ,EL")
    up: str = option("y", parse_choice(UP_AXES), "the object's up axis", "AXIS")
    zoom: float = option(1.0, parse_number(float, 0.0, 1000.0, lo_open=True),
                         "1 fits the object, 2 is twice as close", "Z")
    fov: float = option(30.0, parse_number(float, 1.0, 170.0),
                        "vertical field of view in degrees (perspective)", "DEG")
    projection: str = option("perspective", parse_choice(PROJECTIONS), "projection", "KIND")
    size: tuple[int, int] = option((1600, 1200), parse_size, "image size in pixels",
                                   "WIDTHxHEIGHT")

    def __post_init__(self):
        parse_option_fields(self)

    def replace(self, **changes: Any) -> "Camera":
        return dataclasses.replace(self, **changes)

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]


def camera_fields() -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(Camera)}


def box_corners(lo, hi) -> np.ndarray:
    """The 8 corners of the axis-aligned box [lo, hi], homogeneous: an (8, 4) array."""
    return np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])], dtype=np.float64)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    forward = target - eye
    forward /= np.linalg.norm(forward)
    side = np.cross(forward, up)
    if np.linalg.norm(side) < 1e-6:  # looking straight along up: pick another up
        side = np.cross(forward, np.array([0.0, 0.0, -1.0]))
    side /= np.linalg.norm(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(half_w: float, half_h: float, near: float, far: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 0], m[1, 1] = 1 / half_w, 1 / half_h
    m[2, 2], m[2, 3] = -2 / (far - near), -(far + near) / (far - near)
    return m


@dataclass(frozen=True)
class Framing:
    """The matrices of one view, and how large one object unit appears."""

    model_view: np.ndarray
    projection: np.ndarray
    pixels_per_unit: float  # at zoom 1, at the sphere's centre: what --dot-size is measured by
    near: float
    far: float


def frame(camera: Camera, centre: np.ndarray, radius: float) -> Framing:
    """Matrices that put the bounding sphere (``centre``, ``radius`` in object units) in view."""
    radius = max(float(radius), 1e-9)
    width, height = camera.size
    aspect = width / height
    up_rotation = np.eye(4)
    up_rotation[:3, :3] = _UP_ROTATIONS[camera.up]
    to_origin = np.eye(4)
    to_origin[:3, 3] = -np.asarray(centre, dtype=float)
    model = up_rotation @ to_origin

    az, el = (math.radians(a) for a in camera.view)
    direction = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])

    if camera.projection == "perspective":
        half_fovy = math.radians(camera.fov) / 2
        half_fovx = math.atan(math.tan(half_fovy) * aspect)
        fit_distance = radius / math.sin(min(half_fovy, half_fovx))
        distance = fit_distance / camera.zoom
        near = max(distance - radius, radius * 1e-3)
        far = distance + radius
        projection = perspective(camera.fov, aspect, near, far)
        pixels_per_unit = height / (2 * fit_distance * math.tan(half_fovy))
    else:
        fit_half_h = radius / min(1.0, aspect)
        half_h = fit_half_h / camera.zoom
        distance = 3 * radius
        near, far = distance - radius, distance + radius
        projection = orthographic(half_h * aspect, half_h, near, far)
        pixels_per_unit = height / (2 * fit_half_h)

    view = look_at(direction * distance, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    return Framing(view @ model, projection, pixels_per_unit, near, far)
