"""The house's seams: one registry of readers that both loaders dispatch on, format modules
that import only what they share, the progress display every drawing command uses (and
``--quiet``), and the shader constant that Python defines for the ray caster."""

from __future__ import annotations

import ast
import io
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from stipple.cli import main
from stipple.io import formats

IO_FOLDER = Path(resources.files("stipple").joinpath("io"))


def test_every_registered_reader_resolves_to_a_function():
    for reader in formats.READERS:
        function = reader.load()
        assert callable(function), reader
        assert reader.kind in ("mesh", "volume")
    # extensions are claimed once, and the longest one wins (.nii.gz is NIfTI, not gzip)
    every = [e for r in formats.READERS for e in r.extensions]
    assert len(every) == len(set(every))
    assert formats.by_extension(Path("scan.NII.GZ"), "volume").name == "NIfTI"
    assert formats.by_extension(Path("bunny.ply"), "mesh").name == "PLY"
    assert formats.by_extension(Path("bunny.ply"), "volume") is None


def test_the_loaders_dispatch_on_the_registry(monkeypatch, tmp_path):
    import stipple
    from stipple.io.base import Volume

    calls = []

    def fake(path, options):
        calls.append((Path(path).name, options.series))
        return Volume(np.arange(8, dtype=np.float32).reshape(2, 2, 2), (1.0, 1.0, 1.0),
                      source=str(path))

    import stipple.io.base

    # a new format is one registry entry (and its module): nothing else changes
    monkeypatch.setattr(stipple.io.base, "read_fake", fake, raising=False)
    fake_reader = formats.Reader("fake", "volume", (".fake",), "base:read_fake")
    monkeypatch.setattr(formats, "READERS", formats.READERS + (fake_reader,))
    path = tmp_path / "scan.fake"
    path.write_bytes(b"")
    volume = stipple.load_volume(path)
    assert calls == [("scan.fake", None)] and volume.data.shape == (2, 2, 2)


def _stipple_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:  # relative: from .base / from ..errors
                module = ("stipple.io." if node.level == 1 else "stipple.") + module
            if module.startswith("stipple"):
                names.add(module.rstrip("."))
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.startswith("stipple"))
    return names


def test_format_modules_import_only_what_they_share():
    modules = sorted(IO_FOLDER.glob("*_format.py"))
    assert len(modules) >= 5
    for module in modules:
        imported = _stipple_imports(module)
        assert imported <= {"stipple.errors", "stipple.io.base", "stipple.limits"}, (
            module.name, imported)


def test_progress_is_drawn_on_a_terminal_and_not_when_disabled():
    from rich.console import Console

    from stipple.progress import Progress

    out = io.StringIO()
    with Progress(console=Console(file=out, force_terminal=True, width=100), delay=0) as shown:
        with shown.task("rendering the thing", total=4) as task:
            task.update(2)
            shown._bar.refresh()
            assert shown.shown
    assert "rendering the thing" in out.getvalue()
    quiet = Progress(False)
    assert not quiet.enabled and quiet._bar is None
    quiet.task("nothing", total=3).update(1)  # no display, no error
    quiet.close()


def test_progress_waits_before_it_appears():
    from rich.console import Console

    from stipple.progress import Progress

    out = io.StringIO()
    with Progress(console=Console(file=out, force_terminal=True), delay=30) as shown:
        shown.task("quick", total=1).update(1)
        assert not shown.shown
    assert "quick" not in out.getvalue()


@pytest.mark.parametrize("command", ["render", "volume"])
def test_quiet_turns_the_progress_display_off(monkeypatch, capsys, tmp_path, box_obj, command):
    import stipple.progress as progress

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr(progress, "PROGRESS_AFTER_S", 0.0)
    if command == "render":
        source = box_obj
    else:
        source = tmp_path / "ramp.npy"
        np.save(source, np.linspace(0, 1, 16 ** 3, dtype=np.float32).reshape(16, 16, 16))
    args = [command, str(source), "-o", str(tmp_path / "a.png"), "--size", "64x64"]
    assert main(args) == 0
    shown = capsys.readouterr().err
    assert "loading" in shown or "rendering" in shown  # the display was drawn
    assert main(args + ["--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_max_ranges_comes_from_python(gl):
    from stipple.errors import GPUError
    from stipple.gpu.programs import program
    from stipple.passes.volume_pass import MAX_RANGES, volume_defines
    from stipple.style import Style

    defines = volume_defines(Style(), mode="dvr")
    assert defines["MAX_RANGES"] == MAX_RANGES
    prog = program(gl, "volume/raycast.glsl", defines)
    assert prog["u_ranges"].array_length == MAX_RANGES
    wider = program(gl, "volume/raycast.glsl", dict(defines, MAX_RANGES=MAX_RANGES + 3))
    assert wider["u_ranges"].array_length == MAX_RANGES + 3
    without = {k: v for k, v in defines.items() if k != "MAX_RANGES"}
    with pytest.raises(GPUError, match="MAX_RANGES"):
        program(gl, "volume/raycast.glsl", without)
