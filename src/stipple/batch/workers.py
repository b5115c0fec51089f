"""Where a batch's jobs are drawn: in this process, or in N local worker processes, each with
its own EGL context that it keeps for every item it draws (programs and noise textures are
compiled and uploaded once per worker, not once per item). Results come back as they finish;
at most two jobs per worker are in flight, so a long batch holds little in memory.

A worker that dies (the driver crashing on an item) takes the jobs it was drawing with it: the
pool is started again and those jobs are tried once more, each alone; a job that a worker
dies drawing twice fails with that said, and the batch goes on.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterator, Sequence

from ..errors import StippleError
from .jobs import Job, Result, draw_job

_state: dict = {}


class WorkerStartError(StippleError):
    """A worker could not start (no OpenGL driver): the batch cannot run at all."""

    exit_code = 2


def start_worker() -> None:
    """Make this process's EGL context now, so a missing driver stops the batch once
    rather than failing every item."""
    from ..gpu.context import get_context

    try:
        get_context()
    except StippleError as exc:
        raise WorkerStartError(str(exc)) from None


def _start_process() -> None:
    # Ctrl-C reaches the whole process group: the parent alone handles it
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        start_worker()
    except WorkerStartError as exc:
        _state["error"] = exc


def _draw_in_process(job: Job) -> Result:
    if "error" in _state:
        raise _state["error"]
    return draw_job(job)


def jobs_here(jobs: Sequence[Job]) -> Iterator[Result]:
    start_worker()
    for job in jobs:
        yield draw_job(job)


def jobs_in_processes(jobs: Sequence[Job], workers: int,
                      draw: Callable[[Job], Result] = _draw_in_process) -> Iterator[Result]:
    """Results of ``jobs`` drawn by ``workers`` processes, as they finish; ``draw`` (a
    module-level function, run in the workers) draws one."""
    from ..animation.frames import _sigint_ignored

    queue = deque(jobs)
    deaths: dict[int, int] = {}   # job index -> times a worker died while it was in flight
    context = multiprocessing.get_context("spawn")
    while queue:
        # a job that was in flight when a worker died runs alone next: if it kills its worker
        # again, it is the one
        suspect = deaths.get(queue[0].index, 0) > 0
        width = 1 if suspect else workers
        limit = 1 if suspect else 2 * workers
        pool = ProcessPoolExecutor(max_workers=width, mp_context=context,
                                   initializer=_start_process)
        pending: dict = {}
        lost: list[Job] = []

        def fill() -> None:
            while queue and len(pending) < limit:
                if not suspect and deaths.get(queue[0].index):
                    break  # a suspect waits to run alone
                job = queue.popleft()
                pending[pool.submit(draw, job)] = job

        try:
            with _sigint_ignored():
                fill()
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    job = pending.pop(future)
                    try:
                        result = future.result()
                    except BrokenProcessPool:
                        lost.append(job)
                        continue
                    yield result
                if lost:
                    lost.extend(pending.values())
                    pending.clear()
                    break
                if suspect:
                    break  # it drew without harm: back to the full pool
                fill()
        finally:
            for future in pending:
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
        for job in sorted(lost, key=lambda j: j.index, reverse=True):
            deaths[job.index] = deaths.get(job.index, 0) + 1
            if suspect:
                yield Result(job.index, "failed", exit_code=1,
                             error=f"{job.input}: the worker process drawing it died")
            else:
                queue.appendleft(job)


def run_jobs(jobs: Sequence[Job], workers: int = 1, ray=None) -> Iterator[Result]:
    """Results of ``jobs`` as they finish: here (one worker), in processes, or on Ray
    (``ray``: ``stipple.cluster.RayOptions``)."""
    if ray is not None:
        from ..cluster import jobs_on_ray

        return jobs_on_ray(jobs, ray)
    if workers <= 1 or len(jobs) <= 1:
        return jobs_here(jobs)
    return jobs_in_processes(jobs, min(workers, len(jobs)))
