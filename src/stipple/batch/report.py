"""``OUTDIR/batch.json``: what became of every item of a batch.

One entry per item, in the order the inputs were given: ``input``, ``output`` (below OUTDIR),
``kind``, ``status`` (``ok``, ``failed``, ``skipped`` by ``--resume``, or ``pending`` while it
waits), ``error`` (the one line `stipple render` would print, for failed items) with its
``exit_code``, ``seconds`` (the worker's time for the item: load, draw, encode) and the
``worker`` (host:pid) that drew it. The file is rewritten atomically as the batch goes (every
couple of seconds) and at its end, so a batch stopped part way still says what it did.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from ..image import write_atomically

REPORT_NAME = "batch.json"


class BatchReport:
    def __init__(self, outdir: Path, fmt: str, workers: int, ray=None):
        from .. import __version__

        self.outdir, self.format, self.ray = outdir, fmt, ray
        # with Ray: the actors asked for (None: one per CPU, or per G GPUs, of the cluster)
        self.workers = workers if ray is None else ray.workers
        self.version = __version__
        self.entries: list[dict[str, Any]] = []
        self.wall_s: float | None = None
        self.interrupted = False
        self.stopped: str | None = None
        self._written = 0.0

    @property
    def path(self) -> Path:
        return self.outdir / REPORT_NAME

    def add(self, source: str, output: str, kind: str) -> dict[str, Any]:
        entry = {"input": source, "output": output, "kind": kind, "status": "pending"}
        self.entries.append(entry)
        return entry

    def count(self, status: str) -> int:
        return sum(entry["status"] == status for entry in self.entries)

    @property
    def exit_code(self) -> int:
        """0 when every item was drawn (or was up to date), 3 when some failed."""
        return 3 if self.count("failed") else 0

    def summary(self) -> str:
        drawn, failed, skipped = (self.count(s) for s in ("ok", "failed", "skipped"))
        parts = [f"{drawn} of {len(self.entries)} drawn"]
        if skipped:
            parts.append(f"{skipped} up to date")
        if failed:
            parts.append(f"{failed} failed")
        return ", ".join(parts) + f" (see {self.path})"

    def to_dict(self) -> dict[str, Any]:
        ray = None
        if self.ray is not None:
            ray = {"address": self.ray.address, "gpus_per_worker": self.ray.gpus_per_worker}
        return {"stipple": self.version, "outdir": str(self.outdir), "format": self.format,
                "workers": self.workers, "ray": ray,
                "counts": {s: self.count(s) for s in ("ok", "failed", "skipped", "pending")},
                "wall_s": None if self.wall_s is None else round(self.wall_s, 3),
                "interrupted": self.interrupted, "stopped": self.stopped,
                "items": self.entries}

    def write(self, every_s: float = 0.0) -> None:
        """Rewrite the file (atomically); with ``every_s``, only if it is older than that."""
        now = time.monotonic()
        if every_s and now - self._written < every_s:
            return
        head = {k: v for k, v in self.to_dict().items() if k != "items"}
        lines = [json.dumps(entry) for entry in self.entries]
        text = (json.dumps(head)[:-1] + ', "items": [\n' + ",\n".join(lines) + "\n]}\n")
        write_atomically(self.path, text.encode())
        self._written = now
