"""`run` over several tasks and training seeds: one folder per task and seed, every plan
checked before anything runs, and the same cache and resume as a single run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

from insertionctl.files import BadInput
from insertionctl.learn.recipe import load_recipe, resolve_recipe
from insertionctl.pipeline import plan, run_targets
from insertionctl.spec import load_task, resolve_task

CLI = [sys.executable, "-m", "insertionctl"]
ROOT = Path(__file__).resolve().parents[1]
TINY = """\
name: tiny_many
train: {image_size: 32, batch_size: 8, steps: 2, eval_every: 2, threads: 1}
collect: {iterations: 2, unlabeled: 2, workers: 1, image_size: 32}
eval: {policies: [oracle], trials: 1, record: 0}
"""


def test_targets_give_each_task_and_seed_its_folder_and_seed(tmp_path):
    specs = [load_task(resolve_task(n)) for n in ("usb", "ac_2pin")]
    recipe = load_recipe(resolve_recipe("default"))
    targets = run_targets(specs, recipe, tmp_path, [0, 1])
    assert [(t.spec.name, t.seed, t.folder) for t in targets] == [
        ("usb", 0, tmp_path / "usb" / "seed0"), ("usb", 1, tmp_path / "usb" / "seed1"),
        ("ac_2pin", 0, tmp_path / "ac_2pin" / "seed0"), ("ac_2pin", 1, tmp_path / "ac_2pin" / "seed1")]
    assert [t.recipe.train.seed for t in targets] == [0, 1, 0, 1]
    assert all(t.recipe.eval == recipe.eval for t in targets)  # every network meets the same trials
    plans = [{s.name: s for s in plan(t.spec, t.recipe, t.folder)} for t in targets]
    # a seed is another collection and another network; the oracle's trials do not depend on it
    assert plans[0]["collect"].settings["seed"] == 0 and plans[1]["collect"].settings["seed"] == 1
    assert plans[0]["collect"].key != plans[1]["collect"].key and plans[0]["train"].key != plans[1]["train"].key
    # one task without seeds keeps its usual folder; several tasks without seeds go under OUT/TASK
    assert run_targets(specs[:1], recipe, None)[0].folder == Path("runs") / "usb"
    assert [t.folder for t in run_targets(specs, recipe, None)] == [Path("runs") / "usb", Path("runs") / "ac_2pin"]
    with pytest.raises(BadInput, match="twice"):
        run_targets([specs[0], specs[0]], recipe, tmp_path)
    with pytest.raises(BadInput, match="repeats"):
        run_targets(specs, recipe, tmp_path, [1, 1])


@pytest.mark.parametrize("args, message", [
    (["--seeds", "0,x"], "--seeds: give non-negative whole numbers"),
    (["--seeds", "0,-1"], "--seeds: give non-negative whole numbers"),
    (["--task", "usb,usb"], "task 'usb' is given twice"),
])
def test_bad_run_arguments_are_one_line_and_write_nothing(tmp_path, args, message):
    r = subprocess.run(CLI + ["run", "--dry-run", *args] + ([] if "--task" in args else ["--task", "usb"]),
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [r.stderr.strip()] and message in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_two_tasks_at_a_seed_run_then_reuse(tmp_path):
    recipe = tmp_path / "r.yaml"
    recipe.write_text(TINY)
    out = tmp_path / "runs"
    cmd = CLI + ["run", "tasks/square_peg.yaml", "tasks/round_peg.yaml", "--seeds", "3", "--recipe", str(recipe),
                 "--out", str(out)]
    dry = subprocess.run(cmd + ["--dry-run"], capture_output=True, text=True, cwd=ROOT)
    assert dry.returncode == 0 and dry.stdout.count("plan: ") == 2 and not out.exists(), dry.stderr[-2000:]
    first = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert first.returncode == 0, first.stderr[-2000:]
    for task in ("square_peg", "round_peg"):
        folder = out / task / "seed3"
        with h5py.File(folder / "collect" / "dataset.h5", "r") as f:
            assert f.attrs["task"] == task and int(f.attrs["seed"]) == 3
        assert json.loads((folder / "train" / "stage.json").read_text())["settings"]["train"]["seed"] == 3
        assert json.loads((folder / "eval" / "oracle" / "summary.json").read_text())["successes"] == 1
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert again.returncode == 0, again.stderr[-2000:]
    for task in ("square_peg", "round_peg"):
        line = next(x for x in again.stdout.splitlines() if x.startswith(str(out / task / "seed3")))
        assert all(f"{stage} reused" in line for stage in ("collect", "train", "eval:oracle")), line


def test_a_baseline_finished_at_one_seed_is_copied_to_the_others_not_run_again(tmp_path):
    from rich.console import Console

    from insertionctl.pipeline import STARTED, RunContext, run_stage
    from insertionctl.progress import stage_progress

    spec = load_task(resolve_task("usb"))
    path = tmp_path / "r.yaml"
    path.write_text(TINY.replace("trials: 1", "trials: 2"))
    recipe = load_recipe(path)
    quiet = Console(file=open(tmp_path / "log.txt", "w"))
    root = tmp_path / "runs" / "usb"
    s0, s1 = ({s.name: s for s in plan(spec, recipe, root / f"seed{i}")} for i in (0, 1))
    # both planned before either ran, as `run --seeds 0,1` plans them
    assert s0["eval:oracle"].key == s1["eval:oracle"].key and s1["eval:oracle"].status == "run"

    def ctx(stages):
        return RunContext(spec, recipe, stages, lambda label, total: stage_progress(label, total, quiet), console=quiet)

    assert run_stage(s0["eval:oracle"], ctx(s0), quiet)["status"] == "ran"
    row = run_stage(s1["eval:oracle"], ctx(s1), quiet)  # seed 0's finished after seed 1 was planned
    assert row["status"] == "copied"
    made, copied = (root / f"seed{i}" / "eval" / "oracle" for i in (0, 1))
    assert (copied / "trials.jsonl").read_bytes() == (made / "trials.jsonl").read_bytes()
    record = json.loads((copied / "stage.json").read_text())
    assert record["copied_from"] == str(made) and record["key"] == s0["eval:oracle"].key
    assert not list(copied.parent.glob(".*copy"))  # no temporary folder left behind
    again = {s.name: s for s in plan(spec, recipe, root / "seed1")}
    assert again["eval:oracle"].status == "reuse"
    assert again["collect"].status == "run" and again["train"].status == "run"  # a network is never copied
    # forced, it runs; and a folder another run is still writing is not copied
    assert {s.name: s for s in plan(spec, recipe, root / "seed2", {"eval"})}["eval:oracle"].status == "forced"
    for folder in (made, copied):
        (folder / STARTED).write_text("{}")
    assert {s.name: s for s in plan(spec, recipe, root / "seed2")}["eval:oracle"].status == "run"
    # a run outside a seed folder has no other seeds to copy from
    (made / STARTED).unlink()
    assert {s.name: s for s in plan(spec, recipe, root)}["eval:oracle"].status == "run"
    # planned as a copy, but a run began in the source before the copy: it runs instead
    s3 = {s.name: s for s in plan(spec, recipe, root / "seed3")}
    assert s3["eval:oracle"].status == "copy"
    (made / STARTED).write_text("{}")
    assert run_stage(s3["eval:oracle"], ctx(s3), quiet)["status"] == "ran"
    assert "copied_from" not in json.loads((root / "seed3" / "eval" / "oracle" / "stage.json").read_text())
