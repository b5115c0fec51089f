"""The rendered picture: an array you can use, a file you can write, a PNG Jupyter shows."""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import OutputError, UsageError

OUTPUT_SUFFIXES = (".png", ".tif", ".tiff")
VECTOR_SUFFIXES = (".svg", ".pdf")  # written from a VectorDrawing (stipple/vector)


class StippleImage:
    """H×W uint8 grey (0 ink, 255 paper), or H×W×2 grey plus alpha for a transparent background.
    ``np.asarray(img)`` gives the pixels."""

    def __init__(self, pixels: np.ndarray, dpi: float | None = None):
        self.pixels = np.array(pixels, dtype=np.uint8, order="C")  # its own copy
        self.pixels.flags.writeable = False  # the picture saved is the picture drawn
        self.dpi = dpi

    def __array__(self, dtype=None, copy=None):
        """The pixels for numpy: ``np.asarray(img)`` a read-only view, ``np.array(img)`` (or
        ``copy=True``, or another dtype) a copy of one's own; ``copy=False`` with a dtype that
        needs a conversion raises, as numpy asks."""
        converts = dtype is not None and np.dtype(dtype) != self.pixels.dtype
        if copy is False and converts:
            raise ValueError(f"StippleImage holds uint8 pixels: {np.dtype(dtype)} needs a copy")
        if copy or converts:
            return self.pixels.astype(dtype if dtype is not None else np.uint8, copy=True)
        return self.pixels.view()  # read-only, as the buffer it looks at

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

    def encode(self, path: str | os.PathLike, dpi: float | None = None) -> bytes:
        """The bytes ``save(path, dpi)`` writes, PNG or TIFF by the suffix: what a worker on
        another machine sends back for the file to be written where the run is."""
        return self._encode(image_format(Path(path)), dpi or self.dpi)

    def save(self, path: str | os.PathLike, dpi: float | None = None) -> Path:
        """Write PNG or TIFF (by suffix) atomically: a temporary file in the same folder,
        renamed over the target only once complete, so no half-written file is ever seen."""
        path = Path(path)
        check_output_path(path)
        write_atomically(path, self.encode(path, dpi))
        return path

    def __repr__(self) -> str:
        return f"StippleImage({self.pixels.shape[1]}x{self.pixels.shape[0]})"


def image_format(path: Path) -> str:
    """PIL's name of the format ``path``'s suffix asks for: PNG or TIFF."""
    suffix = path.suffix.lower()
    if suffix in VECTOR_SUFFIXES:
        raise UsageError(f"cannot write {path} from pixels: an SVG or PDF holds the dots "
                         "themselves; render with vector=True and save the VectorDrawing")
    if suffix not in OUTPUT_SUFFIXES:
        raise UsageError(f"cannot write {path}: unknown image format {suffix or '(no suffix)'!r} "
                         "(use .png, .tif or .tiff, or .svg or .pdf for a vector drawing)")
    return "PNG" if suffix == ".png" else "TIFF"


def check_output_path(path: Path) -> str:
    """The format for ``path``; raises before any rendering if it cannot be written."""
    fmt = image_format(path)
    check_output_folder(path)
    return fmt


def check_output_folder(path: Path) -> None:
    """Raises before any rendering if no file can be written at ``path``."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: folder {folder} does not exist")
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"cannot write {path}: folder {folder} is not writable")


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
