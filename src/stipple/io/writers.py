"""One registry of the vector writers (SVG, PDF) that ``VectorDrawing.save`` and the CLI
dispatch on by file suffix; raster pictures are written by ``StippleImage.save``.

A ``Writer`` names its format, its suffixes, the function that turns a drawing into the file's
bytes (``module:function`` under ``stipple.io``, imported on first use, so a PNG render never
imports cairo) and the package that function needs (named in the error when it is missing).
A new format is one entry here and one module.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import OutputError
from .base import one_line


@dataclass(frozen=True)
class Writer:
    name: str                    # as messages name it
    extensions: tuple[str, ...]  # lower case, with the dot
    function: str                # "module:function" in stipple.io: (drawing, options) -> bytes
    package: str | None = None   # the pip package the function needs (None: stipple's own)

    def load(self) -> Callable[..., bytes]:
        module_name, _, function = self.function.partition(":")
        try:
            module = importlib.import_module(f"stipple.io.{module_name}")
        except ImportError as exc:
            package = self.package or exc.name or "a library"
            raise OutputError(f"writing {self.name} files needs the {package!r} package "
                              f"(pip install {package}): {one_line(exc)}") from None
        return getattr(module, function)


WRITERS: tuple[Writer, ...] = (
    Writer("SVG", (".svg",), "svg:svg_bytes"),
    Writer("PDF", (".pdf",), "pdf:pdf_bytes", "cairosvg"),
)


def vector_writer(path: Path) -> Writer | None:
    """The writer for ``path``'s suffix, or None for a raster picture."""
    suffix = Path(path).suffix.lower()
    return next((w for w in WRITERS if suffix in w.extensions), None)


def check_vector_output(path: Path) -> Writer:
    """The writer for ``path``; raises before any rendering if it cannot be written."""
    from ..image import check_output_folder

    writer = vector_writer(path)
    if writer is None:
        raise ValueError(f"{path} is not a vector format")
    check_output_folder(path)
    return writer


def write_vector(drawing: Any, path: Path, options: Any) -> Path:
    """Write ``drawing`` as ``path``'s format, atomically (a temporary file in the same
    folder, renamed over the target once complete)."""
    from ..image import write_atomically

    writer = check_vector_output(path)
    data = writer.load()(drawing, options)
    write_atomically(path, data)
    return path
