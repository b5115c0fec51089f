"""Ray: batch items and animation frames drawn by long-lived actors on a Ray cluster
(``pip install 'stipple[ray]'``).

Each actor is one renderer: it makes its EGL context once (on a GPU node, one actor per
``gpus_per_worker`` GPUs, as Ray schedules them) and draws task after task with it. For an
animation the scene (mesh or prepared volume) is put into Ray's object store once and each
actor fetches it from there once, with its first frame, and keeps its renderer for every
frame it draws (tasks carry only the reference); for a batch each item's input file (with the files it names: a .nhdr's data file, a
.gltf's buffers, a DICOM slice's series) is shipped once, to the actor that draws it, and
only the finished file's bytes come back, to be written where the batch runs. Results stream
back as they finish (frames in order, at most two tasks per actor in flight).

A worker that dies is restarted by Ray and the tasks it held are run again
(``max_restarts``, ``max_task_retries``); a task only returns its result and the driver
writes it, so a retry neither loses nor doubles a frame or a file.

``--ray auto`` joins the Ray instance this machine knows of (``RAY_ADDRESS``, or one started
with ``ray start``) or starts a local one, and stops what it started at the end; ``--ray
ADDRESS`` joins a running cluster. A Ray already initialised in this process is used as it is.
"""

from __future__ import annotations

import logging
import os
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from .errors import StippleError, UsageError

INSTALL = "pip install 'stipple[ray]'"
# restarts of a dead actor, and runs of a task whose actor died, before it counts as failed
ACTOR_RESTARTS = 3
TASKS_PER_ACTOR = 2
START_TIMEOUT_S = 300.0


@dataclass(frozen=True)
class RayOptions:
    """Where and how to run on Ray: ``address`` ("auto" or HOST:PORT), GPUs per renderer,
    and ``workers`` actors (None: as many as the cluster has CPUs, or GPUs over
    ``gpus_per_worker``; never more)."""

    address: str = "auto"
    gpus_per_worker: float = 0.0
    workers: int | None = None


def import_ray():
    """The ``ray`` module, or the usage error that says how to install it."""
    try:
        import ray
    except ImportError:
        raise UsageError(f"--ray needs Ray, which is not installed: {INSTALL}") from None
    return ray


def ray_options(address: str | None, gpus_per_worker: Any = None,
                workers: int | None = None) -> RayOptions | None:
    """``--ray`` and ``--gpus-per-worker`` checked (None without ``--ray``)."""
    if address is None:
        if gpus_per_worker is not None:
            raise UsageError("--gpus-per-worker applies to --ray")
        return None
    address = str(address).strip()
    if not address:
        raise UsageError("--ray must be auto or the address of a Ray cluster (HOST:PORT)")
    gpus = 0.0
    if gpus_per_worker is not None:
        try:
            gpus = float(gpus_per_worker)
        except (TypeError, ValueError):
            raise UsageError(f"--gpus-per-worker must be a number, got {gpus_per_worker!r}"
                             ) from None
        if not 0 <= gpus <= 64:
            raise UsageError(f"--gpus-per-worker must be between 0 and 64, got {gpus_per_worker}")
    import_ray()
    if address != "auto":
        check_reachable(address)
    return RayOptions(address, gpus, workers)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def check_reachable(address: str, timeout_s: float = 10.0) -> None:
    """Refuse an address where nothing listens, at once: Ray itself would retry it for
    minutes. Addresses that are not HOST:PORT are left to Ray."""
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise UsageError(f"--ray {address}: nothing answers there ({exc.strerror or exc}; is "
                         "`ray start --head` running on that machine?)") from None


@contextmanager
def connected(options: RayOptions):
    """Ray, initialised for ``options`` (and shut down at the end where this started it)."""
    ray = import_ray()
    if options.address != "auto":
        check_reachable(options.address)
    if ray.is_initialized():
        yield ray
        return
    address = None if options.address == "auto" else options.address
    try:
        ray.init(address=address, logging_level=logging.ERROR, log_to_driver=False)
    except Exception as exc:  # ConnectionError, ValueError, RuntimeError: all mean the same
        raise UsageError(f"--ray {options.address}: cannot reach or start Ray: "
                         f"{_one_line(exc)}") from None
    try:
        yield ray
    finally:
        ray.shutdown()


# -- the actor -----------------------------------------------------------------------------------

class RendererActor:
    """One renderer on a Ray worker (made an actor class by ``ray.remote`` at run time)."""

    def __init__(self, style=None, camera=None, dpi=None, depth: bool = False):
        from .batch.workers import start_worker

        self.style, self.camera, self.dpi, self.depth = style, camera, dpi, depth
        self.renderer, self.error = None, None
        try:
            start_worker()
        except StippleError as exc:  # said once, by the driver, in one line
            self.error = exc

    def ready(self) -> dict[str, Any]:
        from .batch.jobs import worker_name
        from .gpu.context import capabilities

        info = {"worker": worker_name(), "pid": os.getpid(), "error": self.error}
        if self.error is None:
            info["renderer"] = capabilities().renderer
        return info

    def frame(self, index: int, view, scene_ref: tuple):
        """Frame ``index``. ``scene_ref`` holds the scene's ObjectRef inside a tuple, so
        that Ray passes the reference rather than the scene: the actor fetches the scene once,
        on its first frame (and again only if Ray restarted it), and keeps its renderer."""
        import ray

        from .animation.frames import draw_view

        if self.error is not None:
            return self.error
        try:
            if self.renderer is None:
                scene = ray.get(scene_ref[0])
                self.renderer = scene.renderer(self.style, self.camera, self.dpi)
            return draw_view(self.renderer, index, view, self.depth)
        except StippleError as exc:
            return exc

    def item(self, job, shipped):
        from .batch.jobs import draw_job

        if shipped is None:  # nothing to ship (the input is missing): fail as it would here
            return draw_job(job)
        with tempfile.TemporaryDirectory(prefix="stipple-input-") as folder:
            return draw_job(job, unpack(shipped, Path(folder)))


def start_actors(ray, options: RayOptions, tasks: int, *args) -> list:
    """Actors holding a renderer each (``args`` go to ``RendererActor``), once all have
    started; raises the first one's error where one could not."""
    gpus = options.gpus_per_worker
    # the cluster's size, not what is free this instant: actors wait for their CPUs and GPUs
    # (those of a run that just ended are given back a moment after it)
    total = ray.cluster_resources()
    if gpus > 0:
        capacity = int(total.get("GPU", 0.0) // gpus)
        what = f"{gpus:g} GPUs each (--gpus-per-worker)"
    else:
        capacity = int(total.get("CPU", 0.0))
        what = "a CPU each"
    # --workers asks for fewer; more than the cluster holds would wait for ever
    count = min(options.workers or capacity, capacity, tasks)
    if capacity < 1:
        raise UsageError(f"--ray {options.address}: the cluster has no room for a renderer "
                         f"({what}): it has {_resources(total)}")
    actor_class = ray.remote(RendererActor).options(
        num_cpus=1, num_gpus=gpus, max_restarts=ACTOR_RESTARTS,
        max_task_retries=ACTOR_RESTARTS)
    actors = [actor_class.remote(*args) for _ in range(count)]
    try:
        infos = ray.get([actor.ready.remote() for actor in actors], timeout=START_TIMEOUT_S)
    except ray.exceptions.GetTimeoutError:
        _kill(ray, actors)
        raise UsageError(f"--ray {options.address}: {count} renderers ({what}) did not start "
                         f"within {START_TIMEOUT_S:g} s") from None
    except ray.exceptions.RayError as exc:
        _kill(ray, actors)
        raise UsageError(f"--ray {options.address}: a renderer could not start: "
                         f"{_one_line(exc)}") from None
    for info in infos:
        if info["error"] is not None:
            _kill(ray, actors)
            raise info["error"]
    return actors


def _resources(resources: dict) -> str:
    shown = {k: v for k, v in sorted(resources.items()) if k in ("CPU", "GPU")}
    return ", ".join(f"{v:g} {k}" for k, v in shown.items()) or "no CPUs or GPUs"


def _kill(ray, actors) -> None:
    for actor in actors:
        try:
            ray.kill(actor)
        except Exception:  # already gone
            pass


class ActorLost(Exception):
    """Every actor died, or one died more often than Ray restarts it, with a task in hand."""


class TaskFailed(Exception):
    """A task raised where it should have returned (a bug, or a worker's disk full)."""


def stream(ray, actors: list, count: int, submit: Callable[[Any, int], Any], *,
           ordered: bool) -> Iterator[tuple[int, Any]]:
    """(task index, its value) for tasks 0..count-1 as they finish (in index order when
    ``ordered``, holding at most ``TASKS_PER_ACTOR`` per actor ahead); a task whose actor is
    gone for good is given to another, and yields ``ActorLost`` where none is left."""
    alive = list(range(len(actors)))
    load = [0] * len(actors)
    pending: dict = {}           # ObjectRef -> (actor slot, task index)
    retry: list[int] = []
    next_task, next_out, held = 0, 0, {}
    window = TASKS_PER_ACTOR * len(actors)

    def take() -> int | None:
        nonlocal next_task
        if retry:
            return retry.pop(0)
        if next_task < count and (not ordered or next_task < next_out + window):
            next_task += 1
            return next_task - 1
        return None

    def finished(task: int, value: Any) -> Iterator[tuple[int, Any]]:
        """``task``'s value now, or (``ordered``) every value held whose turn has come."""
        nonlocal next_out
        if not ordered:
            yield task, value
            return
        held[task] = value
        while next_out in held:
            yield next_out, held.pop(next_out)
            next_out += 1

    def fill() -> None:
        for slot in sorted(alive, key=lambda s: load[s]):
            while load[slot] < TASKS_PER_ACTOR:
                task = take()
                if task is None:
                    return
                pending[submit(actors[slot], task)] = (slot, task)
                load[slot] += 1

    fill()
    while pending:
        (ref,), _ = ray.wait(list(pending), num_returns=1)
        slot, task = pending.pop(ref)
        load[slot] -= 1
        try:
            value = ray.get(ref)
        except ray.exceptions.RayActorError:  # restarted too often: the actor is gone
            if slot in alive:
                alive.remove(slot)
            if alive:
                retry.append(task)
                fill()
                continue
            value = ActorLost(f"the Ray worker drawing it died {ACTOR_RESTARTS + 1} times")
        except ray.exceptions.RayTaskError as exc:
            cause = getattr(exc, "cause", None)
            value = TaskFailed(f"{type(cause).__name__}: {_one_line(cause)}" if cause is not None
                               else _one_line(exc))
        fill()
        yield from finished(task, value)
        fill()
    # every actor gone for good: what was not drawn is lost, and said to be, never left out
    for task in sorted(set(retry) | set(range(next_task, count))):
        yield from finished(task, ActorLost(f"no Ray worker was left to draw it "
                                            f"({len(actors)} died)"))


# -- animations ----------------------------------------------------------------------------------

def frames_on_ray(scene, style, views: Sequence, dpi: float | None, depth: bool,
                  options: RayOptions) -> Iterator:
    """The frames of ``views`` (``stipple.animation.frames.Frame``), in order, drawn by
    actors that each take the scene from the object store once."""
    with connected(options) as ray:
        scene_ref = (ray.put(scene),)  # held here until the last frame is in
        actors = start_actors(ray, options, len(views), style, views[0].camera, dpi, depth)
        try:
            for _index, value in stream(
                    ray, actors, len(views),
                    lambda actor, i: actor.frame.remote(i, views[i], scene_ref),
                    ordered=True):
                if isinstance(value, (ActorLost, TaskFailed)):
                    raise StippleError(f"frame {_index}: {value}")
                if isinstance(value, BaseException):
                    raise value
                yield value
        finally:
            _kill(ray, actors)


# -- batches -------------------------------------------------------------------------------------

def _companions(path: Path) -> list[Path]:
    """Files an input names beside itself: a detached NRRD header's data file, a glTF's
    buffers and images (relative names only)."""
    suffix = path.suffix.lower()
    names: list[str] = []
    try:
        if suffix == ".nhdr":
            for line in path.read_text(errors="replace").splitlines():
                key, _, value = line.partition(":")
                if key.strip().lower() in ("data file", "datafile") and value.strip():
                    names.append(value.strip())
        elif suffix == ".gltf":
            import json

            data = json.loads(path.read_text())
            for entry in list(data.get("buffers", [])) + list(data.get("images", [])):
                uri = entry.get("uri") if isinstance(entry, dict) else None
                if isinstance(uri, str) and not uri.startswith("data:"):
                    names.append(uri)
    except (OSError, ValueError, AttributeError):
        return []  # the reader will say what is wrong with the file
    found = []
    for name in names:
        candidate = Path(name)
        if candidate.is_absolute() or ".." in candidate.parts:
            continue
        if (path.parent / candidate).is_file():
            found.append(candidate)
    return found


def pack(source: str) -> dict[str, Any] | None:
    """The input's bytes to ship: a file (and its companions), a folder's files, or a
    DICOM slice's folder; None where there is nothing to read (the actor then fails the item
    as this machine would)."""
    path = Path(source)
    try:
        if path.is_dir():
            files = {e.name: e.read_bytes() for e in sorted(path.iterdir()) if e.is_file()}
            return {"folder": path.name or "input", "file": None, "files": files}
        if not path.is_file():
            return None
        if path.suffix.lower() in (".dcm", ".dicom"):  # the series is read from its folder
            files = {e.name: e.read_bytes() for e in sorted(path.parent.iterdir())
                     if e.is_file()}
            return {"folder": path.parent.name or "input", "file": path.name, "files": files}
        files = {path.name: path.read_bytes()}
        for companion in _companions(path):
            files[companion.as_posix()] = (path.parent / companion).read_bytes()
        return {"folder": None, "file": path.name, "files": files}
    except OSError:
        return None


def unpack(shipped: dict[str, Any], folder: Path) -> Path:
    """Write a ``pack``ed input below ``folder``; the path to read it from."""
    base = folder / shipped["folder"] if shipped["folder"] else folder
    for name, data in shipped["files"].items():
        target = base / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    base.mkdir(parents=True, exist_ok=True)
    return base / shipped["file"] if shipped["file"] else base


def jobs_on_ray(jobs: Sequence, options: RayOptions) -> Iterator:
    """Results (``stipple.batch.jobs.Result``) of ``jobs`` as they finish, each input shipped
    once to the actor that draws it."""
    from .batch.jobs import Result

    if not jobs:
        return
    with connected(options) as ray:
        actors = start_actors(ray, options, len(jobs))
        try:
            submit = (lambda actor, i: actor.item.remote(jobs[i], ray.put(pack(jobs[i].input))))
            for index, value in stream(ray, actors, len(jobs), submit, ordered=False):
                if isinstance(value, (ActorLost, TaskFailed)):
                    job = jobs[index]
                    prefix = "" if isinstance(value, ActorLost) else "internal error: "
                    value = Result(job.index, "failed", error=f"{job.input}: {prefix}{value}",
                                   exit_code=1)
                yield value
        finally:
            _kill(ray, actors)
