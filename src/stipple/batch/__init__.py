"""Batches: many meshes and volumes drawn in one house style, one output file each, with a
record of what became of every item.

``batch(inputs, outdir, style, **overrides)`` gathers the items (``items``: files, folders
searched, TOML/CSV manifests with per-item options), resolves each against the shared
options (``jobs``), draws them here, in N local worker processes that keep their OpenGL
context from item to item (``workers``) or on a Ray cluster (``stipple.cluster``), writes
each output atomically below ``outdir`` as it comes back, and keeps ``outdir/batch.json``:
every item's input, output, status, error line and time. A bad item is reported and passed
over; it never stops the batch. Each output is byte-identical to what ``stipple render`` or
``stipple volume`` writes for the same input and options.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Iterable

from ..errors import OutputError, StippleError, UsageError
from ..image import write_atomically
from ..progress import Progress, progress_for
from .items import BatchItem, gather_items, output_names, read_manifest, search_folder
from .jobs import (FORMATS, Job, Result, SharedOptions, check_format, check_shared,
                   check_suffix, draw_job, make_job, parse_dpi)
from .report import REPORT_NAME, BatchReport
from .workers import run_jobs

BATCH_OK, BATCH_SOME_FAILED, BATCH_NOT_STARTED = 0, 3, 2


class BatchNotStarted(StippleError):
    """The batch could not start (bad options, no inputs, OUTDIR unwritable, no driver, Ray
    missing or out of reach): nothing was drawn."""

    exit_code = BATCH_NOT_STARTED


class BatchFailed(StippleError):
    """Some items failed (each is in batch.json with its error line); the others were drawn."""

    exit_code = BATCH_SOME_FAILED


def input_time(path: Path) -> int | None:
    """When the input last changed (ns): a file's own time; a folder's newest file's."""
    try:
        newest = path.stat().st_mtime_ns
        if path.is_dir():
            for entry in path.iterdir():
                if entry.is_file():
                    newest = max(newest, entry.stat().st_mtime_ns)
        return newest
    except OSError:
        return None


def is_up_to_date(output: Path, source: Path) -> bool:
    """``--resume``: the output exists and is newer than its input."""
    made, changed = input_time(output) if output.is_file() else None, input_time(source)
    return made is not None and changed is not None and made > changed


def _prepare_outdir(outdir: Path) -> None:
    if outdir.exists() and not outdir.is_dir():
        raise OutputError(f"cannot write to {outdir}: it is a file, not a folder")
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make the output folder {outdir}: {exc.strerror}") from None
    if not os.access(outdir, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write to {outdir}: the folder is not writable")


def _write_output(outdir: Path, name: str, data: bytes) -> None:
    path = outdir / name
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror}") from None
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    write_atomically(path, data)


def _error_line(entry: dict[str, Any]) -> str:
    error = entry["error"]
    return f"error: {error}" if entry["input"] in error else f"error: {entry['input']}: {error}"


def batch(inputs: Iterable[Any], outdir: str | os.PathLike, style: Any = None, *,
          format: str = "png", workers: int = 1, resume: bool = False, ray=None,
          dpi: Any = None, max_memory: Any = None,
          progress: bool | Progress | None = None, **overrides: Any) -> BatchReport:
    """Draw every input (files, folders, manifests) into ``outdir``, one file each, and
    return the report also written to ``outdir/batch.json``.

    ``style`` and the keyword overrides (Style, Camera and VolumeOptions fields, and the
    raw-volume keys ``shape``, ``dtype``, ``endian``, ``spacing``, ``series``) are the
    defaults of every item; a manifest's own values win over them. ``format`` is ``png``,
    ``tif``, ``svg`` or ``pdf`` (vector drawings, as ``stipple render -o x.svg`` writes); ``workers`` local processes draw (or, with ``ray``, a
    ``stipple.cluster.RayOptions``, actors on a Ray cluster); ``resume`` passes over items
    whose output exists and is newer than the input. Raises ``BatchNotStarted`` where the
    batch cannot start; a bad item is only reported (``report.exit_code`` is 3 then)."""
    from ..animation.frames import check_workers
    from ..limits import parse_memory

    outdir = Path(outdir)
    try:
        suffix = check_format(format)
        workers = check_workers(workers)
        loading = {k: overrides.pop(k) for k in ("shape", "dtype", "endian", "spacing",
                                                  "series") if overrides.get(k) is not None}
        budget = parse_memory(max_memory) if isinstance(max_memory, str) else max_memory
        shared = SharedOptions(style, parse_dpi(dpi), budget,
                               {k: v for k, v in overrides.items() if v is not None and v != ()},
                               loading)
        check_shared(shared, suffix)
        with progress_for(progress) as shown:
            items = gather_items([Path(p) for p in inputs], raw=loading.get("shape") is not None,
                                 warn=shown.warn)
            if not items:
                raise UsageError("nothing to draw: no meshes or volumes among the inputs")
            names = output_names(items, suffix)
            for name in set(Path(n).suffix for n in names):
                check_suffix(name, "output")
            _prepare_outdir(outdir)
            report = BatchReport(outdir, format, workers, ray)
            return _run(items, names, shared, outdir, report, workers, resume, ray, shown)
    except BatchNotStarted:
        raise
    except StippleError as exc:
        raise BatchNotStarted(str(exc)) from None


def _run(items: list[BatchItem], names: list[str], shared: SharedOptions, outdir: Path,
         report: BatchReport, workers: int, resume: bool, ray, shown: Progress) -> BatchReport:
    jobs: list[Job] = []
    for index, (item, name) in enumerate(zip(items, names)):
        entry = report.add(str(item.input), name, item.kind)
        if resume and is_up_to_date(outdir / name, item.input):
            entry.update(status="skipped", reason="the output is newer than the input")
            continue
        try:
            jobs.append(make_job(index, item, name, shared))
        except StippleError as exc:  # a bad value in the item's own options
            entry.update(status="failed", error=str(exc), exit_code=exc.exit_code)
            shown.warn(_error_line(entry))
    report.write()
    started = time.perf_counter()
    try:
        with shown.task("items", total=len(jobs)) as bar:
            for done, result in enumerate(run_jobs(jobs, workers, ray), start=1):
                entry = report.entries[result.index]
                if result.status == "ok":
                    try:
                        _write_output(outdir, entry["output"], result.data)
                    except OutputError as exc:
                        result.status, result.error, result.exit_code = (
                            "failed", str(exc), exc.exit_code)
                entry.update(status=result.status, seconds=round(result.seconds, 3),
                             worker=result.worker)
                if result.status != "ok":
                    entry.update(error=result.error, exit_code=result.exit_code)
                    shown.warn(_error_line(entry))
                if result.warnings:
                    entry["warnings"] = result.warnings
                    for warning in result.warnings:
                        shown.warn(f"warning: {entry['input']}: {warning}")
                bar.update(done)
                rate = done / max(time.perf_counter() - started, 1e-9)
                failed = report.count("failed")
                bar.describe(f"items, {rate:.2f}/s" + (f", {failed} failed" if failed else ""))
                report.write(every_s=2.0)
    except KeyboardInterrupt:
        report.interrupted = True
        raise
    except StippleError as exc:  # the workers could not start (no driver, Ray out of reach)
        report.stopped = str(exc)
        raise BatchNotStarted(str(exc)) from None
    finally:
        report.wall_s = time.perf_counter() - started
        report.write()
    return report


__all__ = ["BATCH_NOT_STARTED", "BATCH_OK", "BATCH_SOME_FAILED", "BatchFailed", "BatchItem",
           "BatchNotStarted", "BatchReport", "FORMATS", "REPORT_NAME", "Result",
           "SharedOptions", "batch", "draw_job", "gather_items", "make_job", "read_manifest",
           "search_folder"]
