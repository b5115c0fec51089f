"""Where the frames of an animation go: a video (MP4, WebM, GIF, encoded by PyAV, which ships
its own FFmpeg) or a folder of PNG frames ``0000.png``, ``0001.png``, ...

Every output is written under a temporary name beside the target (``.NAME.XXXX.part``) and moved
into place only when the last frame is in: an error or Ctrl-C part way leaves no partial video
and no half-written folder, and whatever stood at the target before is untouched. Everything that
can be checked before rendering (the format, the folder, the size a codec needs) is checked by
``check_output`` first, so a bad path fails before the first frame.

A frame folder also gets ``frames.json``: per frame the camera, the light and the matrices it was
drawn with, which ``stipple metrics`` reads to reproject one frame onto the next; with depth
maps (``--depth``) ``depth/0000.png``, ... hold each frame's depth buffer as 16-bit PNGs.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError, UsageError

# suffix -> (container format, codec, what it is)
VIDEO_FORMATS = {
    ".mp4": ("mp4", "libx264", "H.264 in MP4"),
    ".webm": ("webm", "libvpx-vp9", "VP9 in WebM"),
    ".gif": ("gif", "gif", "looping GIF"),
}
# Encoder settings. Stipples are the hardest content there is for a video codec (every dot an
# edge), so the quality is set high enough that single dots survive at 800x600; the preset is
# the fastest that keeps them, since encoding shares the cores with rendering.
CODEC_OPTIONS = {
    "libx264": {"crf": "18", "preset": "veryfast"},
    "libvpx-vp9": {"crf": "30", "b": "0", "deadline": "realtime", "cpu-used": "8",
                   "row-mt": "1"},
    # local palettes, shrunk to the greys each frame uses: two for black dots on white paper
    "gif": {"global_palette": "0"},
}
CONTAINER_OPTIONS = {"mp4": {"movflags": "+faststart"}, "gif": {"loop": "0"}}
SIDECAR = "frames.json"
DEPTH_FOLDER = "depth"
_FRAME_FILE = re.compile(r"^\d{4,}\.png$")


def output_kind(path: str | os.PathLike) -> str:
    """``frames`` for a folder (an existing folder, a trailing slash, or no suffix), else the
    video suffix; anything else is a usage error. Give the path as typed: a ``Path`` has
    already dropped a trailing slash."""
    text = os.fspath(path)
    path = Path(text)
    if path.is_dir() or text.endswith(("/", os.sep)) or path.suffix == "":
        return "frames"
    suffix = path.suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise UsageError(f"cannot write {path}: unknown animation format {suffix!r} (use .mp4, "
                         ".webm, .gif, or a folder for PNG frames)")
    return suffix[1:]


def _is_previous_frames(folder: Path) -> bool:
    """Whether ``folder`` holds nothing but an earlier run's frames (which a new run may
    replace); a folder with anything else in it is the user's and is never replaced."""
    for entry in folder.iterdir():
        if entry.is_file() and (_FRAME_FILE.match(entry.name) or entry.name == SIDECAR):
            continue
        if entry.is_dir() and entry.name == DEPTH_FOLDER and all(
                e.is_file() and _FRAME_FILE.match(e.name) for e in entry.iterdir()):
            continue
        return False
    return True


def check_output(path: str | os.PathLike, size: tuple[int, int],
                 transparent: bool = False) -> str:
    """The output's kind; raises before anything is rendered if it cannot be written."""
    kind = output_kind(path)
    path = Path(path)
    target = Path(str(path).rstrip("/" + os.sep) or ".")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {path}: folder {folder} is not writable")
    if kind == "frames":
        if target.exists() and not target.is_dir():
            raise OutputError(f"cannot write frames to {path}: it is a file")
        if target.is_dir() and not _is_previous_frames(target):
            raise OutputError(f"cannot write frames to {path}: the folder holds other files "
                              "(give a new or an empty folder, or one of earlier frames)")
        return kind
    if target.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    if transparent:
        raise UsageError(f"--transparent needs PNG frames: {VIDEO_FORMATS['.' + kind][2]} "
                         "has no alpha here (write to a folder instead)")
    if kind in ("mp4", "webm") and (size[0] % 2 or size[1] % 2):
        raise UsageError(f"{kind.upper()} video needs an even width and height (4:2:0 "
                         f"colour), got {size[0]}x{size[1]}")
    return kind


def frame_rate(fps: float) -> Fraction:
    return Fraction(fps).limit_denominator(1001)


class FrameFolder:
    """PNG frames into a temporary folder, moved into place by ``commit``."""

    def __init__(self, path: Path, frames: int, *, depth: bool = False):
        self.path = Path(str(path).rstrip("/" + os.sep) or ".")
        self.digits = max(4, len(str(max(frames - 1, 0))))
        self.depth = depth
        self.records: list[dict[str, Any]] = []
        folder = self.path.parent if str(self.path.parent) else Path(".")
        try:
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".part",
                                             dir=folder))
            os.chmod(self.tmp, 0o777 & ~_umask())  # mkdtemp makes folders private
            if depth:
                (self.tmp / DEPTH_FOLDER).mkdir()
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror}") from None

    def name(self, index: int) -> str:
        return f"{index:0{self.digits}d}.png"

    def write(self, index: int, image, depth: np.ndarray | None = None,
              record: dict[str, Any] | None = None) -> None:
        try:
            image.save(self.tmp / self.name(index))
            if self.depth and depth is not None:
                from PIL import Image

                levels = np.rint(np.clip(depth, 0.0, 1.0) * 65535.0).astype(np.uint16)
                Image.fromarray(levels).save(self.tmp / DEPTH_FOLDER / self.name(index))
        except OutputError:
            raise
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror}") from None
        if record is not None:
            self.records.append(dict(record, file=self.name(index)))

    def commit(self, meta: dict[str, Any]) -> Path:
        sidecar = dict(meta, frames=self.records,
                       depth=f"{DEPTH_FOLDER}/" if self.depth else None)
        old = None
        try:
            (self.tmp / SIDECAR).write_text(_sidecar_text(sidecar))
            if self.path.is_dir():  # an earlier run's frames (check_output made sure)
                old = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".old",
                                            dir=self.path.parent))
                os.replace(self.path, old / "frames")
            os.replace(self.tmp, self.path)
        except OSError as exc:
            if old is not None and not self.path.exists():
                os.replace(old / "frames", self.path)  # put the earlier frames back
            raise OutputError(f"cannot write {self.path}: {exc.strerror}") from None
        finally:
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        return self.path

    def abort(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)


def _sidecar_text(sidecar: dict[str, Any]) -> str:
    """JSON with one line per frame, so the file reads (and diffs) frame by frame."""
    head = {k: v for k, v in sidecar.items() if k != "frames"}
    lines = [json.dumps(record) for record in sidecar["frames"]]
    return (json.dumps(head)[:-1] + ', "frames": [\n' + ",\n".join(lines) + "\n]}\n")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Grey to limited-range luma (16..235, what players assume for H.264 and VP9); chroma is
# neutral.
_LIMITED_RANGE = ((np.arange(256) * 219 + 127) // 255 + 16).astype(np.uint8)


class VideoFile:
    """A video encoded by PyAV into a temporary file, moved into place by ``commit``."""

    def __init__(self, path: Path, kind: str, size: tuple[int, int], fps: float):
        import av

        self.path, self.kind, self.size = Path(path), kind, size
        container_format, codec, _ = VIDEO_FORMATS["." + kind]
        folder = self.path.parent if str(self.path.parent) else Path(".")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part",
                                       dir=folder)
            os.close(fd)
            os.chmod(tmp, 0o666 & ~_umask())
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror}") from None
        self.tmp = Path(tmp)
        try:
            self.container = av.open(str(self.tmp), "w", format=container_format,
                                     options=CONTAINER_OPTIONS.get(container_format, {}))
            self.stream = self.container.add_stream(codec, rate=frame_rate(fps))
            self.stream.width, self.stream.height = size
            self.stream.pix_fmt = "pal8" if kind == "gif" else "yuv420p"
            self.stream.options = dict(CODEC_OPTIONS[codec])
        except Exception:
            self.abort()
            raise
        self.index = 0

    def _video_frame(self, grey: np.ndarray):
        import av

        if self.kind == "gif":
            # the greys this frame uses, as palette indices in order of brightness
            levels = np.flatnonzero(np.bincount(grey.ravel(), minlength=256))
            index_of = np.zeros(256, dtype=np.uint8)
            index_of[levels] = np.arange(len(levels))
            palette = np.zeros((256, 4), dtype=np.uint8)
            palette[:len(levels), 0] = 255  # ARGB
            palette[:len(levels), 1:] = levels[:, None]
            return av.VideoFrame.from_ndarray((index_of[grey], palette), format="pal8")
        luma = _LIMITED_RANGE[grey]
        height, width = grey.shape
        planes = np.concatenate([luma, np.full((height // 2, width), 128, np.uint8)])
        return av.VideoFrame.from_ndarray(planes, format="yuv420p")

    def write(self, index: int, image, depth=None, record=None) -> None:
        frame = self._video_frame(np.asarray(image.grey))
        frame.pts = self.index
        self.index += 1
        self._mux(self.stream.encode(frame))

    def _mux(self, packets) -> None:
        try:
            for packet in packets:
                self.container.mux(packet)
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from None

    def commit(self, meta: dict[str, Any] | None = None) -> Path:
        self._mux(self.stream.encode())  # flush the encoder's delayed frames
        self.container.close()
        try:
            os.replace(self.tmp, self.path)
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {exc.strerror}") from None
        return self.path

    def abort(self) -> None:
        container = getattr(self, "container", None)
        if container is not None:
            try:
                container.close()
            except Exception:  # a half-set-up stream may refuse to close: the file goes anyway
                pass
        try:
            os.unlink(self.tmp)
        except OSError:
            pass


def open_output(path: Path, kind: str, size: tuple[int, int], fps: float, frames: int, *,
                depth: bool = False):
    """A FrameFolder or a VideoFile for ``path`` (``kind`` from ``check_output``)."""
    if kind == "frames":
        return FrameFolder(path, frames, depth=depth)
    return VideoFile(path, kind, size, fps)
