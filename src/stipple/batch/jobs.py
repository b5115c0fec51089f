"""An item made ready to draw, and the drawing of it.

``make_job`` resolves an item's style, camera and options (the batch's flags, then the
item's own on top) into a ``Job``: a small picklable value that goes to wherever the item is
drawn (this process, a worker process, a Ray actor on another machine). ``draw_job`` draws it
there, through the same calls as ``stipple render`` and ``stipple volume`` (so the file is
byte-identical to theirs), and returns a ``Result``: the output file's bytes, or the item's
one-line error. It never raises for a bad item; the batch writes the files.
"""

from __future__ import annotations

import os
import socket
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from ..camera import Camera
from ..errors import StippleError, UsageError, VolumeWarning
from ..options import parse_vector
from ..style import Style
from .items import VOLUME_LOADING, BatchItem

# --format -> the suffix of its files
FORMATS = {"png": ".png", "tif": ".tif", "svg": ".svg", "pdf": ".pdf"}
# file suffix -> how an item is drawn for it: "image", a StippleImage (its encode chooses PNG
# or TIFF by the suffix); "vector", a VectorDrawing (its save chooses SVG or PDF), as
# `stipple render -o x.svg` draws it
DRAWINGS = {".png": "image", ".tif": "image", ".tiff": "image", ".svg": "vector",
            ".pdf": "vector"}
MESH_ONLY = ("flat", "shading")


def check_format(fmt: str) -> str:
    """The suffix of ``--format``'s files."""
    if fmt not in FORMATS:
        raise UsageError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    suffix = FORMATS[fmt]
    check_suffix(suffix, f"--format {fmt}")
    return suffix


def check_suffix(suffix: str, what: str) -> None:
    if suffix.lower() not in DRAWINGS:
        raise UsageError(f"{what}: unknown output format {suffix!r} (use png, tif, svg or pdf)")


def is_vector(output: str) -> bool:
    """Whether ``output`` (a file name) is a vector drawing (SVG, PDF)."""
    return DRAWINGS.get(PurePosixPath(output).suffix.lower()) == "vector"


def checked_for_output(job: "Job") -> "Job":
    """``job``, or a UsageError where its style has no dots its vector output could hold."""
    if is_vector(job.output):
        from ..vector import check_vector_style

        check_vector_style(job.style)
    return job


@dataclass(frozen=True)
class SharedOptions:
    """The batch's flags, the defaults of every item: ``overrides`` holds Style, Camera and
    VolumeOptions fields as given (flag text), ``loading`` the raw-volume keys."""

    style: Any = None
    dpi: float | None = None
    max_memory: int | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    loading: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Job:
    """One item, resolved: what a worker needs to draw it and name its file."""

    index: int
    input: str
    output: str                      # below OUTDIR, POSIX separators, with its suffix
    kind: str                        # "mesh" or "volume"
    style: Style
    camera: Camera
    dpi: float | None = None
    volume_options: Any = None       # VolumeOptions, for volumes
    loading: dict[str, Any] = field(default_factory=dict)
    max_memory: int | None = None


@dataclass
class Result:
    """What became of one item: ``data`` holds its file's bytes when it was drawn."""

    index: int
    status: str                      # "ok" or "failed"
    error: str | None = None
    exit_code: int = 0               # the code `stipple render` would exit with for it
    seconds: float = 0.0
    data: bytes | None = None
    warnings: list[str] = field(default_factory=list)
    worker: str = ""


def parse_dpi(value: Any, what: str = "--dpi") -> float | None:
    if value is None:
        return None
    try:
        dpi = float(value)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be a number, got {value!r}") from None
    if not 1 <= dpi <= 100000:
        raise UsageError(f"{what} must be between 1 and 100000, got {value}")
    return dpi


def parse_shape(value: Any) -> tuple[int, int, int] | None:
    """``--shape X,Y,Z`` (or a sequence of three counts) for raw volumes."""
    if value is None:
        return None
    parts = [p.strip() for p in value.split(",")] if isinstance(value, str) else list(value)
    if len(parts) != 3 or not all(str(p).isdigit() for p in parts):
        raise UsageError(f"--shape must be three voxel counts X,Y,Z, got {value!r}")
    return tuple(int(p) for p in parts)


def volume_loading(values: dict[str, Any]) -> dict[str, Any]:
    """The volume loaders' keywords from the flags' or a manifest's values."""
    endian = values.get("endian")
    if endian is not None and endian not in ("little", "big"):
        raise UsageError(f"--endian must be little or big, got {endian!r}")
    spacing = values.get("spacing")
    return {"shape": parse_shape(values.get("shape")), "dtype": values.get("dtype"),
            "endian": endian or "little", "series": values.get("series"),
            "spacing": None if spacing is None else parse_vector(spacing, 3, "--spacing")}


def make_job(index: int, item: BatchItem, output: str, shared: SharedOptions) -> Job:
    """``item`` resolved against the batch's flags; raises for an item that cannot be
    drawn as it is described (a bad value in its manifest row, a volume option on a mesh)."""
    from ..render import resolve
    from ..volume.options import VolumeOptions, split_overrides, volume_fields

    own = dict(item.options)
    style_name = own.pop("style", shared.style)
    dpi = parse_dpi(own.pop("dpi"), "dpi") if "dpi" in own else shared.dpi
    own_loading = {k: own.pop(k) for k in VOLUME_LOADING if k in own}
    volume_keys = set(volume_fields())
    if item.kind == "mesh":
        for key in list(own_loading) + [k for k in own if k in volume_keys]:
            raise UsageError(f"{key} applies to volumes; {item.input} is a mesh")
        merged = {k: v for k, v in shared.overrides.items() if k not in volume_keys}
        merged.update(own)
        style, camera = resolve(style_name, None, **merged)
        return checked_for_output(Job(index, str(item.input), output, "mesh", style, camera,
                                      dpi, max_memory=shared.max_memory))
    for key in MESH_ONLY:
        if key in own:
            raise UsageError(f"{key} applies to meshes; {item.input} is a volume")
    merged = {k: v for k, v in shared.overrides.items() if k not in MESH_ONLY}
    merged.update(own)
    volume_changes, rest = split_overrides(merged)
    options = VolumeOptions().replace(**volume_changes)
    style, camera = resolve(style_name, Camera(up="z"), **rest)
    loading = volume_loading({**shared.loading, **own_loading})
    return checked_for_output(Job(index, str(item.input), output, "volume", style, camera, dpi,
                                  options, loading, shared.max_memory))


def check_shared(shared: SharedOptions, suffix: str = ".png") -> None:
    """Raise for flags that no item could be drawn with into ``suffix`` files (before any is
    drawn)."""
    mesh = BatchItem(Path("check.ply"), "check", "mesh")
    volume = BatchItem(Path("check.nrrd"), "check", "volume")
    make_job(0, mesh, "check" + suffix, shared)
    make_job(0, volume, "check" + suffix, shared)


# -- where it is drawn ---------------------------------------------------------------------------

def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _draw(job: Job, path: Path):
    """The item's drawing, by the calls `stipple render` / `stipple volume` make."""
    vector = is_vector(job.output)
    if job.kind == "mesh":
        from ..render import render

        return render(path, job.style, job.camera, dpi=job.dpi, progress=False,
                      max_memory=job.max_memory, vector=vector)
    from ..volume import render_volume

    return render_volume(path, job.style, job.camera, dpi=job.dpi, options=job.volume_options,
                         progress=False, max_memory=job.max_memory, vector=vector,
                         **job.loading)


def file_bytes(drawing: Any, name: str, dpi: float | None) -> bytes:
    """The bytes of ``drawing`` saved as ``name`` (its suffix chooses the format): through its
    ``encode`` where it has one, else written by its ``save`` into a temporary folder."""
    encode = getattr(drawing, "encode", None)
    if encode is not None:
        return encode(name, dpi)
    with tempfile.TemporaryDirectory(prefix="stipple-") as folder:
        path = Path(folder) / PurePosixPath(name).name
        drawing.save(path, dpi=dpi)
        return path.read_bytes()


def draw_job(job: Job, source: Path | None = None) -> Result:
    """Draw ``job`` here. ``source`` is a local copy of the input (a Ray actor's, shipped
    through the object store); messages name the input as the batch was given it."""
    start = time.perf_counter()
    path = Path(source) if source is not None else Path(job.input)
    result = Result(job.index, "ok", worker=worker_name())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", VolumeWarning)
        try:
            drawing = _draw(job, path)
            result.data = file_bytes(drawing, job.output, job.dpi)
        except StippleError as exc:
            result.status, result.error, result.exit_code = "failed", str(exc), exc.exit_code
        except MemoryError:
            result.status, result.error, result.exit_code = "failed", "out of memory", 1
        except Exception as exc:  # a bug: the batch goes on, and the item says what broke
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            result.status, result.exit_code = "failed", 1
            result.error = f"internal error: {type(exc).__name__}" + (f": {first}" if first
                                                                      else "")
    result.warnings = [str(w.message) for w in caught if issubclass(w.category, VolumeWarning)]
    if source is not None:
        result.error = _as_given(result.error, path, job.input)
        result.warnings = [_as_given(w, path, job.input) for w in result.warnings]
    result.seconds = time.perf_counter() - start
    return result


def _as_given(message: str | None, copy: Path, original: str) -> str | None:
    return None if message is None else message.replace(str(copy), original)
