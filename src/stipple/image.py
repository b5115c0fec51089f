"""The rendered picture: an array you can use, a file you can write, a PNG Jupyter shows."""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import OutputError, UsageError

OUTPUT_SUFFIXES = (".png", ".tif", ".tiff")


class StippleImage:
    """H×W uint8 grey (0 ink, 255 paper), or H×W×2 grey plus alpha for a transparent background.
    ``np.asarray(img)`` gives the pixels."""

    def __init__(self, pixels: np.ndarray, dpi: float | None = None):
        self.pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
        self.dpi = dpi

    def __array__(self, dtype=None, copy=None):
        return self.pixels if dtype is None else self.pixels.astype(dtype)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.pixels.shape

    @property
    def grey(self) -> np.ndarray:
        return self.pixels if self.pixels.ndim == 2 else self.pixels[..., 0]

    def to_pil(self):
        from PIL import Image
        return Image.fromarray(self.pixels, mode="L" if self.pixels.ndim == 2 else "LA")

    def _encode(self, fmt: str, dpi: float | None) -> bytes:
        buffer = io.BytesIO()
        kwargs = {}
        if dpi:
            kwargs["dpi"] = (dpi, dpi)
        if fmt == "TIFF":
            kwargs["compression"] = "tiff_lzw"
        self.to_pil().save(buffer, format=fmt, **kwargs)
        return buffer.getvalue()

    def _repr_png_(self) -> bytes:
        return self._encode("PNG", None)

    def save(self, path: str | os.PathLike, dpi: float | None = None) -> Path:
        """Write PNG or TIFF (by suffix) atomically: a temporary file in the same folder,
        renamed over the target only once complete, so no half-written file is ever seen."""
        path = Path(path)
        fmt = check_output_path(path)
        data = self._encode(fmt, dpi or self.dpi)
        write_atomically(path, data)
        return path

    def __repr__(self) -> str:
        return f"StippleImage({self.pixels.shape[1]}x{self.pixels.shape[0]})"


def check_output_path(path: Path) -> str:
    """The format for ``path``; raises before any rendering if it cannot be written."""
    suffix = path.suffix.lower()
    if suffix not in OUTPUT_SUFFIXES:
        raise UsageError(f"cannot write {path}: unknown image format {suffix or '(no suffix)'!r} "
                         "(use .png, .tif or .tiff)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: folder {folder} does not exist")
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"cannot write {path}: folder {folder} is not writable")
    return "PNG" if suffix == ".png" else "TIFF"


def write_atomically(path: Path, data: bytes) -> None:
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror}") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes files private; outputs are ordinary files
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as exc:  # interrupted too: leave no .part file behind
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {path}: {exc.strerror}") from None
        raise
