"""Write what the viewer's build needs from Python: ``python -m stipple.viewer.build WEBDIR``.

Into ``WEBDIR/generated`` (bundled into the page): ``shaders.json``, every program resolved for
WebGL2 by ``gpu.programs.emit_all``, and ``schema.json``, the fields the panel is made from.
Into ``WEBDIR/public/data`` (copied beside the page): the built-in bunny and the default seed's
noise textures, in the scene format. Both folders are build output, ignored by git.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..gpu.programs import emit_all
from .scene import SHIPPED_NOISE, bunny_scene, encode_noise
from .schema import viewer_schema


def write_if_changed(path: Path, data: bytes) -> None:
    """Leave files that are already right alone, so Vite's watcher and make see no change."""
    if path.exists() and path.read_bytes() == data:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)


def build(web: Path) -> list[Path]:
    generated, data = web / "generated", web / "public" / "data"
    files = {
        generated / "shaders.json": json.dumps(emit_all("webgl2"), indent=1).encode() + b"\n",
        generated / "schema.json": json.dumps(viewer_schema(), indent=1).encode() + b"\n",
        data / "bunny.stpl": bunny_scene(),
    }
    for res, seed in SHIPPED_NOISE:
        files[data / f"noise-{res}-{seed}.stpl"] = encode_noise(res, seed)
    for path, content in files.items():
        write_if_changed(path, content)
    return list(files)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m stipple.viewer.build WEBDIR", file=sys.stderr)
        return 2
    for path in build(Path(args[0])):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
