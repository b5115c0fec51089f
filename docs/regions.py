"""Marked regions of the markdown docs, rewritten from committed measurements.

A region is everything between ``<!-- NAME -->`` and ``<!-- /NAME -->`` on lines of their
own; the scripts that generate tables (make_bench_tables.py, make_reliability_table.py) replace
its content and leave the rest of the file as it is.
"""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent


def replace_region(path: Path, name: str, content: str) -> bool:
    """Put ``content`` between the markers of ``name`` in ``path``; False if it has none."""
    text = path.read_text(encoding="utf-8")
    pattern = re.compile(rf"(<!-- {re.escape(name)} -->\n).*?(<!-- /{re.escape(name)} -->)",
                         re.DOTALL)
    if not pattern.search(text):
        return False
    updated = pattern.sub(lambda m: m.group(1) + content.rstrip() + "\n" + m.group(2), text)
    if updated != text:
        path.write_text(updated, encoding="utf-8")
    return True


def region(path: Path, name: str) -> str | None:
    """The current content of a region (None if the file has no such markers)."""
    match = re.search(rf"<!-- {re.escape(name)} -->\n(.*?)<!-- /{re.escape(name)} -->",
                      path.read_text(encoding="utf-8"), re.DOTALL)
    return None if match is None else match.group(1)


def update_regions(regions: dict, check: bool, script: str) -> int:
    """Write each region's content (``regions``: name -> (path, content or None, which leaves
    it as it is)) or, with ``check``, change nothing and report the regions that differ.
    The exit code: 0, or 1 for a stale region or a file without the markers."""
    import sys

    stale = []
    for name, (path, content) in regions.items():
        if content is None:
            continue
        if check:
            if (region(path, name) or "").rstrip() != content.rstrip():
                stale.append(f"{path.name}: {name}")
        elif not replace_region(path, name, content):
            print(f"{path}: no <!-- {name} --> markers", file=sys.stderr)
            return 1
    if stale:
        print(f"stale tables (run python docs/{script}): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0

