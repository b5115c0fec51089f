"""Progress on stderr for everything that draws: a mesh, a volume, the demo, the benchmark.

One ``Progress`` per run holds tasks, one line each (what is being done and, where known, how
far it is). It shows only where stderr is a terminal and the caller has not asked for quiet
(``--quiet``), and only once the run has taken ``PROGRESS_AFTER_S``: a quick render prints
nothing. The display is transient: when the run ends, the lines go, and only the command's own
output stays. Drawn with rich, from its own refresh thread, so a long step that reports nothing
(trimesh parsing a large file) still shows that it is under way.

Code that draws takes ``progress: bool | Progress | None`` and calls ``progress_for`` on it:
``None`` means "when stderr is a terminal", a bool forces it on or off, and a ``Progress``
passed down from a caller (the demo drawing many pictures) is used as it is and left open.
"""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager
from typing import Iterator

PROGRESS_AFTER_S = 2.0  # show progress only for runs that take longer than this


class Task:
    """One line of a progress display. Call it as ``task(done, total)`` (the volume pass's
    progress callback) or use ``update``; as a context manager it removes its line at the end."""

    def __init__(self, progress: "Progress", task_id, total: float | None):
        self._progress, self._id, self.total = progress, task_id, total

    def update(self, done: float, total: float | None = None) -> None:
        if total is not None:
            self.total = total
        bar = self._progress._bar
        if bar is not None:
            bar.update(self._id, completed=done, total=self.total)

    def __call__(self, done: float, total: float | None = None) -> None:
        self.update(done, total)

    def describe(self, description: str) -> None:
        """A new text for the line (an animation's frames per second), drawn at once."""
        bar = self._progress._bar
        if bar is not None:
            bar.update(self._id, description=description, refresh=self._progress.shown)

    def advance(self, steps: float = 1) -> None:
        bar = self._progress._bar
        if bar is not None:
            bar.advance(self._id, steps)

    def finish(self) -> None:
        bar = self._progress._bar
        if bar is not None:
            bar.remove_task(self._id)

    def __enter__(self) -> "Task":
        return self

    def __exit__(self, *exc) -> None:
        self.finish()


class Progress:
    """The progress display of one run (see the module's docstring)."""

    def __init__(self, enabled: bool | None = None, *, delay: float | None = None,
                 console=None):
        """``enabled``: None shows progress where stderr is a terminal; ``delay``: seconds
        before it appears (default ``PROGRESS_AFTER_S``); ``console``: a rich Console to draw
        on instead of stderr."""
        delay = PROGRESS_AFTER_S if delay is None else delay
        if enabled is None:
            enabled = console is not None or _stderr_is_terminal()
        self.enabled = bool(enabled)
        self._bar = None
        self._timer = None
        self._lock = threading.Lock()
        self._closed = False
        if not self.enabled:
            return
        from rich.console import Console
        from rich.progress import (BarColumn, Progress as RichProgress, SpinnerColumn,
                                   TaskProgressColumn, TextColumn, TimeRemainingColumn)

        self._bar = RichProgress(
            SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
            TaskProgressColumn(), TimeRemainingColumn(),
            # shown only where stderr is a terminal (or when asked for): draw as on one
            console=console if console is not None else Console(file=sys.stderr,
                                                                force_terminal=True),
            transient=True, redirect_stdout=False, redirect_stderr=False)
        if delay <= 0:
            self._start()
        else:
            self._timer = threading.Timer(delay, self._start)
            self._timer.daemon = True
            self._timer.start()

    @property
    def shown(self) -> bool:
        """Whether the display has appeared (the run has taken long enough)."""
        return self._bar is not None and self._bar.live.is_started

    def _start(self) -> None:
        with self._lock:
            if not self._closed and self._bar is not None:
                self._bar.start()

    def task(self, description: str, total: float | None = None) -> Task:
        """A new line: ``total`` steps, or None for a step whose length is not known."""
        task_id = None
        if self._bar is not None:
            task_id = self._bar.add_task(description, total=total)
        return Task(self, task_id, total)

    def warn(self, message: str) -> None:
        """A line of text above the display (a warning), or on stderr when there is none."""
        if self.shown:
            self._bar.console.print(message, markup=False, highlight=False)
        else:
            print(message, file=sys.stderr, flush=True)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            if self._timer is not None:
                self._timer.cancel()
            if self._bar is not None and self._bar.live.is_started:
                self._bar.stop()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced or closed stderr
        return False


@contextmanager
def progress_for(progress: "bool | Progress | None") -> Iterator[Progress]:
    """The Progress to report to: the caller's own (left open), or a new one for this call
    (``None``: shown where stderr is a terminal; a bool: on or off), closed at the end."""
    if isinstance(progress, Progress):
        yield progress
        return
    owned = Progress(progress)
    try:
        yield owned
    finally:
        owned.close()
