"""What batch workers run in the tests that need a worker process to misbehave: functions at
module level, so a spawned worker imports them by name."""

from __future__ import annotations

import os

from stipple.batch.workers import _draw_in_process


def die_on_box(job):
    """Draw the job, except that a worker given box.obj dies on the spot (as a driver
    crashing on one input would take its process with it)."""
    if os.path.basename(job.input) == "box.obj":
        os._exit(1)
    return _draw_in_process(job)
