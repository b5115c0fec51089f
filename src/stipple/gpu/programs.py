"""Shader loading: one preamble per target, ``#include`` resolved in one place, programs cached.

Shader files under ``stipple/shaders`` carry no ``#version`` line. A file holds every stage of
one program behind ``#if defined VERTEX_SHADER`` / ``FRAGMENT_SHADER`` guards, and pulls shared
functions from ``shaders/lib`` with ``#include "lib/name.glsl"``. The same expansion feeds the
Python renderer (desktop GLSL 3.30 core) and a WebGL2 viewer (GLSL ES 3.00), so the two can never
drift: ``python -m stipple.gpu.programs FILE --target webgl2 --stage fragment`` prints what the
browser compiles.
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources
from typing import Mapping

import numpy as np

from ..errors import GPUError

PREAMBLES = {
    "desktop": "#version 330 core\n",
    "webgl2": (
        "#version 300 es\n"
        "precision highp float;\nprecision highp int;\n"
        "precision highp sampler2D;\nprecision highp sampler3D;\n"
    ),
}

STAGES = {"vertex": "VERTEX_SHADER", "fragment": "FRAGMENT_SHADER"}

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


@lru_cache(maxsize=None)
def read_source(name: str) -> str:
    """The text of ``shaders/<name>``."""
    path = resources.files("stipple").joinpath("shaders", *name.split("/"))
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise GPUError(f"shader file not found: {name}") from None


def expand_includes(name: str) -> str:
    """Source of ``name`` with every ``#include`` replaced by its file, each file at most once.

    Include-once keeps shared libraries free of guard boilerplate; a file included from two
    places lands where it is first needed.
    """
    seen: set[str] = set()

    def expand(current: str) -> str:
        if current in seen:
            return ""
        seen.add(current)
        return _INCLUDE.sub(lambda m: expand(m.group(1)), read_source(current))

    return expand(name)


def source_head(stage: str, target: str = "desktop") -> str:
    """What comes before the option defines: the target's preamble and the stage define."""
    if stage not in STAGES:
        raise ValueError(f"unknown shader stage {stage!r}")
    return PREAMBLES[target] + f"#define {STAGES[stage]} 1\n"


def define_lines(defines: Mapping[str, object] | None) -> str:
    """``#define`` lines for the options, sorted by name; False and None leave a name undefined,
    True defines it as 1."""
    lines = []
    for key, value in sorted((defines or {}).items()):
        if value is False or value is None:
            continue
        lines.append(f"#define {key} {1 if value is True else value}\n")
    return "".join(lines)


BODY_START = "#line 1\n"


def build_source(name: str, stage: str, target: str = "desktop",
                 defines: Mapping[str, object] | None = None) -> str:
    """Complete source of one stage: preamble, stage and option defines, then the body."""
    return source_head(stage, target) + define_lines(defines) + BODY_START + expand_includes(name)


def program_names() -> list[str]:
    """Every shader file that is a program (not a library under ``lib/``), as ``dir/file.glsl``."""
    root = resources.files("stipple").joinpath("shaders")
    names = []
    for folder in sorted(root.iterdir(), key=lambda p: p.name):
        if folder.is_dir() and folder.name != "lib":
            names += [f"{folder.name}/{f.name}" for f in sorted(folder.iterdir(),
                                                                 key=lambda p: p.name)
                      if f.name.endswith(".glsl")]
    return names


def emit_all(target: str = "webgl2") -> dict:
    """Every program's stages for ``target``, resolved: a stage's complete source is ``head``,
    then the option defines as ``define_lines`` writes them, then ``body``. The viewer's build
    writes this once, so the browser compiles exactly what ``build_source`` gives."""
    return {
        "target": target,
        "body_start": BODY_START,
        "programs": {name: {stage: {"head": source_head(stage, target),
                                    "body": BODY_START + expand_includes(name)}
                            for stage in STAGES}
                     for name in program_names()},
    }


def program(ctx, name: str, defines: Mapping[str, object] | None = None):
    """The compiled program for ``name`` with ``defines``, compiled once per context (and
    released with it: ``gpu.context.release_context``)."""
    from .context import context_cache

    programs = context_cache(ctx, "programs")
    key = (name, tuple(sorted((defines or {}).items())))
    cached = programs.get(key)
    if cached is not None:
        return cached
    vertex = build_source(name, "vertex", "desktop", defines)
    fragment = build_source(name, "fragment", "desktop", defines)
    try:
        prog = ctx.program(vertex_shader=vertex, fragment_shader=fragment)
    except Exception as exc:
        # the compiler's log, one line: the first error it names
        log = [line.strip() for line in str(exc).splitlines() if line.strip()]
        first = next((line for line in log if "error" in line.lower() and line[0].isdigit()),
                     log[-1] if log else type(exc).__name__)
        raise GPUError(f"shader {name} failed to compile: {first}") from None
    programs[key] = prog
    return prog


def column_major(matrix) -> tuple[float, ...]:
    """A matrix as a mat3/mat4 uniform value: moderngl takes matrices column by column."""
    return tuple(np.asarray(matrix, dtype=np.float64).T.flatten())


def set_uniforms(prog, values: Mapping[str, object]) -> None:
    """Set the uniforms the program really has; the compiler drops unused ones per variant."""
    for key, value in values.items():
        if key in prog:
            prog[key].value = value


def _main() -> None:
    import argparse
    import json
    from pathlib import Path

    parser = argparse.ArgumentParser(description="Print a stipple shader as a target compiles it.")
    parser.add_argument("name", nargs="?",
                        help="file under stipple/shaders, e.g. surface/surface.glsl")
    parser.add_argument("--target", choices=sorted(PREAMBLES), default="webgl2")
    parser.add_argument("--stage", choices=sorted(STAGES), default="fragment")
    parser.add_argument("-D", dest="defines", action="append", default=[],
                        help="NAME or NAME=VALUE, repeatable")
    parser.add_argument("--emit-all", metavar="DIR", type=Path,
                        help="write every program, resolved for --target, to DIR/shaders.json")
    args = parser.parse_args()
    if args.emit_all is not None:
        args.emit_all.mkdir(parents=True, exist_ok=True)
        path = args.emit_all / "shaders.json"
        path.write_text(json.dumps(emit_all(args.target), indent=1) + "\n", encoding="utf-8")
        print(path)
        return
    if args.name is None:
        parser.error("give a shader file, or --emit-all DIR")
    defines = dict((d.split("=", 1) + ["1"])[:2] for d in args.defines)
    print(build_source(args.name, args.stage, args.target, defines), end="")


if __name__ == "__main__":
    _main()
