"""PDF writer for ``VectorDrawing``: the SVG of stipple/io/svg.py converted by CairoSVG, so the
two files show the same drawing on the same page size (millimetres with a DPI).

Cairo stamps a PDF with the time it was made; it is set from ``SOURCE_DATE_EPOCH`` (the
reproducible-builds convention), 1970-01-01 when that is not set, so the same drawing and
options give the same bytes.
"""

from __future__ import annotations

import io
import os
from datetime import datetime, timezone

import cairocffi
import cairosvg.surface

from ..vector.drawing import VectorDrawing
from ..vector.options import VectorOptions
from .svg import svg_bytes


def _stamp() -> str:
    try:
        seconds = int(os.environ.get("SOURCE_DATE_EPOCH", "0"))
    except ValueError:
        seconds = 0
    return datetime.fromtimestamp(seconds, timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


class _StampedPDFSurface(cairosvg.surface.PDFSurface):
    """CairoSVG's PDF surface with a fixed creation date and stipple as the creator."""

    def _create_surface(self, width, height):
        surface, width, height = super()._create_surface(width, height)
        stamp = _stamp()
        surface.set_metadata(cairocffi.PDF_METADATA_CREATE_DATE, stamp)
        surface.set_metadata(cairocffi.PDF_METADATA_MOD_DATE, stamp)
        surface.set_metadata(cairocffi.PDF_METADATA_CREATOR, "stipple")
        return surface, width, height


def pdf_bytes(drawing: VectorDrawing, options: VectorOptions) -> bytes:
    output = io.BytesIO()
    _StampedPDFSurface.convert(bytestring=svg_bytes(drawing, options), write_to=output)
    return output.getvalue()
