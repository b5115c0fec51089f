"""What Python writes for the viewer's build: every program resolved, every field described,
scene buffers the page can map without copying."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import stipple
from stipple.gpu.programs import build_source
from stipple.viewer.scene import decode, encode, encode_mesh
from stipple.viewer.schema import viewer_schema

SHADERS = Path(stipple.__file__).parent / "shaders"


def test_emit_all_writes_every_program_file_resolved_for_webgl2(tmp_path):
    result = subprocess.run([sys.executable, "-m", "stipple.gpu.programs", "--emit-all",
                             str(tmp_path)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    emitted = json.loads((tmp_path / "shaders.json").read_text())["programs"]
    on_disk = {f"{p.parent.name}/{p.name}" for p in SHADERS.glob("*/*.glsl")
               if p.parent.name != "lib"}
    assert set(emitted) == on_disk  # a new shader folder or file is emitted without a list
    for name, stages in emitted.items():
        for stage, parts in stages.items():
            source = parts["head"] + parts["body"]
            assert source == build_source(name, stage, "webgl2")
            assert source.startswith("#version 300 es\n")
            assert '#include' not in source


def test_every_style_field_gets_a_real_control():
    schema = viewer_schema()
    described = {f["name"]: f for f in schema["style"]}
    assert set(described) == set(stipple.Style().to_dict()) | {"noise_scale"}
    assert all(f["kind"] != "text" for f in described.values())
    assert described["tone"]["choices"] == ["stipple", "three-tone", "plain"]
    assert described["gamma"]["min"] == 0.0 and described["gamma"]["min_open"]
    assert "msaa:4" in described["aa"]["choices"] and "tangent:8" in described["aa"]["choices"]
    assert {f["kind"] for f in schema["volume"]} >= {"span", "list", "choice"}
    # every preset's switches are in the table the page looks them up in
    keys, table = schema["defines"]["keys"], schema["defines"]["table"]
    for preset in schema["presets"].values():
        style = {**stipple.Style().to_dict(), **preset["style"]}
        assert "|".join(str(style[k]) for k in keys) in table


def test_scene_buffers_keep_arrays_aligned_for_typed_views():
    arrays = {"a": np.arange(3, dtype=np.uint8), "b": np.arange(5, dtype=np.float32),
              "c": np.arange(7, dtype=np.uint16)}
    buffer = encode({"kind": "test"}, arrays)
    header_length = int.from_bytes(buffer[4:8], "little")
    assert header_length % 8 == 0
    header = json.loads(buffer[8:8 + header_length])
    assert all(entry["offset"] % 8 == 0 for entry in header["arrays"].values())
    _, decoded = decode(buffer)
    assert all(np.array_equal(decoded[k], v) for k, v in arrays.items())
    mesh = stipple.load_mesh(([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    header, decoded = decode(encode_mesh(mesh, "triangle"))
    assert header["kind"] == "mesh" and decoded["indices"].tolist() == [[0, 1, 2]]
    # the viewer culls back faces where Python found the mesh bounds a solid
    assert header["encloses"] is False
    assert decode(encode_mesh(stipple.io.mesh.bunny(), "bunny"))[0]["encloses"] is True


def test_the_build_ships_python_s_dot_data_under_the_names_the_server_uses(tmp_path, monkeypatch):
    """The static page's point sets and calibrations (one per measured dot size) are Python's,
    named as stipple view serves them; a file an earlier build left is removed."""
    from stipple.calibration import SIZES, measured_table
    from stipple.pointset import point_texels
    from stipple.viewer import build, server

    monkeypatch.setattr(build, "SHIPPED_NOISE", (("blue", 8, 0),))
    monkeypatch.setattr(build, "SHIPPED_POINT_SETS", (("white", 0),))
    data = tmp_path / "public" / "data"
    data.mkdir(parents=True)
    (data / "noise-8-0.stpl").write_bytes(b"an older build's name")
    written = {path.name for path in build.build(tmp_path)}
    on_disk = {path.name for path in data.iterdir()}
    assert on_disk == written - {"shaders.json", "schema.json"}
    assert "noise-8-0.stpl" not in on_disk
    _, arrays = decode((data / "points-white-0.stpl").read_bytes())
    assert np.array_equal(arrays["texels"], point_texels("white", 0))
    for size in SIZES:
        name = f"dot-table-white-0-d{size:g}.stpl"
        assert server._DOT_TABLE_PATH.match(f"/api/{name}")
        _, arrays = decode((data / name).read_bytes())
        assert np.array_equal(arrays["table"], measured_table("white", 0, size))
    assert server._NOISE_PATH.match("/api/noise-blue-8-0.stpl") and "noise-blue-8-0.stpl" in on_disk
    assert server._POINTS_PATH.match("/api/points-white-0.stpl")
