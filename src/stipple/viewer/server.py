"""``stipple view``: a small HTTP server for the built viewer and one model.

It serves exactly the files of the built viewer (a table made when it starts, so no request
path ever reaches the file system), the model given on the command line, and what the page draws
with for other seeds and resolutions than the built files hold: noise textures computed by
``stipple.noise``, round dots' point sets by ``stipple.pointset`` and their tone calibrations by
``stipple.calibration`` (measured through OpenGL, on one thread that owns the context). Anything
else, also any path with ``..``, a backslash or an encoded separator, gets 404; there are no
directory listings.
"""

from __future__ import annotations

import ipaddress
import json
import mimetypes
import re
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Callable

from ..calibration import SIZES
from ..errors import UsageError
from ..noise import KINDS as NOISE_KINDS
from ..noise import NOISE_RES_RANGE
from ..pointset import KINDS as POINT_KINDS
from .scene import encode_dot_table, encode_noise, encode_points

STATIC_PACKAGE_DIR = ("viewer", "static")
# the names of scene.noise_name, points_name and dot_table_name under /api/
_NOISE_PATH = re.compile(r"^/api/noise-([a-z]{1,8})-(\d{1,3})-(\d{1,10})\.stpl$")
_POINTS_PATH = re.compile(r"^/api/points-([a-z]{1,8})-(\d{1,10})\.stpl$")
_DOT_TABLE_PATH = re.compile(r"^/api/dot-table-([a-z]{1,8})-(\d{1,10})-d(\d{1,2}(?:\.\d{1,3})?)\.stpl$")
_TYPES = {".js": "text/javascript", ".css": "text/css", ".html": "text/html; charset=utf-8",
          ".json": "application/json", ".stpl": "application/octet-stream",
          ".svg": "image/svg+xml", ".png": "image/png"}


def static_root() -> Path:
    return Path(str(resources.files("stipple").joinpath(*STATIC_PACKAGE_DIR)))


def viewer_files(root: Path) -> dict[str, Path]:
    """URL path -> file for every regular file under ``root`` (links are not followed)."""
    files = {}
    for path in sorted(root.rglob("*")):
        if path.is_file() and not path.is_symlink():
            url = "/" + path.relative_to(root).as_posix()
            files[url] = path
    if "/index.html" in files:
        files["/"] = files["/index.html"]
    return files


def check_built(root: Path) -> None:
    if not (root / "index.html").is_file():
        raise UsageError(f"the viewer is not built ({root / 'index.html'} is missing): run "
                         "`make viewer` in a source checkout, or install a built package")


@lru_cache(maxsize=8)
def _noise(kind: str, res: int, seed: int) -> bytes:
    return encode_noise(res, seed, kind)


@lru_cache(maxsize=8)
def _points(kind: str, seed: int) -> bytes:
    return encode_points(kind, seed)


@lru_cache(maxsize=32)
def _dot_table(kind: str, seed: int, dot_pixels: float) -> bytes:
    return encode_dot_table(kind, seed, dot_pixels)


def _computed(path: str, gl_thread: ThreadPoolExecutor) -> bytes | None:
    """The noise, point set or calibration a path of the API names, or None for any other."""
    match = _NOISE_PATH.match(path)
    if match:
        kind, res, seed = match.group(1), int(match.group(2)), int(match.group(3))
        if (kind in NOISE_KINDS and NOISE_RES_RANGE[0] <= res <= NOISE_RES_RANGE[1]
                and seed < 2**32):
            return _noise(kind, res, seed)
        return None
    match = _POINTS_PATH.match(path)
    if match:
        kind, seed = match.group(1), int(match.group(2))
        if kind in POINT_KINDS and seed < 2**32:
            return _points(kind, seed)
        return None
    match = _DOT_TABLE_PATH.match(path)
    if match:
        kind, seed, size = match.group(1), int(match.group(2)), float(match.group(3))
        if kind in POINT_KINDS and seed < 2**32 and size in SIZES:
            return gl_thread.submit(_dot_table, kind, seed, size).result()
    return None


class ViewerServer(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, address: tuple[str, int], files: dict[str, Path],
                 scene: bytes | None, scene_name: str | None):
        self.files, self.scene, self.scene_name = files, scene, scene_name
        # The tone calibration of a seed that is neither shipped nor cached is measured by
        # drawing: the GL context is made on, and used from, this one thread alone (a context
        # is current on the thread that made it); requests wait for it.
        self.gl_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="stipple-view-gl")
        super().__init__(address, ViewerRequestHandler)
        port = self.server_address[1]
        # On loopback, only requests that name this machine by a loopback name are answered:
        # a page elsewhere that points its own host name at 127.0.0.1 (DNS rebinding) gets 403.
        self.allowed_hosts = None if not is_loopback(address[0]) else {
            f"{name}:{port}" for name in ("127.0.0.1", "localhost", "[::1]")}

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        shown = f"[{host}]" if ":" in host else host
        return f"http://{shown}:{port}/"


class ViewerRequestHandler(BaseHTTPRequestHandler):
    server: ViewerServer
    server_version = "stipple-view"
    sys_version = ""

    def log_message(self, format: str, *args) -> None:  # quiet: the terminal shows the URL
        pass

    def do_HEAD(self) -> None:
        self._respond(head=True)

    def do_GET(self) -> None:
        self._respond(head=False)

    def _send(self, status: int, body: bytes, content_type: str, head: bool,
              cache: bool = False) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Cache-Control", "max-age=3600" if cache else "no-store")
        self.end_headers()
        if not head:
            self.wfile.write(body)

    def _not_found(self, head: bool) -> None:
        self._send(HTTPStatus.NOT_FOUND, b"not found\n", "text/plain; charset=utf-8", head)

    def _respond(self, head: bool) -> None:
        # The raw path, query cut off; it is compared with known paths as it is, never decoded
        # or joined to a folder, so /../, %2e%2e and absolute paths simply match nothing.
        path = self.path.split("?", 1)[0].split("#", 1)[0]
        server = self.server
        host = (self.headers.get("Host") or "").lower()
        if server.allowed_hosts is not None and host not in server.allowed_hosts:
            self._send(HTTPStatus.FORBIDDEN, b"forbidden\n", "text/plain; charset=utf-8", head)
            return
        if path == "/api/config.json":
            config = {"server": True, "scene": "api/scene.stpl" if server.scene else None,
                      "name": server.scene_name}
            self._send(HTTPStatus.OK, json.dumps(config).encode(), "application/json", head)
            return
        if path == "/api/scene.stpl" and server.scene is not None:
            self._send(HTTPStatus.OK, server.scene, "application/octet-stream", head)
            return
        if path.startswith("/api/"):
            try:
                body = _computed(path, server.gl_thread)
            except Exception as exc:  # no GL driver for a calibration, a full disk: say so
                message = f"error: {str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__}\n"
                self._send(HTTPStatus.INTERNAL_SERVER_ERROR, message.encode(),
                           "text/plain; charset=utf-8", head)
                return
            if body is not None:
                self._send(HTTPStatus.OK, body, "application/octet-stream", head, cache=True)
                return
        file = server.files.get(path)
        if file is None:
            self._not_found(head)
            return
        try:
            body = file.read_bytes()
        except OSError:
            self._not_found(head)
            return
        content_type = (_TYPES.get(file.suffix)
                        or mimetypes.guess_type(file.name)[0] or "application/octet-stream")
        self._send(HTTPStatus.OK, body, content_type, head, cache=file.suffix == ".stpl")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def make_server(host: str, port: int, scene: bytes | None = None,
                scene_name: str | None = None, root: Path | None = None) -> ViewerServer:
    root = root if root is not None else static_root()
    check_built(root)
    try:
        return ViewerServer((host, port), viewer_files(root), scene, scene_name)
    except OSError as exc:
        raise UsageError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None


def serve(server: ViewerServer, ready: Callable[[str], None] | None = None) -> None:
    """Serve until Ctrl-C (or ``server.shutdown()`` from another thread), then close."""
    if ready is not None:
        threading.Thread(target=ready, args=(server.url,), daemon=True).start()
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
        server.gl_thread.shutdown(wait=False, cancel_futures=True)
