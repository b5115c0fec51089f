"""The command line: flags reach the renderer, and every bad input is one line on stderr with a
documented exit code, no traceback and no new or clobbered file."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import run_cli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_render_writes_the_picture_with_flags(capsys, tmp_path, box_obj):
    out = tmp_path / "box.png"
    code, stdout, err = run_cli(capsys, "render", box_obj, "-o", out, "--size", "200x100",
                                "--style", "charcoal", "--view", "30,20", "--seed", "3")
    assert code == 0 and err == "" and stdout.strip() == str(out)
    image = np.asarray(Image.open(out))
    assert image.shape == (100, 200) and (image < 128).any() and (image == 255).any()


def test_flags_override_the_preset(capsys, tmp_path, box_obj):
    import stipple
    out = tmp_path / "box.png"
    run_cli(capsys, "render", box_obj, "-o", out, "--size", "160x120", "--style", "charcoal",
            "--gamma", "2.7", "--dot-size", "2")
    expected = np.asarray(stipple.render(box_obj, "charcoal", gamma=2.7, dot_size=2,
                                         size=(160, 120)))
    assert np.array_equal(np.asarray(Image.open(out)), expected)


def test_transparent_png_and_tiff_with_dpi(capsys, tmp_path, box_obj):
    png, tif = tmp_path / "a.png", tmp_path / "a.tif"
    assert run_cli(capsys, "render", box_obj, "-o", png, "--size", "64x64", "--transparent")[0] == 0
    assert Image.open(png).mode == "LA"
    assert run_cli(capsys, "render", box_obj, "-o", tif, "--size", "64x64", "--dpi", "300",
                   "--dot-size", "0.2mm")[0] == 0
    assert Image.open(tif).info["dpi"][0] == pytest.approx(300)


def test_style_file_in_toml_and_json(capsys, tmp_path, box_obj):
    toml = tmp_path / "mine.toml"
    toml.write_text('tone = "three-tone"\nambient = 0.3\n')
    json_file = tmp_path / "mine.json"
    json_file.write_text('{"tone": "three-tone", "ambient": 0.3}')
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert run_cli(capsys, "render", box_obj, "-o", a, "--size", "64x64", "--style", toml)[0] == 0
    assert run_cli(capsys, "render", box_obj, "-o", b, "--size", "64x64", "--style",
                   json_file)[0] == 0
    pixels = np.asarray(Image.open(a))
    assert np.array_equal(pixels, np.asarray(Image.open(b)))
    assert 128 in np.unique(pixels)  # three-tone's grey


def test_styles_and_version_and_help(capsys):
    code, out, _ = run_cli(capsys, "styles")
    assert code == 0 and {"stipple", "charcoal", "pen-ink", "three-tone"} <= {
        line.split()[0] for line in out.splitlines()}
    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and "stipple" in out
    for command in ([], ["render"], ["demo"], ["bench"], ["styles"]):
        code, out, _ = run_cli(capsys, *command, "--help")
        assert code == 0 and "Usage:" in out


def write(path, content: bytes):
    path.write_bytes(content)
    return path


def bad_inputs(tmp_path, box_obj):
    """(name, arguments, expected exit code)."""
    out = tmp_path / "out.png"
    nan_obj = write(tmp_path / "nan.obj", b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    point_obj = write(tmp_path / "point.obj", b"v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n")
    empty_obj = write(tmp_path / "empty.obj", b"")
    corrupt_ply = write(tmp_path / "corrupt.ply", b"ply\nformat binary_little_endian 1.0\n"
                        b"element vertex 100\nproperty float x\nend_header\n\x00\x01")
    truncated_stl = write(tmp_path / "cut.stl", (b"\0" * 80) + (1000).to_bytes(4, "little")
                          + b"\0" * 120)
    garbage_glb = write(tmp_path / "bad.glb", b"glTF\x02\x00\x00\x00garbage")
    unknown = write(tmp_path / "mesh.xyz", b"1 2 3\n")
    bad_style = write(tmp_path / "bad.toml", b"tone = [unclosed\n")
    wrong_key = write(tmp_path / "wrong.toml", b"sparkle = 3\n")
    base = ["render", box_obj, "-o", out]
    return out, [
        ("missing file", ["render", tmp_path / "nope.obj", "-o", out], 3),
        ("unknown format", ["render", unknown, "-o", out], 3),
        ("corrupt file", ["render", corrupt_ply, "-o", out], 3),
        ("truncated file", ["render", truncated_stl, "-o", out], 3),
        ("garbage glb", ["render", garbage_glb, "-o", out], 3),
        ("empty mesh", ["render", empty_obj, "-o", out], 3),
        ("nan vertices", ["render", nan_obj, "-o", out], 3),
        ("degenerate mesh", ["render", point_obj, "-o", out], 3),
        ("zero size", base + ["--size", "0x100"], 2),
        ("huge size", base + ["--size", "100000x100"], 2),
        ("malformed size", base + ["--size", "big"], 2),
        ("unknown style", base + ["--style", "watercolour"], 2),
        ("malformed style file", base + ["--style", bad_style], 2),
        ("unknown style key", base + ["--style", wrong_key], 2),
        ("missing style file", base + ["--style", tmp_path / "none.toml"], 2),
        ("bad vector", base + ["--light", "1,2"], 2),
        ("bad number", base + ["--gamma", "lots"], 2),
        ("noise res out of range", base + ["--noise-res", "4"], 2),
        ("bad choice", base + ["--projection", "fisheye"], 2),
        ("unknown flag", base + ["--sparkle"], 2),
        ("mm without dpi", base + ["--dot-size", "0.2mm"], 2),
        ("missing output folder", ["render", box_obj, "-o", tmp_path / "no" / "such.png"], 5),
        ("unknown output format", ["render", box_obj, "-o", tmp_path / "out.gif"], 2),
    ]


def test_every_bad_input_is_one_line_and_leaves_no_file(capsys, tmp_path, box_obj):
    out, cases = bad_inputs(tmp_path, box_obj)
    for name, args, expected in cases:
        before = set(os.listdir(tmp_path))
        code, stdout, err = run_cli(capsys, *args)
        assert code == expected, f"{name}: exit {code}, stderr {err!r}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), f"{name}: {err!r}"
        assert "Traceback" not in err
        assert set(os.listdir(tmp_path)) == before, f"{name}: files changed"


def test_existing_output_is_untouched_by_a_failed_render(capsys, tmp_path, box_obj):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    code, _, err = run_cli(capsys, "render", tmp_path / "nope.obj", "-o", out)
    assert code == 3 and out.read_bytes() == b"precious"
    code, _, err = run_cli(capsys, "render", box_obj, "-o", out, "--size", "0x0")
    assert code == 2 and out.read_bytes() == b"precious"


def test_a_real_process_prints_no_traceback(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    result = subprocess.run([sys.executable, "-m", "stipple", "render", str(tmp_path / "x.obj"),
                             "-o", str(tmp_path / "x.png")], capture_output=True, text=True,
                            env=env, timeout=120)
    assert result.returncode == 3
    assert result.stderr.startswith("error: file not found") and "Traceback" not in result.stderr
    assert not (tmp_path / "x.png").exists()


def test_no_driver_is_a_clear_error(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"), STIPPLE_GL_BACKEND="nothing")
    import trimesh
    mesh = tmp_path / "box.obj"
    trimesh.creation.box().export(mesh)
    result = subprocess.run([sys.executable, "-m", "stipple", "render", str(mesh), "-o",
                             str(tmp_path / "x.png")], capture_output=True, text=True, env=env,
                            timeout=120)
    assert result.returncode == 4, result.stderr
    assert result.stderr.startswith("error: no OpenGL") and len(result.stderr.splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_demo_writes_every_style(capsys, tmp_path):
    code, out, _ = run_cli(capsys, "demo", "-o", tmp_path / "demo", "--size", "160x120")
    assert code == 0
    written = [line for line in out.splitlines() if line.endswith(".png")]
    from stipple.style import preset_names
    assert len(written) >= len(preset_names())
    for path in written:
        image = np.asarray(Image.open(path))
        assert image.shape[:2] == (120, 160) and (image < 128).any()


# -- small things users hit ------------------------------------------------------------------

def test_a_gamma_alone_selects_the_gamma_model_in_the_dataclass_itself(box_obj):
    import stipple
    from stipple.style import Style

    assert Style(gamma=2.7).lighting == "gamma" and Style(gamma=2.7).gamma == 2.7
    assert Style().lighting == "linear" and Style().gamma == 1.0
    assert Style(gamma=2.7, lighting="linear").lighting == "linear"  # an explicit model stays
    assert Style(lighting="gamma").gamma == 1.0
    assert Style().replace(gamma=2.0).lighting == "gamma"
    assert Style(lighting="gamma", gamma=2.0).replace(ambient=0.2).lighting == "gamma"
    # the dataclass, a keyword override and the flag draw the same picture, and not the linear one
    by_style = np.asarray(stipple.render(box_obj, Style(gamma=2.7), size=(96, 96)))
    by_keyword = np.asarray(stipple.render(box_obj, gamma=2.7, size=(96, 96)))
    linear = np.asarray(stipple.render(box_obj, Style(), size=(96, 96)))
    assert np.array_equal(by_style, by_keyword) and not np.array_equal(by_style, linear)


def _help_line(text: str, flag: str) -> str:
    """The help of one flag, its wrapped lines joined."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith(flag + " "))
    block = [lines[start]]
    for line in lines[start + 1:]:
        if line.strip().startswith("-") or not line.startswith("    "):
            break
        block.append(line)
    return " ".join(" ".join(block).split())


def test_help_under_a_preset_shows_that_presets_values(capsys):
    code, plain, _ = run_cli(capsys, "render", "--help")
    assert code == 0
    assert _help_line(plain, "--gamma").endswith("[default: 1]")
    assert _help_line(plain, "--lighting").endswith("[default: linear]")
    assert _help_line(plain, "--silhouettes").endswith("[default: off]")
    code, charcoal, _ = run_cli(capsys, "render", "--style", "charcoal", "--help")
    assert code == 0
    assert _help_line(charcoal, "--gamma").endswith("[default: 2]")
    assert _help_line(charcoal, "--lighting").endswith("[default: gamma]")
    assert _help_line(charcoal, "--aa").endswith("[default: analytic]")
    assert _help_line(charcoal, "--silhouettes").endswith("[default: on]")
    code, pen, _ = run_cli(capsys, "volume", "--style=pen-ink", "--help")
    assert code == 0 and _help_line(pen, "--gamma").endswith("[default: 2.7]")
    assert _help_line(pen, "--up").endswith("[default: z]")  # volumes stand z-up
    # a bad style is reported when the command runs; its --help still works
    code, unknown, _ = run_cli(capsys, "render", "--style", "watercolour", "--help")
    assert code == 0 and _help_line(unknown, "--gamma").endswith("[default: 1]")


def test_volume_help_is_grouped_with_examples(capsys):
    code, out, _ = run_cli(capsys, "volume", "--help")
    assert code == 0
    titles = [line.rstrip(":") for line in out.splitlines()
              if line and not line.startswith(" ") and line.endswith(":")]
    assert [t.split(":")[0] for t in titles] == ["Input", "Range", "Camera", "Look", "Output"]
    sections = out.split("\nRange")[0], out.split("\nRange")[1].split("\nCamera")[0]
    assert "--shape" in sections[0] and "--series" in sections[0]
    assert "--range" in sections[1] and "--mode" in sections[1] and "--gamma" not in sections[1]
    assert "Examples:" in out and "stipple volume ct.nii.gz -o ct.png --mode dvr" in out


def test_demo_help_names_the_skull(capsys):
    code, out, _ = run_cli(capsys, "demo", "--help")
    assert code == 0 and "skull" in out and "stent" in out and "bunny" in out


def test_a_folder_given_as_a_mesh_is_bad_input(capsys, tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    code, _, err = run_cli(capsys, "render", folder, "-o", tmp_path / "a.png")
    assert code == 3 and err.startswith("error: ") and "folder" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "a.png").exists()


def test_load_mesh_takes_any_path_like(box_obj):
    from stipple.io.mesh import load_mesh

    class Located:  # an os.PathLike that is not a pathlib.Path
        def __fspath__(self):
            return str(box_obj)

    assert load_mesh(Located()).triangle_count == load_mesh(str(box_obj)).triangle_count == 12


def test_the_image_never_hands_out_its_own_buffer_writable(box_obj):
    import stipple

    image = stipple.render(box_obj, size=(64, 48))
    before = np.array(image)  # copy=True: a writable copy
    view = np.asarray(image)
    assert not view.flags.writeable
    with pytest.raises(ValueError):
        view[0, 0] = 7
    mine = np.array(image)
    assert mine.flags.writeable and not np.shares_memory(mine, view)
    mine[:] = 7
    assert np.array_equal(np.asarray(image), before)  # the image is as drawn
    as_float = np.asarray(image, dtype=np.float32)
    assert as_float.dtype == np.float32 and np.array_equal(as_float, before)
    with pytest.raises(ValueError, match="copy"):
        image.__array__(np.float32, copy=False)
    assert np.shares_memory(image.__array__(copy=False), view)


def test_bench_case_is_a_choice(capsys):
    code, _, err = run_cli(capsys, "bench", "--case", "teapot")
    assert code == 2 and "teapot" in err and "bunny" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("case", ["bunny", "stent"])
def test_bench_reports_medians_and_ratios_that_agree(capsys, tmp_path, case):
    import json

    out = tmp_path / "bench.json"
    code, stdout, _ = run_cli(capsys, "bench", "--case", case, "--size", "64x48", "--repeat",
                              "3", "-o", out, "--quiet")
    assert code == 0
    report = json.loads(out.read_text())
    assert json.loads(stdout) == report
    assert report["size"] == "64x48" and report["repeat"] == 3 and report["cores"] >= 1
    assert report["renderer"] and report["cases_run"] == [case]
    (result,) = report["cases"]
    modes = result["modes"]
    if case == "bunny":
        assert result["mesh"] == "bunny" and result["triangles"] > 1000
        assert {"plain", "stipple", "silhouettes", "ssaa:2", "tangent:8", "analytic"} <= set(modes)
        base, reference = modes["plain"]["median_ms"], modes["stipple"]["median_ms"]
    else:
        assert set(modes) >= {"iso", "iso-plain", "dvr", "dvr-plain", "iso-no-skipping"}
    for name, entry in modes.items():
        assert entry["n"] == (3 if case == "bunny" else result["repeat"])
        assert 0 < entry["min_ms"] <= entry["median_ms"] <= entry["max_ms"]
        if case == "bunny":
            # ratios and added costs are those of the medians reported beside them
            assert entry["ratio_to_plain"] == pytest.approx(entry["median_ms"] / base,
                                                            abs=2e-3)
            if "added_cost" in entry:
                assert entry["added_cost"] == pytest.approx(
                    (entry["median_ms"] - reference) / base, abs=2e-3)
            for stage in entry["passes"].values():
                assert stage["median_ms"] > 0 and stage["megapixels"] > 0
        else:
            plain = modes[name.split("-")[0] + "-plain"]["median_ms"]
            assert entry["ratio_to_plain"] == pytest.approx(entry["median_ms"] / plain,
                                                            abs=2e-3)
    if case == "bunny":
        assert result["readback"]["median_ms"] > 0 and result["png_encode"]["median_ms"] > 0
        target = result["targets"]["silhouettes"]
        assert target["met"] == (target["added_cost"] <= target["target"])


@pytest.mark.parametrize("command", ["render", "volume"])
def test_the_same_command_in_two_fresh_processes_writes_identical_bytes(tmp_path, box_obj,
                                                                        command):
    if command == "render":
        args = ["render", str(box_obj), "--style", "charcoal", "--view", "25,15"]
    else:
        source = tmp_path / "ramp.npy"
        z, y, x = np.mgrid[:24, :24, :24]
        np.save(source, (np.hypot(np.hypot(x - 12, y - 12), z - 12) < 9).astype(np.float32))
        args = ["volume", str(source), "--mode", "dvr", "--range", "0.5:=0.3"]
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    outputs = []
    for run in range(2):
        out = tmp_path / f"{run}.png"
        result = subprocess.run([sys.executable, "-m", "stipple", *args, "-o", str(out),
                                 "--size", "160x120", "--seed", "7"], capture_output=True,
                                text=True, env=env, timeout=600)  # seed 7's set made once
        assert result.returncode == 0, result.stderr
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]
    assert (np.asarray(Image.open(tmp_path / "0.png")) < 128).any()
