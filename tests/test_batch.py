"""stipple batch: one output per input, byte-identical to single `stipple render` / `stipple
volume` runs, bad items reported in batch.json and passed over, exit 0 / 3 / 2, --resume,
workers that change nothing, manifests with options of their own, folders searched."""

from __future__ import annotations

import json
import os
import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from conftest import run_cli, sphere_mesh
from stipple.cli import main

SIZE = ["--size", "160x120"]
# shared by every item of the batches below (volume flags reach only the volume)
COMMON = SIZE + ["--view", "25,10", "--seed", "3"]
VOLUME_FLAGS = ["--range", "600:"]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict[str, Path]:
    """Three meshes in three formats, a volume, a broken mesh and a missing one."""
    import trimesh

    folder = tmp_path_factory.mktemp("inputs")
    vertices, faces = sphere_mesh(3)
    trimesh.Trimesh(vertices, faces).export(folder / "sphere.ply")
    trimesh.creation.box(extents=(1.0, 0.6, 0.8)).export(folder / "box.obj")
    trimesh.creation.torus(1.0, 0.35).export(folder / "torus.stl")
    shutil.copy(resources.files("stipple").joinpath("data", "stent.nrrd"), folder / "stent.nrrd")
    (folder / "broken.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\n"
                                        b"property float x\nend_header\n1\n")
    return {"sphere": folder / "sphere.ply", "box": folder / "box.obj",
            "torus": folder / "torus.stl", "stent": folder / "stent.nrrd",
            "broken": folder / "broken.ply", "missing": folder / "missing.ply"}


@pytest.fixture(scope="module")
def singles(inputs, tmp_path_factory) -> dict[str, bytes]:
    """What single `stipple render` / `stipple volume` runs write, and the error lines they
    print for the broken and the missing file."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("singles")
    out = {}
    for name, path in inputs.items():
        command = "volume" if name == "stent" else "render"
        extra = VOLUME_FLAGS if name == "stent" else []
        target = folder / f"{name}.png"
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            code = main([command, str(path), "-o", str(target), *COMMON, *extra])
        if name in ("broken", "missing"):
            assert code == 3 and not target.exists()
            out[name] = stderr.getvalue().strip()
        else:
            assert code == 0, stderr.getvalue()
            out[name] = target.read_bytes()
    return out


def six(inputs) -> list[Path]:
    return [inputs[n] for n in ("sphere", "box", "torus", "stent", "broken", "missing")]


def report(folder: Path) -> dict:
    return json.loads((folder / "batch.json").read_text())


def check_the_six(folder: Path, singles, entries) -> None:
    by_name = {Path(e["input"]).stem: e for e in entries}
    for name in ("sphere", "box", "torus", "stent"):
        assert by_name[name]["status"] == "ok", by_name[name]
        assert (folder / f"{name}.png").read_bytes() == singles[name], name
    for name in ("broken", "missing"):
        entry = by_name[name]
        assert entry["status"] == "failed" and entry["exit_code"] == 3
        # the very line the single run prints
        assert f"error: {entry['error']}" == singles[name]
        assert not (folder / f"{name}.png").exists()
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        ["batch.json", "sphere.png", "box.png", "torus.png", "stent.png"])


def test_six_inputs_draw_four_files_identical_to_single_runs_and_report_two_failures(
        capsys, tmp_path, inputs, singles):
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "batch", *six(inputs), "-o", out, *COMMON,
                                *VOLUME_FLAGS)
    assert code == 3
    assert stdout.strip() == str(out / "batch.json")
    data = report(out)
    assert [e["input"] for e in data["items"]] == [str(p) for p in six(inputs)]
    assert data["counts"] == {"ok": 4, "failed": 2, "skipped": 0, "pending": 0}
    assert all(e["seconds"] >= 0 for e in data["items"])
    check_the_six(out, singles, data["items"])
    # each failure once on stderr, and the summary as the last line
    lines = err.strip().splitlines()
    assert lines[-1].startswith("error: 4 of 6 drawn, 2 failed")
    assert sum(singles["broken"] == line for line in lines) == 1
    assert sum(singles["missing"] == line for line in lines) == 1


def test_all_drawn_exits_0(capsys, tmp_path, inputs, singles):
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", inputs["sphere"], inputs["stent"], "-o", out,
                           *COMMON, *VOLUME_FLAGS)
    assert code == 0, err
    assert (out / "sphere.png").read_bytes() == singles["sphere"]
    assert report(out)["counts"]["ok"] == 2


def test_resume_draws_nothing_the_second_time(capsys, monkeypatch, tmp_path, inputs):
    import importlib

    out = tmp_path / "out"
    args = ["batch", *six(inputs), "-o", out, *COMMON, *VOLUME_FLAGS]
    assert run_cli(capsys, *args)[0] == 3
    written = {p.name: p.stat().st_mtime_ns for p in out.glob("*.png")}
    drawn = []
    for name in ("stipple.render", "stipple.volume.api"):  # where render and volume draw
        module = importlib.import_module(name)
        original = module.draw
        monkeypatch.setattr(module, "draw", lambda *a, _o=original, **k: (drawn.append(a),
                                                                          _o(*a, **k))[1])
    code, _, err = run_cli(capsys, *args, "--resume")
    assert code == 3  # the broken and the missing file are tried again, and fail again
    assert drawn == []
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.png")} == written
    statuses = {Path(e["input"]).stem: e["status"] for e in report(out)["items"]}
    assert statuses == {"sphere": "skipped", "box": "skipped", "torus": "skipped",
                        "stent": "skipped", "broken": "failed", "missing": "failed"}
    assert "4 up to date" in err
    # an input changed since its output was drawn is drawn again, and only it
    os.utime(inputs["box"], ns=(written["box.png"] + 10**9, written["box.png"] + 10**9))
    try:
        assert run_cli(capsys, *args, "--resume")[0] == 3
        assert len(drawn) == 1
        statuses = {Path(e["input"]).stem: e["status"] for e in report(out)["items"]}
        assert statuses["box"] == "ok" and statuses["sphere"] == "skipped"
    finally:
        os.utime(inputs["box"])


def test_two_workers_write_the_same_bytes_as_one(capsys, tmp_path, inputs, singles):
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", *six(inputs), "-o", out, *COMMON, *VOLUME_FLAGS,
                           "--workers", "2")
    assert code == 3, err
    data = report(out)
    check_the_six(out, singles, data["items"])
    assert len({e["worker"] for e in data["items"]}) == 2  # both drew


def test_tif_files_are_what_render_writes_with_the_same_dpi(capsys, tmp_path, inputs):
    single = tmp_path / "single.tif"
    assert run_cli(capsys, "render", inputs["box"], "-o", single, *SIZE, "--dpi", "300")[0] == 0
    out = tmp_path / "out"
    assert run_cli(capsys, "batch", inputs["box"], "-o", out, *SIZE, "--dpi", "300",
                   "--format", "tif")[0] == 0
    assert (out / "box.tif").read_bytes() == single.read_bytes()


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_vector_files_are_what_render_and_volume_write(capsys, tmp_path, inputs, fmt):
    """A mesh and a volume drawn as vectors: the same bytes as single runs, and dots in them."""
    out = tmp_path / "out"
    assert run_cli(capsys, "batch", inputs["sphere"], inputs["stent"], "-o", out, *COMMON,
                   *VOLUME_FLAGS, "--silhouettes", "--format", fmt)[0] == 0
    single = tmp_path / f"sphere.{fmt}"
    assert run_cli(capsys, "render", inputs["sphere"], "-o", single, *COMMON,
                   "--silhouettes")[0] == 0
    assert (out / f"sphere.{fmt}").read_bytes() == single.read_bytes()
    single = tmp_path / f"stent.{fmt}"
    assert run_cli(capsys, "volume", inputs["stent"], "-o", single, *COMMON, *VOLUME_FLAGS,
                   "--silhouettes")[0] == 0
    assert (out / f"stent.{fmt}").read_bytes() == single.read_bytes()
    if fmt == "svg":
        assert (out / "sphere.svg").read_text().count("<circle") > 100


def test_a_manifest_item_with_texel_dots_fails_alone_in_an_svg_batch(capsys, tmp_path, inputs):
    manifest = tmp_path / "items.toml"
    manifest.write_text(f'[[items]]\ninput = "{inputs["sphere"]}"\n\n'
                        f'[[items]]\ninput = "{inputs["box"]}"\ndots = "texel"\n')
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", manifest, "-o", out, *SIZE, "--format", "svg")
    assert code == 3 and "--dots texel cannot be written as SVG" in err
    assert (out / "sphere.svg").exists() and not (out / "box.svg").exists()
    statuses = [e["status"] for e in report(out)["items"]]
    assert statuses == ["ok", "failed"]


# -- manifests ---------------------------------------------------------------------------------

def test_a_toml_manifest_gives_items_their_own_options_and_names(capsys, tmp_path, inputs):
    manifest = tmp_path / "list" / "collection.toml"
    manifest.parent.mkdir()
    relative = os.path.relpath(inputs["sphere"], manifest.parent)
    manifest.write_text(f'''
[[items]]
input = "{relative}"
output = "figures/sphere-charcoal"
style = "charcoal"
view = [30, 10]

[[items]]
input = "{inputs['box']}"
gamma = 2.7
size = "200x100"

[[items]]
input = "{inputs['stent']}"
output = "stent.tif"
range = ["600:"]
mode = "dvr"
''')
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", manifest, "-o", out, *SIZE, "--seed", "5")
    assert code == 0, err
    expected = {
        "figures/sphere-charcoal.png": ["render", inputs["sphere"], "--style", "charcoal",
                                        "--view", "30,10", *SIZE, "--seed", "5"],
        "box.png": ["render", inputs["box"], "--gamma", "2.7", "--size", "200x100",
                    "--seed", "5"],
        "stent.tif": ["volume", inputs["stent"], "--range", "600:", "--mode", "dvr", *SIZE,
                      "--seed", "5"],
    }
    for name, command in expected.items():
        single = tmp_path / ("single" + Path(name).suffix)
        assert run_cli(capsys, *command[:2], "-o", single, *command[2:])[0] == 0
        assert (out / name).read_bytes() == single.read_bytes(), name
    assert [e["output"] for e in report(out)["items"]] == list(expected)


def test_a_csv_manifest_and_an_item_with_a_bad_value(capsys, tmp_path, inputs):
    manifest = tmp_path / "items.csv"
    manifest.write_text("input,output,silhouettes,gamma,view\n"
                        f"{inputs['sphere']},lined,true,,\n"
                        f"{inputs['torus']},,,abc,\n"
                        f'{inputs["box"]},turned,false,2,"40,20"\n')
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", manifest, "-o", out, *SIZE)
    assert code == 3
    entries = {e["output"]: e for e in report(out)["items"]}
    assert entries["torus.png"]["status"] == "failed"
    assert "--gamma must be a number" in entries["torus.png"]["error"]
    assert entries["torus.png"]["exit_code"] == 2
    for name, flags in (("lined", ["--silhouettes"]), ("turned", ["--gamma", "2", "--view",
                                                                  "40,20"])):
        source = inputs["sphere"] if name == "lined" else inputs["box"]
        single = tmp_path / f"{name}.png"
        assert run_cli(capsys, "render", source, "-o", single, *SIZE, *flags)[0] == 0
        assert (out / f"{name}.png").read_bytes() == single.read_bytes(), name


# -- folders -----------------------------------------------------------------------------------

def test_a_folder_is_searched_and_names_keep_their_place(capsys, tmp_path, inputs):
    from test_volume_io import write_dicom_series

    root = tmp_path / "scans"
    (root / "deep" / "er").mkdir(parents=True)
    shutil.copy(inputs["sphere"], root / "a.ply")
    shutil.copy(inputs["box"], root / "a.obj")               # the same name as a.ply
    shutil.copy(inputs["torus"], root / "deep" / "er" / "ring.stl")
    (root / "notes.txt").write_text("not a mesh")
    (root / ".hidden.ply").write_bytes(b"")
    (root / "scan.raw").write_bytes(b"\0" * 64)              # raw: only with --shape
    rng = np.random.default_rng(0)
    write_dicom_series(root / "ct", (rng.random((6, 16, 16)) * 1000).astype(np.int16))
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", root, "-o", out, *SIZE, "--range", "300:")
    assert code == 0, err
    entries = report(out)["items"]
    assert [(Path(e["input"]).relative_to(root).as_posix(), e["output"], e["kind"])
            for e in entries] == [("a.obj", "a.obj.png", "mesh"), ("a.ply", "a.ply.png", "mesh"),
                                  ("ct", "ct.png", "volume"),
                                  ("deep/er/ring.stl", "deep/er/ring.png", "mesh")]
    single = tmp_path / "ring.png"
    assert run_cli(capsys, "render", root / "deep" / "er" / "ring.stl", "-o", single,
                   *SIZE)[0] == 0
    assert (out / "deep" / "er" / "ring.png").read_bytes() == single.read_bytes()
    single = tmp_path / "ct.png"
    assert run_cli(capsys, "volume", root / "ct", "-o", single, *SIZE, "--range",
                   "300:")[0] == 0
    assert (out / "ct.png").read_bytes() == single.read_bytes()


# -- what stops a batch before it starts ---------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["--format", "svg", "--dots", "texel"], "--dots texel cannot be written as SVG"),
    (["--format", "jpg"], "--format must be one of png, tif, svg, pdf"),
    (["--gamma", "abc"], "--gamma must be a number"),
    (["--style", "nonesuch"], "unknown style"),
    (["--workers", "0"], "--workers must be between"),
    (["--gpus-per-worker", "1"], "--gpus-per-worker applies to --ray"),
    (["--range", "9:1"], "LO < HI"),
], ids=["svg-texel", "jpg", "gamma", "style", "workers", "gpus", "range"])
def test_bad_flags_stop_the_batch_before_it_starts(capsys, tmp_path, inputs, args, message):
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "batch", inputs["box"], "-o", out, *args)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert stdout == "" and not out.exists()


def test_nothing_to_draw_a_bad_manifest_or_an_unwritable_outdir_exit_2(capsys, tmp_path,
                                                                       inputs):
    empty = tmp_path / "empty"
    empty.mkdir()
    code, _, err = run_cli(capsys, "batch", empty, "-o", tmp_path / "out")
    assert code == 2 and "nothing to draw" in err and "holds no mesh or volume" in err
    manifest = tmp_path / "bad.toml"
    manifest.write_text('[[items]]\ninput = "a.ply"\ngama = 2\n')
    code, _, err = run_cli(capsys, "batch", manifest, "-o", tmp_path / "out")
    assert code == 2 and "unknown key 'gama'" in err and err.count("\n") == 1
    manifest.write_text('[[items]]\ninput = "a.ply"\noutput = "../escape"\n')
    code, _, err = run_cli(capsys, "batch", manifest, "-o", tmp_path / "out")
    assert code == 2 and "below the output folder" in err
    a_file = tmp_path / "file"
    a_file.write_text("")
    code, _, err = run_cli(capsys, "batch", inputs["box"], "-o", a_file)
    assert code == 2 and "it is a file" in err
    code, _, err = run_cli(capsys, "batch", inputs["box"], inputs["box"], "-o",
                           tmp_path / "out")
    assert code == 2 and "two items would write box.png" in err
    assert not (tmp_path / "out").exists()


def test_a_volume_option_in_a_manifest_row_for_a_mesh_fails_that_item(capsys, tmp_path, inputs):
    manifest = tmp_path / "items.toml"
    manifest.write_text(f'[[items]]\ninput = "{inputs["box"]}"\nmode = "dvr"\n'
                        f'[[items]]\ninput = "{inputs["sphere"]}"\n')
    out = tmp_path / "out"
    assert run_cli(capsys, "batch", manifest, "-o", out, *SIZE)[0] == 3
    entries = report(out)["items"]
    assert entries[0]["status"] == "failed" and "applies to volumes" in entries[0]["error"]
    assert entries[1]["status"] == "ok"


# -- Ray ---------------------------------------------------------------------------------------

def test_without_ray_installed_ray_says_how_to_install_it(capsys, monkeypatch, tmp_path,
                                                          inputs):
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    for command in (["batch", inputs["box"], "-o", tmp_path / "out"],
                    ["animate", inputs["box"], "-o", tmp_path / "turn.gif"]):
        code, stdout, err = run_cli(capsys, *command, "--ray", "auto")
        assert code == 2 and stdout == ""
        assert err == "error: --ray needs Ray, which is not installed: pip install " \
                      "'stipple[ray]'\n"
    assert not (tmp_path / "out").exists() and not (tmp_path / "turn.gif").exists()


# -- workers that die, Ctrl-C, the progress display ---------------------------------------------

def test_a_worker_that_dies_costs_only_its_own_item(tmp_path, inputs, singles):
    from helpers_batch import die_on_box
    from stipple.batch import SharedOptions, gather_items, make_job
    from stipple.batch.items import output_names
    from stipple.batch.workers import jobs_in_processes

    items = gather_items(six(inputs))
    shared = SharedOptions(overrides={"size": "160x120", "view": "25,10", "seed": "3",
                                      "ranges": ("600:",)})
    jobs = [make_job(i, item, name, shared)
            for i, (item, name) in enumerate(zip(items, output_names(items, ".png")))]
    results = {r.index: r for r in jobs_in_processes(jobs, 2, draw=die_on_box)}
    assert sorted(results) == list(range(6))  # every item once: none lost, none doubled
    by_name = {Path(jobs[i].input).stem: r for i, r in results.items()}
    assert by_name["box"].status == "failed" and "worker process drawing it died" in \
        by_name["box"].error
    for name in ("sphere", "torus", "stent"):
        assert by_name[name].status == "ok" and by_name[name].data == singles[name], name
    assert by_name["broken"].status == by_name["missing"].status == "failed"


def test_ctrl_c_stops_the_batch_with_whole_files_and_says_so_in_the_report(tmp_path, inputs):
    import signal
    import subprocess
    import sys
    import time

    from PIL import Image

    many = tmp_path / "many"
    many.mkdir()
    for i in range(40):
        shutil.copy(inputs["sphere"], many / f"sphere-{i:02d}.ply")
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "stipple", "batch", str(many), "-o",
                                str(out), "--size", "320x240", "--aa", "ssaa:2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(out.glob("*.png"))) < 2:
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130 and err.strip().splitlines()[-1] == "error: interrupted"
    data = report(out)
    assert data["interrupted"] is True
    drawn = sorted(p.name for p in out.glob("*.png"))
    assert 2 <= len(drawn) < 40
    # what the report calls drawn is there (a file finished after its last rewrite may be too)
    assert {e["output"] for e in data["items"] if e["status"] == "ok"} <= set(drawn)
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []  # no .part files
    for name in drawn:
        assert Image.open(out / name).size == (320, 240)


def test_a_terminal_shows_items_per_second_and_quiet_shows_nothing(monkeypatch, capsys,
                                                                   tmp_path, inputs):
    import stipple.progress as progress

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr(progress, "PROGRESS_AFTER_S", 0.0)
    args = ["batch", inputs["sphere"], inputs["box"], "-o", tmp_path / "out", *SIZE]
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "items" in err and "/s" in err
    code, _, err = run_cli(capsys, *args, "--quiet")
    assert code == 0 and err == ""


# -- the Ray scheduler, against a stand-in for Ray ----------------------------------------------

class FakeRay:
    """Just what ``stipple.cluster.stream`` calls: ``wait`` finishes a random pending task,
    ``get`` fails for actors that are dead for good."""

    class exceptions:
        class RayActorError(Exception):
            pass

        class RayTaskError(Exception):
            pass

    def __init__(self, dead: set, seed: int = 0):
        self.dead, self.rng, self.submitted = dead, np.random.default_rng(seed), []

    def submit(self, actor, task):
        self.submitted.append((actor, task))
        return (actor, task, len(self.submitted))

    def wait(self, refs, num_returns=1):
        chosen = refs[int(self.rng.integers(len(refs)))]
        return [chosen], [r for r in refs if r is not chosen]

    def get(self, ref):
        if ref[0] in self.dead:
            raise self.exceptions.RayActorError(f"actor {ref[0]} died")
        return f"task {ref[1]} by actor {ref[0]}"


@pytest.mark.parametrize("ordered", [True, False])
@pytest.mark.parametrize("dead", [set(), {0}, {0, 1, 2}], ids=["none", "one", "all"])
def test_the_ray_scheduler_loses_and_doubles_no_task(ordered, dead):
    from stipple.cluster import TASKS_PER_ACTOR, ActorLost, stream

    for seed in range(5):
        ray = FakeRay(dead, seed)
        got = list(stream(ray, [0, 1, 2], 17, ray.submit, ordered=ordered))
        indices = [index for index, _ in got]
        assert sorted(indices) == list(range(17))  # each task once
        if ordered:
            assert indices == list(range(17))
        for index, value in got:
            if dead == {0, 1, 2}:
                assert isinstance(value, ActorLost)
            else:
                assert value.startswith(f"task {index} by actor ") and \
                    int(value.rsplit(" ", 1)[1]) not in dead
        # a task goes out again only when its actor died: at most a few more than there are
        assert len(ray.submitted) <= 17 + 3 * TASKS_PER_ACTOR
