"""Every option of the stage commands is reachable from a recipe under `run`: train.init (train
--init) and eval.grasp / regrasp / insert_only (eval --grasp, --regrasp, --insert-only)."""

import json
import os
from pathlib import Path

import pytest
from rich.console import Console

from insertionctl.files import BadInput
from insertionctl.learn.recipe import RecipeError, load_recipe
from insertionctl.pipeline import execute, plan
from insertionctl.progress import stage_progress
from insertionctl.spec import load_task, resolve_task

BASE = """\
name: opts
train: {image_size: 32, batch_size: 16, steps: 12, eval_every: 12, threads: 0}
collect: {iterations: 6, unlabeled: 10, workers: 1, image_size: 32}
"""


def _recipe(tmp_path, extra="", eval_="eval: {policies: [oracle], trials: 1, record: 0}\n"):
    path = tmp_path / "r.yaml"
    path.write_text(BASE + extra + eval_)
    return load_recipe(path)


def test_the_options_default_to_what_the_commands_do_and_leave_the_keys_as_they_were(tmp_path):
    spec = load_task(resolve_task("lock_3step"))
    plain = _recipe(tmp_path)
    assert (plain.eval.grasp, plain.eval.regrasp, plain.eval.insert_only, plain.init) == (None, False, False, None)
    spelled = _recipe(tmp_path, eval_="eval: {policies: [oracle], trials: 1, record: 0, grasp: null, regrasp: false, "
                                      "insert_only: false}\n")
    keys = {s.name: s.key for s in plan(spec, plain, tmp_path / "a")}
    assert {s.name: s.key for s in plan(spec, spelled, tmp_path / "a")} == keys
    only = _recipe(tmp_path, eval_="eval: {policies: [oracle], trials: 1, record: 0, insert_only: true}\n")
    changed = {s.name: s.key for s in plan(spec, only, tmp_path / "a")}
    assert [n for n in keys if keys[n] != changed[n]] == ["eval:oracle"]


def test_regrasp_without_carry_is_one_line_naming_the_field(tmp_path):
    with pytest.raises(RecipeError) as e:
        _recipe(tmp_path, eval_="eval: {policies: [oracle], regrasp: true}\n")
    assert str(e.value) == f"{tmp_path / 'r.yaml'}:4: eval: regrasp needs grasp: carry (fresh draws a grasp every trial)"


def test_an_unreadable_init_is_refused_when_planning(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(BASE.replace("threads: 0}", f"threads: 0, init: {tmp_path / 'nothing' / 'checkpoint.pt'}}}"))
    recipe = load_recipe(path)
    assert recipe.init == str(tmp_path / "nothing" / "checkpoint.pt")
    with pytest.raises(BadInput, match=r"recipe opts: train.init: .*nothing/checkpoint.pt: no such checkpoint file"):
        plan(load_task(resolve_task("square_peg")), recipe, tmp_path / "run")


def test_run_passes_grasp_regrasp_and_insert_only_to_the_evaluation(tmp_path):
    spec = load_task(resolve_task("lock_3step"))
    recipe = _recipe(tmp_path, eval_="eval: {policies: [oracle], trials: 2, record: 0, grasp: carry, regrasp: true, "
                                     "insert_only: true}\n")
    stages = plan(spec, recipe, tmp_path / "run")
    for s in stages[:2]:  # collect and train are not what this checks: pretend they finished
        s.folder.mkdir(parents=True)
        (s.folder / "stage.json").write_text(json.dumps({"key": s.key}))
    stages = plan(spec, recipe, tmp_path / "run")
    assert [s.status for s in stages] == ["reuse", "reuse", "run"]

    quiet = Console(file=open(os.devnull, "w"))

    def progress(label, total):
        return stage_progress(label, total, quiet)

    execute(spec, recipe, stages, quiet, progress)
    meta = json.loads((Path(stages[2].folder) / "eval.json").read_text())
    assert (meta["grasp"], meta["regrasp_on_failure"], meta["sequence"]) == ("carry", True, ["insert"])
    rows = [json.loads(line) for line in (stages[2].folder / "trials.jsonl").read_text().splitlines()]
    assert len(rows) == 2 and "step_results" not in rows[0]  # the insert step alone, not the sequence
    assert rows[0]["success"]  # so regrasp left the grip alone
    assert rows[1]["start_grip"] == rows[0]["grip"]  # carry: the second trial holds what the first left


def test_train_init_changes_the_training_key_and_what_depends_on_it_only(tmp_path):
    import dataclasses

    import torch

    from insertionctl.learn.checkpoint import save_checkpoint

    def base(fingerprint):  # what planning reads of a pretrained checkpoint
        save_checkpoint(tmp_path / "base" / "checkpoint.pt", {
            "model": {"w": torch.zeros(2)}, "model_config": {}, "normalization": {"mean": [0.0] * 6, "std": [1.0] * 6},
            "recipe": {}, "step": 7, "datasets": [{"task": "usb"}], "fingerprint": fingerprint})

    spec = load_task(resolve_task("square_peg"))
    recipe = _recipe(tmp_path, eval_="eval: {policies: [oracle, delta]}\n")
    plain = {s.name: s.key for s in plan(spec, recipe, tmp_path / "run")}
    base("first")
    tuned = dataclasses.replace(recipe, init=str(tmp_path / "base"))
    first = {s.name: s.key for s in plan(spec, tuned, tmp_path / "run")}
    assert [n for n in plain if plain[n] != first[n]] == ["train", "eval:delta"]
    base("retrained")  # another base network is another start
    assert {s.name: s.key for s in plan(spec, tuned, tmp_path / "run")}["train"] != first["train"]


def test_turning_calibrate_on_over_a_finished_training_keeps_its_weights_and_reruns_what_reads_it(tmp_path):
    """train.calibrate changes the train key (the policy differs) but not the weights, so `run`
    recalibrates the finished network in place instead of training it again; the evaluations
    that read it run again, and the stage's time still counts the training."""
    import dataclasses

    import torch

    from insertionctl.learn.checkpoint import load_checkpoint

    spec = load_task(resolve_task("square_peg"))
    plain = _recipe(tmp_path, eval_="eval: {policies: [delta, oracle], trials: 1, record: 0}\n")
    cal = dataclasses.replace(plain, train=dataclasses.replace(plain.train, calibrate=True))
    quiet = Console(file=open(os.devnull, "w"))

    def run(recipe):
        stages = plan(spec, recipe, tmp_path / "run")
        execute(spec, recipe, stages, quiet, lambda label, total: stage_progress(label, total, quiet))
        return stages

    first = run(plain)
    train = first[1].folder
    trained, done = load_checkpoint(train), json.loads((train / "stage.json").read_text())
    assert "output_offset" not in trained
    assert [s.status for s in plan(spec, cal, tmp_path / "run")] == ["reuse", "recalibrate", "stale", "reuse"]
    second = run(cal)
    ck, now = load_checkpoint(train), json.loads((train / "stage.json").read_text())
    assert ck["step"] == trained["step"] and ck["history"] == trained["history"]
    assert [k for k in ck["model"] if not torch.equal(ck["model"][k], trained["model"][k])] == []
    assert len(ck["output_offset"]["delta"]) == 6
    assert now["key"] == second[1].key != done["key"] and now["seconds"] >= done["seconds"]
    assert json.loads((second[2].folder / "stage.json").read_text())["key"] == second[2].key
    assert [s.status for s in plan(spec, cal, tmp_path / "run")] == ["reuse"] * 4
    # and back: the plain network's key again, with no offsets
    assert [s.status for s in plan(spec, plain, tmp_path / "run")][:2] == ["reuse", "recalibrate"]
    back = run(plain)
    assert json.loads((train / "stage.json").read_text())["key"] == back[1].key == first[1].key
    assert "output_offset" not in load_checkpoint(train)


def _with_collect(tmp_path, more: str, extra: str = ""):
    """BASE with `more` added to its collect section."""
    path = tmp_path / "r.yaml"
    collect = "collect: {iterations: 6, unlabeled: 10, workers: 1, image_size: 32"
    path.write_text(extra + BASE.replace(collect, collect + (", " + more if more else "")) +
                    "eval: {policies: [oracle], trials: 1, record: 0}\n")
    return load_recipe(path)


def _regrasp_copy(tmp_path) -> Path:
    """tasks/usb_c.yaml saying collection.regrasp: true (it has no collection section)."""
    path = tmp_path / "usb_c.yaml"
    path.write_text(Path(resolve_task("usb_c")).read_text() + "\ncollection:\n  regrasp: true\n")
    return path


def test_collect_regrasp_in_a_recipe_is_the_task_file_that_says_it(tmp_path):
    """A recipe's collect.regrasp lands in the spec, so its stages are keyed (and its data made)
    as a task file with that collection.regrasp: an arm needs no copy of the task to vary it."""
    from insertionctl.pipeline import run_targets

    plain, copy = load_task(resolve_task("usb_c")), load_task(_regrasp_copy(tmp_path))
    assert (plain.collection.regrasp, copy.collection.regrasp) == (False, True)

    def keys(spec, collect):
        recipe = _with_collect(tmp_path, collect)
        (target,) = run_targets([spec], recipe, tmp_path / "run", [3])
        return target.spec.collection.regrasp, {s.name: s.key for s in plan(target.spec, target.recipe, target.folder)}

    assert keys(plain, "regrasp: true") == keys(copy, "") and keys(copy, "regrasp: false") == keys(plain, "")
    assert keys(plain, "regrasp: true")[1] != keys(plain, "")[1]
    # null (or left out) keeps each task's own
    assert keys(copy, "regrasp: null") == keys(copy, "")


def test_collect_regrasp_reaches_every_task_a_recipe_trains_on(tmp_path):
    from insertionctl.pipeline import run_targets, training_tasks

    recipe = _with_collect(tmp_path, "regrasp: true", extra="tasks: [usb_c, hdmi]\n")
    (target,) = run_targets([load_task(resolve_task("usb_c"))], recipe, tmp_path / "run", None)
    sources = training_tasks(target.spec, recipe)
    assert [(s.name, s.collection.regrasp) for s in sources] == [("usb_c", True), ("hdmi", True)]
    stages = {s.name: s for s in plan(target.spec, recipe, target.folder)}
    assert stages["collect:hdmi"].spec.collection.regrasp and stages["collect:usb_c"].spec.collection.regrasp


def test_collect_command_regrasp_option_overrides_the_spec(tmp_path):
    """`collect --regrasp` / `--one-grasp`, the stage command's side of collect.regrasp."""
    from typer.testing import CliRunner

    from insertionctl.cli import app
    from insertionctl.collect.dataset import open_dataset

    made = {}
    # each flag against a task file that says the other
    for flag, task in (("--regrasp", "usb_c"), ("--one-grasp", str(_regrasp_copy(tmp_path)))):
        out = tmp_path / flag.strip("-")
        r = CliRunner().invoke(app, ["collect", "--task", task, "--iterations", "1", "--unlabeled", "0",
                                     "--image-size", "16", "--workers", "1", "--out", str(out), flag])
        assert r.exit_code == 0, r.output
        made[flag] = open_dataset(out / "dataset.h5").json_attr("collection_json")["regrasp"]
    assert made == {"--regrasp": True, "--one-grasp": False}
