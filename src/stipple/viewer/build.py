"""Write what the viewer's build needs from Python: ``python -m stipple.viewer.build WEBDIR``.

Into ``WEBDIR/generated`` (bundled into the page): ``shaders.json``, every program resolved for
WebGL2 by ``gpu.programs.emit_all``, and ``schema.json``, the fields the panel is made from.
Into ``WEBDIR/public/data`` (copied beside the page): the built-in bunny and, for the default
seed, the noise textures, the point sets of round dots and their tone calibrations, in the
scene format. Both folders are build output, ignored by git.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..calibration import SIZES
from ..gpu.programs import emit_all
from .scene import (SHIPPED_NOISE, SHIPPED_POINT_SETS, bunny_scene, dot_table_name,
                    encode_dot_table, encode_noise, encode_points, noise_name, points_name)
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
    for kind, res, seed in SHIPPED_NOISE:
        files[data / noise_name(kind, res, seed)] = encode_noise(res, seed, kind)
    for kind, seed in SHIPPED_POINT_SETS:
        files[data / points_name(kind, seed)] = encode_points(kind, seed)
        for size in SIZES:
            files[data / dot_table_name(kind, seed, size)] = encode_dot_table(kind, seed, size)
    for path, content in files.items():
        write_if_changed(path, content)
    # data an earlier build shipped and this one does not (an older format's name) goes
    for path in data.glob("*.stpl"):
        if path not in files:
            path.unlink()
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
