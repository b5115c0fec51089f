"""Ray (the `stipple[ray]` extra, which `make test` installs): `--ray auto` on a local Ray
instance of two CPUs draws the same bytes as local runs, for a batch and for an animation,
and a worker killed part way has its tasks run again without a frame or a file lost or
doubled. The instance is started once for this module and always shut down."""

from __future__ import annotations

import json
import logging
import os
import signal
import tempfile
from pathlib import Path

import pytest

from test_batch import COMMON, VOLUME_FLAGS, check_the_six, inputs, report, run_cli, singles, six

ray = pytest.importorskip("ray")

__all__ = ["inputs", "singles"]  # fixtures shared with test_batch

FRAMES = ["--frames", "6", "--size", "160x120", "--silhouettes", "--light-follows", "object"]


@pytest.fixture(scope="module")
def local_ray():
    """A Ray instance of its own (never one another process left running), two CPUs, a small
    object store, shut down whatever happens."""
    temp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")  # short: Ray's socket paths are long
    ray.init(address="local", num_cpus=2, num_gpus=0, object_store_memory=200 * 1024 ** 2,
             include_dashboard=False, logging_level=logging.ERROR, log_to_driver=False,
             _temp_dir=temp)
    try:
        yield ray
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def sphere_frames(inputs, tmp_path_factory):
    """A 6-frame turntable drawn here, by one renderer."""
    from stipple.cli import main

    folder = tmp_path_factory.mktemp("local") / "frames"
    assert main(["animate", str(inputs["sphere"]), "-o", str(folder), *FRAMES, "-q"]) == 0
    return folder


def frame_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}


def test_a_batch_on_ray_writes_the_bytes_of_single_runs(capsys, tmp_path, local_ray, inputs,
                                                        singles):
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "batch", *six(inputs), "-o", out, *COMMON, *VOLUME_FLAGS,
                           "--ray", "auto")
    assert code == 3, err
    data = report(out)
    check_the_six(out, singles, data["items"])
    assert data["ray"]["address"] == "auto"
    drawn_by = {e["worker"] for e in data["items"] if e["status"] == "ok"}
    assert len(drawn_by) == 2 and str(os.getpid()) not in " ".join(drawn_by)  # two actors


def test_an_animation_on_ray_writes_the_frames_drawn_here(capsys, tmp_path, local_ray, inputs,
                                                         sphere_frames):
    folder = tmp_path / "frames"
    code, _, err = run_cli(capsys, "animate", inputs["sphere"], "-o", folder, *FRAMES,
                           "--ray", "auto")
    assert code == 0, err
    assert frame_bytes(folder) == frame_bytes(sphere_frames)
    assert len(frame_bytes(folder)) == 6
    assert (folder / "frames.json").read_bytes() == (sphere_frames / "frames.json").read_bytes()


class KillingProgress:
    """Stands in for the progress display (``stipple.progress.Progress``, which it is made
    a subclass of below): when the first result is in, kill the first actor's process
    (SIGKILL, as a node going down would); when the last is in, ask that actor for its
    process again, which Ray has restarted by then."""

    def __init__(self, actors: list, pids: list):
        super().__init__(False)
        self.actors, self.pids = actors, pids
        self.killed = self.restarted = None

    def task(self, description, total=None):
        progress = self

        class Task:
            def update(self, done, _total=None):
                if done == 1:
                    progress.killed = progress.pids[0]
                    os.kill(progress.killed, signal.SIGKILL)
                if done == total:
                    info = ray.get(progress.actors[0].ready.remote(), timeout=120)
                    progress.restarted = info["pid"]

            def describe(self, text):
                pass

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                pass

        return Task()


def killing_progress(actors, pids):
    from stipple.progress import Progress

    return type("Killing", (KillingProgress, Progress), {})(actors, pids)


@pytest.fixture
def watched_actors(monkeypatch):
    """The actors stipple.cluster starts, and their processes' ids."""
    import stipple.cluster

    actors, pids = [], []
    original = stipple.cluster.start_actors

    def start(*args, **kwargs):
        started = original(*args, **kwargs)
        actors.extend(started)
        pids.extend(info["pid"] for info in ray.get([a.ready.remote() for a in started]))
        return started

    monkeypatch.setattr(stipple.cluster, "start_actors", start)
    return actors, pids


def test_a_worker_killed_mid_animation_loses_and_doubles_no_frame(tmp_path, local_ray,
                                                                  watched_actors, inputs,
                                                                  sphere_frames):
    import stipple
    from stipple.cluster import RayOptions

    hook = killing_progress(*watched_actors)
    folder = tmp_path / "frames"
    animation = stipple.animate(inputs["sphere"], frames=6, size=(160, 120), silhouettes=True,
                                light_follows="object")
    timings = animation.save(folder, ray=RayOptions("auto"), progress=hook)
    assert hook.killed is not None and hook.restarted not in (None, hook.killed)
    assert timings.frames == 6
    assert frame_bytes(folder) == frame_bytes(sphere_frames)
    records = json.loads((folder / "frames.json").read_text())["frames"]
    assert [r["file"] for r in records] == [f"{i:04d}.png" for i in range(6)]


def test_a_worker_killed_mid_batch_loses_and_doubles_no_file(tmp_path, local_ray,
                                                            watched_actors, inputs, singles):
    from stipple.batch import batch
    from stipple.cluster import RayOptions

    hook = killing_progress(*watched_actors)
    out = tmp_path / "out"
    result = batch(six(inputs), out, size="160x120", view="25,10", seed="3", ranges=("600:",),
                   ray=RayOptions("auto"), progress=hook)
    assert hook.killed is not None and hook.restarted not in (None, hook.killed)
    assert result.exit_code == 3
    data = report(out)
    assert data["counts"] == {"ok": 4, "failed": 2, "skipped": 0, "pending": 0}
    check_the_six(out, singles, data["items"])


def test_an_address_where_nothing_listens_is_refused_at_once(capsys, tmp_path, inputs):
    import socket

    with socket.socket() as probe:  # a loopback port that was free a moment ago
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    code, stdout, err = run_cli(capsys, "batch", inputs["box"], "-o", tmp_path / "out",
                                "--ray", f"127.0.0.1:{port}")
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert err.startswith(f"error: --ray 127.0.0.1:{port}: nothing answers there")
    assert not (tmp_path / "out").exists()
