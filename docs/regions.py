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
