"""Camera paths: the view, zoom and light of every frame of an animation.

Two kinds: a turntable (``turntable``: the azimuth turns at a constant rate about the object's
up axis, with an optional sweep of elevation and a dolly of zoom) and keyframes (``load_path``:
a TOML or JSON file of times in seconds with a view, a zoom and optionally a light). Keyframes
are joined by cubic Hermite curves whose tangents are zero at the first and last keyframe (the
camera eases in and out) and at every turning point (no overshoot past a keyframe's value);
azimuth takes the short way round between neighbours, and zoom is interpolated in log space so
a dolly moves at an even pace.

``--light-follows camera`` (the default) keeps the light where ``--light`` puts it in camera
space, as a still does; ``object`` fixes it on the object as it stands in the first frame, so a
turntable shows the object turning under a fixed lamp.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..camera import Camera, frame
from ..errors import UsageError
from ..options import parse_number, parse_vector

LIGHT_FOLLOWS = ("camera", "object")
KEYFRAME_KEYS = ("time", "view", "zoom", "light")


@dataclass(frozen=True)
class View:
    """One frame's camera, and its light direction in that frame's camera space."""

    camera: Camera
    light: tuple[float, float, float]


@dataclass(frozen=True)
class Keyframe:
    time: float                                   # seconds
    view: tuple[float, float]                     # azimuth, elevation in degrees
    zoom: float | None = None                     # None: the camera's
    light: tuple[float, float, float] | None = None  # camera space; None: the style's


def _unit(vector: Sequence[float]) -> np.ndarray:
    v = np.asarray(vector, dtype=np.float64)
    norm = float(np.linalg.norm(v))
    return v / norm if norm > 0 else np.array([0.0, 0.0, 1.0])


def view_rotation(camera: Camera) -> np.ndarray:
    """The rotation from the object's (framed) axes to camera space for ``camera``: the same
    for any object, since framing only adds a translation and a distance."""
    return frame(camera, np.zeros(3), 1.0).model_view[:3, :3]


def check_light_follows(value: Any) -> str:
    if value not in LIGHT_FOLLOWS:
        raise UsageError(f"--light-follows must be one of {', '.join(LIGHT_FOLLOWS)}, "
                         f"got {value!r}")
    return value


def _object_lights(cameras: Sequence[Camera], lights: Sequence[Sequence[float]]):
    """Camera-space lights turned into the object's frame (for ``--light-follows object``)."""
    return [view_rotation(c).T @ _unit(light) for c, light in zip(cameras, lights)]


def turntable(camera: Camera, light: Sequence[float], frames: int, *, orbit: float = 360.0,
              elevation_to: float | None = None, zoom_to: float | None = None,
              light_follows: str = "camera") -> list[View]:
    """``frames`` views turning ``orbit`` degrees of azimuth from ``camera.view``, at a
    constant rate. A whole number of turns with no sweep or dolly loops: the last frame stops
    one step short of the first, so a looping GIF has no doubled frame. Otherwise the last
    frame reaches the end values exactly."""
    frames = check_frames(frames)
    loops = (orbit != 0 and math.isclose(orbit % 360.0, 0.0, abs_tol=1e-9)
             and elevation_to is None and zoom_to is None)
    steps = frames if loops else max(frames - 1, 1)
    az0, el0 = camera.view
    el1 = el0 if elevation_to is None else elevation_to
    z0 = camera.zoom
    z1 = z0 if zoom_to is None else zoom_to
    cameras = []
    for k in range(frames):
        u = k / steps
        cameras.append(camera.replace(view=(az0 + orbit * u, el0 + (el1 - el0) * u),
                                      zoom=z0 * (z1 / z0) ** u))
    if check_light_follows(light_follows) == "object":
        held = _object_lights(cameras[:1], [light])[0]
        lights = [view_rotation(c) @ held for c in cameras]
    else:
        lights = [light] * frames
    return [View(c, tuple(float(x) for x in _unit(l))) for c, l in zip(cameras, lights)]


def check_frames(frames: Any) -> int:
    return parse_number(int, 1, 100000)(frames, "--frames")


def check_fps(fps: Any) -> float:
    return parse_number(float, 0.0, 1000.0, lo_open=True)(fps, "--fps")


# -- keyframe files ----------------------------------------------------------------------------

def _keyframe(item: Any, index: int, where: str) -> Keyframe:
    label = f"{where}: keyframe {index + 1}"
    if not isinstance(item, dict):
        raise UsageError(f"{label} must be a table with time and view")
    unknown = sorted(set(item) - set(KEYFRAME_KEYS))
    if unknown:
        raise UsageError(f"{label}: unknown key {unknown[0]!r} (known: "
                         f"{', '.join(KEYFRAME_KEYS)})")
    if "time" not in item:
        raise UsageError(f"{label} has no time")
    if "view" not in item:
        raise UsageError(f"{label} has no view")
    try:
        time = parse_number(float, 0.0)(item["time"], "time")
        view = parse_vector(item["view"], 2, "view")
        zoom = (None if item.get("zoom") is None
                else parse_number(float, 0.0, 1000.0, lo_open=True)(item["zoom"], "zoom"))
        light = None if item.get("light") is None else parse_vector(item["light"], 3, "light")
    except UsageError as exc:
        raise UsageError(f"{label}: {exc}") from None
    if light is not None and not any(light):
        raise UsageError(f"{label}: light must not be 0,0,0")
    return Keyframe(time, view, zoom, light)


def parse_keyframes(data: Any, where: str) -> list[Keyframe]:
    """Keyframes from a parsed file: a table with a ``keyframes`` list (TOML
    ``[[keyframes]]``), or in JSON a bare list."""
    if isinstance(data, dict):
        unknown = sorted(set(data) - {"keyframes"})
        if unknown:
            raise UsageError(f"{where}: unknown key {unknown[0]!r} (a path file holds "
                             "keyframes)")
        data = data.get("keyframes")
    if not isinstance(data, list) or not data:
        raise UsageError(f"{where}: no keyframes (give [[keyframes]] tables with time and "
                         "view)")
    keyframes = [_keyframe(item, i, where) for i, item in enumerate(data)]
    for i, (a, b) in enumerate(zip(keyframes, keyframes[1:])):
        if not b.time > a.time:
            raise UsageError(f"{where}: keyframe {i + 2} has time {b.time:g}, not after "
                             f"{a.time:g}: times must increase")
    return keyframes


def load_path(path: str | Path) -> list[Keyframe]:
    """The keyframes of a TOML or JSON path file (by suffix: ``.json`` is JSON, anything else
    TOML)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise UsageError(f"path file not found: {path}") from None
    except OSError as exc:
        raise UsageError(f"cannot read path file {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(f"malformed path file {path}: {first}") from None
    return parse_keyframes(data, str(path))


def _tangents(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Hermite tangents: zero at both ends (ease in and out) and where the curve turns (no
    overshoot), else the mean of the neighbouring slopes, limited as Fritsch and Carlson do so
    each span stays monotone."""
    n = len(times)
    tangents = np.zeros_like(values)
    if n < 3:
        return tangents
    slopes = np.diff(values, axis=0) / np.diff(times)[:, None]
    for i in range(1, n - 1):
        left, right = slopes[i - 1], slopes[i]
        mean = 0.5 * (left + right)
        same_sign = left * right > 0
        limit = 3.0 * np.minimum(np.abs(left), np.abs(right))
        tangents[i] = np.where(same_sign, np.sign(mean) * np.minimum(np.abs(mean), limit), 0.0)
    return tangents


def _hermite(times: np.ndarray, values: np.ndarray, tangents: np.ndarray,
             t: float) -> np.ndarray:
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    i = int(np.searchsorted(times, t, side="right")) - 1
    h = times[i + 1] - times[i]
    s = (t - times[i]) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return (h00 * values[i] + h10 * h * tangents[i] + h01 * values[i + 1]
            + h11 * h * tangents[i + 1])


def path_frame_count(keyframes: Sequence[Keyframe], fps: float) -> int:
    """Frames from the first keyframe's time to the last's, both included, at ``fps``."""
    duration = keyframes[-1].time - keyframes[0].time
    return int(math.floor(duration * fps + 1e-9)) + 1


def keyframe_views(keyframes: Sequence[Keyframe], camera: Camera, light: Sequence[float],
                   fps: float, frames: int | None = None,
                   light_follows: str = "camera") -> list[View]:
    """The views of frames at times ``t0 + k / fps``: by default from the first keyframe to
    the last; ``frames`` sets the count (the camera holds after the last keyframe)."""
    fps = check_fps(fps)
    frames = path_frame_count(keyframes, fps) if frames is None else check_frames(frames)
    check_light_follows(light_follows)
    times = np.array([k.time for k in keyframes], dtype=np.float64)
    azimuths = [keyframes[0].view[0]]
    for k in keyframes[1:]:  # the short way round: within 180 degrees of the previous
        previous = azimuths[-1]
        azimuths.append(previous + ((k.view[0] - previous + 180.0) % 360.0 - 180.0))
    keyed_cameras = [camera.replace(view=(az, k.view[1]),
                                    zoom=k.zoom if k.zoom is not None else camera.zoom)
                     for az, k in zip(azimuths, keyframes)]
    keyed_lights = [k.light if k.light is not None else tuple(light) for k in keyframes]
    if light_follows == "object":
        keyed_lights = _object_lights(keyed_cameras, keyed_lights)
    columns = np.column_stack([
        azimuths,
        [k.view[1] for k in keyframes],
        [math.log(c.zoom) for c in keyed_cameras],
        np.array([_unit(l) for l in keyed_lights]),
    ])
    tangents = _tangents(times, columns)
    views = []
    for index in range(frames):
        value = _hermite(times, columns, tangents, times[0] + index / fps)
        az, el, log_zoom = value[:3]
        cam = camera.replace(view=(float(az), float(np.clip(el, -90.0, 90.0))),
                             zoom=float(math.exp(log_zoom)))
        direction = _unit(value[3:])
        if light_follows == "object":
            direction = view_rotation(cam) @ direction
        views.append(View(cam, tuple(float(x) for x in direction)))
    return views
