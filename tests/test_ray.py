"""Collection, evaluation and `run` on a real local Ray cluster equal the local runs: the
dataset byte for byte, the trials field for field, the stages' keys, even when a worker
process is killed in the middle of a collection."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from typer.testing import CliRunner  # noqa: E402

from insertionctl.backend import SimConfig  # noqa: E402
from insertionctl.cli import app  # noqa: E402
from insertionctl.collect.runner import CollectSettings, collect  # noqa: E402
from insertionctl.evaluate.runner import evaluate  # noqa: E402
from insertionctl.executor import Executor  # noqa: E402
from insertionctl.robot.camera_rig import CameraConfig  # noqa: E402
from insertionctl.spec import load_task, resolve_task  # noqa: E402

pytestmark = pytest.mark.ray
RAY = Executor("ray", 2)


@pytest.fixture(scope="module", autouse=True)
def cluster():
    """One local Ray instance with two worker CPUs for the module; the code under test joins it."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    yield
    ray.shutdown()


def _kill_a_busy_worker(wait: float = 10.0) -> int | None:
    """SIGKILL one Ray worker process that is running a job (its title is ray::Worker.run).
    Looks again for up to `wait` s: a worker that just finished is idle until the next job."""
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                title = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if title.startswith("ray::Worker.run"):
                os.kill(int(pid), signal.SIGKILL)
                return int(pid)
        time.sleep(0.02)
    return None


def test_collection_on_ray_is_the_local_dataset_even_after_a_worker_is_killed(tmp_path):
    """The Ray run resumes a smaller local collection's shards, loses a worker mid-iteration,
    and still ends with the bytes of one uninterrupted local run."""
    spec = load_task(resolve_task("square_peg"))
    cell = SimConfig(cameras=CameraConfig(size=32))
    local = collect(spec, tmp_path / "local", CollectSettings(7, 10, seed=3, workers=1, cell=cell))
    begun = collect(spec, tmp_path / "ray", CollectSettings(2, 10, seed=3, workers=1, cell=cell))
    seen, killed = [], []

    def progress(family, index, size, unstable):
        seen.append((family, index))
        if len(seen) == 2:
            killed.append(_kill_a_busy_worker())

    summary = collect(spec, tmp_path / "ray", CollectSettings(7, 10, seed=3, cell=cell, executor=RAY),
                      on_progress=progress)
    assert killed and killed[0] is not None, "no busy Ray worker was found to kill"
    assert sorted(seen) == sorted(set(seen)) and len(seen) == summary.ran == local.ran - begun.ran == 5  # each once
    assert (tmp_path / "ray" / "dataset.h5").read_bytes() == (tmp_path / "local" / "dataset.h5").read_bytes()


def test_multi_step_evaluation_on_ray_is_the_local_one(tmp_path):
    """Fresh-grasp trials of the key-and-lock sequence come back out of order and are written
    in order; the goal images are the local run's."""
    spec = load_task(resolve_task("lock_3step"))
    evaluate(spec, "oracle", 2, 1, tmp_path / "local")
    evaluate(spec, "oracle", 2, 1, tmp_path / "ray", executor=RAY)
    local, remote = (tmp_path / "local" / "trials.jsonl").read_text(), (tmp_path / "ray" / "trials.jsonl").read_text()
    assert [json.loads(x) for x in remote.splitlines()] == [json.loads(x) for x in local.splitlines()]
    assert remote == local
    for png in sorted((tmp_path / "local" / "goals").iterdir()):
        assert (tmp_path / "ray" / "goals" / png.name).read_bytes() == png.read_bytes()


RECIPE = """\
name: tiny_ray
train: {image_size: 32, batch_size: 8, steps: 4, eval_every: 2, threads: 1, device: cpu}
collect: {iterations: 2, unlabeled: 3, workers: 1, image_size: 32}
eval: {policies: [delta], trials: 2, record: 0}
"""


def test_run_on_ray_makes_the_local_run(tmp_path):
    """Two training seeds at once on the cluster (training as a Ray task): the same stage keys,
    datasets, policies and trials as the sequential local run; a second run reuses every stage."""
    recipe = tmp_path / "tiny.yaml"
    recipe.write_text(RECIPE)
    base = ["run", "--task", "square_peg", "--seeds", "0,1", "--recipe", str(recipe)]
    r = CliRunner().invoke(app, base + ["--out", str(tmp_path / "local")])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(app, base + ["--out", str(tmp_path / "ray"), "--executor", "ray"])
    assert r.exit_code == 0, r.output
    for seed in (0, 1):
        a, b = tmp_path / "local" / "square_peg" / f"seed{seed}", tmp_path / "ray" / "square_peg" / f"seed{seed}"
        for stage in ("collect", "train", "eval/delta"):
            assert json.loads((b / stage / "stage.json").read_text())["key"] == \
                json.loads((a / stage / "stage.json").read_text())["key"]
        for f in ("collect/dataset.h5", "train/policy.safetensors", "train/policy.json", "eval/delta/trials.jsonl"):
            assert (b / f).read_bytes() == (a / f).read_bytes(), f
    r = CliRunner().invoke(app, base + ["--out", str(tmp_path / "ray"), "--executor", "ray", "--dry-run"])
    assert r.exit_code == 0 and r.output.count("reuse") == 6, r.output
    # the train command on the cluster: seed 0 is the recipe's own, so it makes seed 0's network
    seed0 = tmp_path / "local" / "square_peg" / "seed0"
    r = CliRunner().invoke(app, ["train", "--task", "square_peg", "--dataset", str(seed0 / "collect"), "--recipe",
                                 str(recipe), "--out", str(tmp_path / "train"), "--executor", "ray"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "train" / "policy.safetensors").read_bytes() == (seed0 / "train" / "policy.safetensors").read_bytes()
