"""Drawing the frames of a camera path: one renderer re-framed frame by frame in this process,
or N worker processes, each with its own EGL context and renderer, whose frames are written in
order. A frame depends only on its view (never on the frames before it), so the frames of any
number of workers are byte-identical to one worker's.
"""

from __future__ import annotations

import multiprocessing
import signal
import threading
import time
from collections import deque
from contextlib import closing, contextmanager
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

from ..errors import StippleError, UsageError
from ..image import StippleImage
from ..progress import Progress, progress_for
from ..render import Renderer, Scene
from ..style import Style
from .path import View

MAX_WORKERS = 64


@dataclass
class Frame:
    index: int
    image: StippleImage
    depth: np.ndarray | None
    record: dict[str, Any]      # the camera, light and matrices it was drawn with
    render_s: float = 0.0       # draw up to ctx.finish()
    readback_s: float = 0.0     # pixels (and depth) back to the CPU


@dataclass
class Timings:
    """Where an animation's time went, in seconds (the benchmark reads it)."""

    frames: int = 0
    render_s: float = 0.0
    readback_s: float = 0.0
    encode_s: float = 0.0
    wall_s: float = 0.0
    per_frame_render_s: list[float] = field(default_factory=list)


def _record(renderer: Renderer, view: View) -> dict[str, Any]:
    camera = renderer.camera
    return {"view": list(camera.view), "zoom": camera.zoom, "up": camera.up,
            "fov": camera.fov, "projection": camera.projection,
            "light": list(view.light),
            "model_view": renderer.framing.model_view.ravel().tolist(),
            "projection_matrix": renderer.framing.projection.ravel().tolist()}


def draw_view(renderer: Renderer, index: int, view: View, depth: bool) -> Frame:
    """Frame ``index``: the renderer re-framed for ``view``, drawn and read back."""
    start = time.perf_counter()
    renderer.set_camera(view.camera)
    renderer.set_light(view.light)
    renderer.draw()
    renderer.finish()
    drawn = time.perf_counter()
    image = renderer.read()
    depth_map = renderer.read_depth() if depth else None
    done = time.perf_counter()
    return Frame(index, image, depth_map, _record(renderer, view), drawn - start, done - drawn)


def frames_here(scene: Scene, style: Style, views: Sequence[View], dpi: float | None = None,
                depth: bool = False) -> Iterator[Frame]:
    """The frames, drawn by one renderer in this process."""
    with scene.renderer(style, views[0].camera, dpi) as renderer:
        for index, view in enumerate(views):
            yield draw_view(renderer, index, view, depth)


# -- worker processes --------------------------------------------------------------------------

_worker: dict[str, Any] = {}


def _start_worker(scene: Scene, style: Style, camera, dpi: float | None, depth: bool) -> None:
    # Ctrl-C reaches the whole process group: the parent alone handles it and stops the pool
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        _worker.update(renderer=scene.renderer(style, camera, dpi), depth=depth)
    except StippleError as exc:  # no driver, a size beyond it: the parent says it in one line
        _worker["error"] = exc


def _draw_in_worker(index: int, view: View) -> Frame:
    if "error" in _worker:
        raise _worker["error"]
    return draw_view(_worker["renderer"], index, view, _worker["depth"])


def frames_in_workers(scene: Scene, style: Style, views: Sequence[View], workers: int,
                      dpi: float | None = None, depth: bool = False) -> Iterator[Frame]:
    """The frames, drawn by ``workers`` processes (started fresh, so each makes its own EGL
    context) and yielded in order; at most two frames per worker are in flight."""
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=_start_worker,
                               initargs=(scene, style, views[0].camera, dpi, depth))
    pending: deque = deque()
    next_index = 0
    try:
        while next_index < len(views) or pending:
            # the pool starts its processes during the first submits (a few milliseconds):
            # with SIGINT ignored then, they ignore it from their first instruction on, so a
            # Ctrl-C while they start up cannot print a traceback from them
            with _sigint_ignored(next_index == 0):
                while next_index < len(views) and len(pending) < 2 * workers:
                    pending.append(pool.submit(_draw_in_worker, next_index,
                                               views[next_index]))
                    next_index += 1
            yield pending.popleft().result()
    finally:
        for future in pending:
            future.cancel()
        pool.shutdown(wait=True, cancel_futures=True)


@contextmanager
def _sigint_ignored(active: bool = True):
    """SIGINT ignored inside, in the main thread (where Python handles signals): processes
    started meanwhile inherit the ignoring, which a handler would not give them."""
    if not active or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def check_workers(workers: Any) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int):
        try:
            workers = int(str(workers), 10)
        except ValueError:
            raise UsageError(f"--workers must be an integer, got {workers!r}") from None
    if not 1 <= workers <= MAX_WORKERS:
        raise UsageError(f"--workers must be between 1 and {MAX_WORKERS}, got {workers}")
    return workers


def draw_frames(scene: Scene, style: Style, views: Sequence[View], dpi: float | None = None, *,
           workers: int = 1, depth: bool = False) -> Iterator[Frame]:
    workers = min(check_workers(workers), len(views))
    if workers == 1:
        return frames_here(scene, style, views, dpi, depth)
    return frames_in_workers(scene, style, views, workers, dpi, depth)


def write_frames(scene: Scene, style: Style, views: Sequence[View], sink, *,
                 meta: dict[str, Any], dpi: float | None = None, workers: int = 1,
                 depth: bool = False, progress: bool | Progress | None = None) -> Timings:
    """Draw every view into ``sink`` (``output.open_output``) and commit it; on any error or
    Ctrl-C the sink is aborted, leaving nothing behind. ``progress`` (``stipple.progress``)
    shows the frames done, the frames per second and the time left."""
    timings = Timings()
    start = time.perf_counter()
    stream = draw_frames(scene, style, views, dpi, workers=workers, depth=depth)
    try:
        with closing(stream), progress_for(progress) as shown, \
                shown.task("frames", total=len(views)) as bar:
            for frame in stream:
                began = time.perf_counter()
                sink.write(frame.index, frame.image, frame.depth, frame.record)
                timings.encode_s += time.perf_counter() - began
                timings.render_s += frame.render_s
                timings.readback_s += frame.readback_s
                timings.per_frame_render_s.append(frame.render_s)
                timings.frames += 1
                elapsed = time.perf_counter() - start
                bar.update(timings.frames)
                bar.describe(f"frames, {timings.frames / elapsed:.1f} fps")
        began = time.perf_counter()
        sink.commit(meta)
        timings.encode_s += time.perf_counter() - began
    except BaseException:
        sink.abort()
        raise
    timings.wall_s = time.perf_counter() - start
    return timings
