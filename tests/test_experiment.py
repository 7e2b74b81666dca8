"""`insertionctl experiment`: an experiment file expands into runs of recipes, bad edits are
refused at their line, and the small version runs end to end, caches and writes its page."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from insertionctl.cli import app
from insertionctl.evaluate.report import num
from insertionctl.experiment import ExperimentError, list_experiments, load_experiment, resolve_experiment
from insertionctl.learn.recipe import load_recipe, resolve_recipe
from insertionctl.spec import resolve_task
from tests.conftest import line_of

runner = CliRunner()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("path", list_experiments(), ids=lambda p: p.stem)
def test_every_shipped_experiment_loads_in_both_versions(path):
    for small in (False, True):
        exp = load_experiment(path, small)
        assert exp.arms and exp.name == path.stem
        assert len({(a.folder, a.base_task) for a in exp.arms}) == len(exp.arms)  # each its own run folder


def test_the_sample_efficiency_sweep_edits_the_default_recipe_and_nothing_else():
    base = load_recipe(resolve_recipe("default"))
    exp = load_experiment(resolve_experiment("sample_efficiency"))
    ac = [a for a in exp.arms if a.task == "ac_2pin"]
    assert [a.value for a in ac] == [1, 2, 3, 5, 10, 15, 20, 25, 30, 50, 100, 200]
    assert [a.recipe.collect.iterations for a in ac] == [1, 2, 3, 5, 10, 15, 20, 25, 30, 50, 100, 200]
    for a in ac:
        assert a.folder == Path("runs/experiments/sample_efficiency") / f"iterations-{a.value}"
        assert a.recipe.train == base.train  # the default network and schedule, so the arms compare the data alone
        assert a.recipe.collect.unlabeled == 0
        assert (a.recipe.eval.policies, a.recipe.eval.trials) == (("delta",), 50)
    small = load_experiment(resolve_experiment("sample_efficiency"), small=True)
    assert [(a.task, a.value) for a in small.arms] == [("ac_2pin", 10), ("ac_2pin", 20), ("usb", 10), ("usb", 20)]
    assert all(a.recipe.eval.trials == 5 and a.recipe.train.steps < base.train.steps for a in small.arms)
    assert small.arms[0].folder == Path("runs/experiments/sample_efficiency-small/iterations-10")


def test_named_arms_cross_the_sweep_and_may_run_their_own_task_file(tmp_path):
    exp = load_experiment(_write(tmp_path, """\
name: e
tasks: [square_peg, usb]
edits: {eval: {policies: [delta]}}
arms:
  - {label: plain}
  - {label: lit, task: "bench/tasks/lighting_data/{task}.yaml", edits: {train: {steps: 7}}}
sweep: {field: train.lr, values: [0.001, 0.01]}
"""))
    assert [(a.label, a.task) for a in exp.arms[:4]] == [
        ("plain_lr-0.001", "square_peg"), ("plain_lr-0.01", "square_peg"),
        ("lit_lr-0.001", "bench/tasks/lighting_data/square_peg.yaml"), ("lit_lr-0.01", "bench/tasks/lighting_data/square_peg.yaml")]
    assert [a.recipe.train.lr for a in exp.arms[:4]] == [0.001, 0.01, 0.001, 0.01]
    assert [a.recipe.train.steps for a in exp.arms[:4]] == [600, 600, 7, 7]
    assert {a.base_task for a in exp.arms[4:]} == {"usb"}


@pytest.mark.parametrize("snippet, needle, field, reason", [
    ("sweep: {field: collect.iteratons, values: [10, 20]}", "iteratons", "sweep.field", "collect.iteratons"),
    ("sweep: {field: collect.iterations, values: [10, 0]}", "iterations", "sweep.values[1]",
     "recipe collect.iterations"),
    ("arms:\n  - {label: a}\n  - {label: b, edits: {train: {steps: '600'}}}", "label: b", "arms[1].edits.train.steps",
     "recipe train.steps"),
    ("edits: {eval: {regrasp: true}}", "regrasp", "edits.eval.regrasp", "regrasp needs grasp: carry"),
    ("arms:\n  - {label: a}\n  - {label: a}", "arms:", "arms", "label 'a' is given twice"),
    ("sweep:\n  field: train.lr\n  values: [0.1, 0.1]", "values", "sweep.values", "repeats a value"),
    ("small: {values: [1]}", "small", "small.values", "needs a sweep"),
])
def test_a_bad_edit_is_one_line_at_the_line_that_made_it(tmp_path, snippet, needle, field, reason):
    text = f"name: e\ntasks: [square_peg]\n{snippet}\n"
    path = _write(tmp_path, text)
    with pytest.raises(ExperimentError) as e:
        load_experiment(path)
    lines = str(e.value).splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"{path}:{line_of(text, needle)}: {field}: ") and reason in lines[0], lines[0]
    result = runner.invoke(app, ["experiment", str(path), "--dry-run"])
    assert result.exit_code == 2 and reason in result.output


def test_the_cli_refuses_a_task_arm_or_value_the_experiment_does_not_have(tmp_path):
    result = runner.invoke(app, ["experiment", "sample_efficiency", "--task", "hdmi", "--dry-run"])
    assert result.exit_code == 2
    assert "--task: 'hdmi' is not a task of experiment sample_efficiency (ac_2pin, usb)" in result.output
    result = runner.invoke(app, ["experiment", "robustness", "--arm", "plain,dark", "--dry-run"])
    assert result.exit_code == 2
    assert ("--arm: 'dark' is not an arm of experiment robustness (plain, lighting_data, obstacles_data, "
            "obstacles_data_default_collect, obstacles_data_double, obstacles_data_erase, grasp_data, grasp_data_nominal, "
            "grasp_data_wide)") in result.output
    chosen = runner.invoke(app, ["experiment", "robustness", "--arm", "grasp_data", "--dry-run"])
    assert chosen.exit_code == 0 and chosen.output.count("plan: ") == 1 and "robustness:grasp_data" in chosen.output
    result = runner.invoke(app, ["experiment", "sample_efficiency", "--values", "20,35", "--dry-run"])
    assert result.exit_code == 2
    assert "--values: '35' is not a value of experiment sample_efficiency's collect.iterations (1, 2, 3, 5, 10, 15, " \
        "20, 25, 30, 50, 100, 200)" in result.output
    result = runner.invoke(app, ["experiment", "robustness", "--values", "20", "--dry-run"])
    assert result.exit_code == 2 and "--values: experiment robustness sweeps no field" in result.output
    chosen = runner.invoke(app, ["experiment", "contrastive", "--task", "usb", "--values", "20.0", "--dry-run"])
    assert chosen.exit_code == 0 and chosen.output.count("plan: ") == 2
    assert "without_iterations-20" in chosen.output and "with_iterations-20" in chosen.output
    assert "iterations-150" not in chosen.output


SMALL = ["experiment", "sample_efficiency", "--small", "--task", "ac_2pin", "--out", "runs/se", "--report", "rep"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """sample_efficiency's small version on ac_2pin, run once for the tests below, in its own
    folder: (that folder, the command's result)."""
    root = tmp_path_factory.mktemp("experiment")
    before = os.getcwd()
    os.chdir(root)
    try:
        return root, runner.invoke(app, SMALL)
    finally:
        os.chdir(before)


def test_the_small_version_runs_every_arm_caches_and_writes_its_page(small_run, monkeypatch):
    root, first = small_run
    monkeypatch.chdir(root)
    assert first.exit_code == 0, first.output
    page = (root / "rep" / "sample_efficiency.md").read_text()
    assert page.startswith("# Experiment: sample_efficiency (small version)\n")
    assert "insertionctl experiment sample_efficiency --small --task ac_2pin --out runs/se --report rep" in page
    rows = [line for line in page.splitlines() if line.startswith("| ac_2pin |")]
    assert [r.split(" | ")[1] for r in rows] == ["10", "20"]
    for r in rows:
        k, n = map(int, re.search(r"\| (\d+)/(\d+) \|", r).groups())
        assert n == 5 and 0 <= k <= 5
    assert (root / "rep" / "sample_efficiency.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for value in (10, 20):  # each arm is its own run of its own recipe
        seed0 = root / f"runs/se/iterations-{value}/ac_2pin/seed0"
        collected = json.loads((seed0 / "collect" / "stage.json").read_text())
        assert collected["settings"]["iterations"] == value
        validation = json.loads((seed0 / "train" / "validation.json").read_text())
        row = rows[[10, 20].index(value)]
        assert row.startswith(f"| ac_2pin | {value} | {collected['samples']} | 0 | delta |")
        assert f"| {validation['delta']['x']:.2f} / {validation['delta']['y']:.2f} / " in row
        summary = json.loads((seed0 / "eval" / "delta" / "summary.json").read_text())
        assert f"| {num(summary['time_mean_s'])} | {num(summary['time_median_s'])} | " \
            f"{num(summary['peak_force_mean_n'], '.1f')} |" in row
    second = runner.invoke(app, SMALL)
    assert second.exit_code == 0, second.output
    assert second.output.count("collect reused") == 2 and " ran " not in second.output
    assert (root / "rep" / "sample_efficiency.md").read_text() == page


def test_report_only_runs_nothing_and_names_what_is_missing(small_run, monkeypatch):
    root, _ = small_run
    monkeypatch.chdir(root)
    result = runner.invoke(app, ["experiment", "sample_efficiency", "--small", "--out", "runs/se", "--report", "partial",
                                 "--report-only"])
    assert result.exit_code == 0, result.output
    assert not (root / "runs/se/iterations-10/usb").exists()  # usb's arms were not run
    page = (root / "partial" / "sample_efficiency.md").read_text()
    assert sum(line.startswith("| ac_2pin |") for line in page.splitlines()) == 2
    assert "Not run yet: `runs/se/iterations-10/usb/seed0 delta`, `runs/se/iterations-20/usb/seed0 delta`." in page
    empty = runner.invoke(app, ["experiment", "sample_efficiency", "--small", "--task", "usb", "--out", "runs/se",
                                "--report", "none", "--report-only"])
    assert empty.exit_code == 2 and "no evaluation of its arms as they are now has been made yet" in empty.output
    assert not (root / "none").exists()


def test_report_only_leaves_out_an_evaluation_made_from_other_inputs(small_run, monkeypatch):
    """An evaluation whose stage key is not the one the arm's plan now gives (made before an
    edit of the recipe or task) is not that arm's result: --report-only names it as stale."""
    root, _ = small_run
    monkeypatch.chdir(root)
    shutil.copytree(root / "runs/se", root / "runs/edited")
    done = root / "runs/edited/iterations-20/ac_2pin/seed0/eval/delta/stage.json"
    record = json.loads(done.read_text())
    done.write_text(json.dumps({**record, "key": "0" * 16}))  # as if made from other inputs
    result = runner.invoke(app, ["experiment", "sample_efficiency", "--small", "--task", "ac_2pin", "--out", "runs/edited",
                                 "--report", "stale", "--report-only"])
    assert result.exit_code == 0, result.output
    page = (root / "stale" / "sample_efficiency.md").read_text()
    rows = [line for line in page.splitlines() if line.startswith("| ac_2pin |")]
    assert [r.split(" | ")[1] for r in rows] == ["10"]
    assert "Not run yet: `runs/edited/iterations-20/ac_2pin/seed0 delta (stale)`. Stale: made from other inputs" in page


def test_the_report_names_runs_that_no_arm_labels_any_more(small_run, monkeypatch):
    root, _ = small_run
    monkeypatch.chdir(root)
    shutil.copytree(root / "runs/se", root / "runs/renamed")
    (root / "runs/renamed/iterations-20").rename(root / "runs/renamed/iterations-12")  # as if 12 had been swept
    (root / "runs/renamed/notes").mkdir()  # a folder without runs is not an arm's
    result = runner.invoke(app, ["experiment", "sample_efficiency", "--small", "--task", "ac_2pin", "--out",
                                 "runs/renamed", "--report-only"])
    assert result.exit_code == 0, result.output
    assert "warning: runs/renamed/iterations-12: holds runs, but no arm of sample_efficiency.yaml is named " \
        "'iterations-12'" in " ".join(result.output.split())
    page = (root / "runs/renamed/sample_efficiency.md").read_text()
    assert "Not reported: `runs/renamed/iterations-12` hold runs of no arm of sample_efficiency.yaml" in page
    assert "notes" not in page
    rows = [line for line in page.splitlines() if line.startswith("| ac_2pin |")]
    assert [r.split(" | ")[1] for r in rows] == ["10"]


def test_conditions_evaluate_the_same_network_under_other_task_files(small_run, monkeypatch):
    root, _ = small_run
    monkeypatch.chdir(root)
    turned = root / "variants" / "ac_2pin.yaml"
    turned.parent.mkdir()
    turned.write_text(resolve_task("ac_2pin").read_text() + "\nevaluation:\n  grasp_yaw_deg: 30\n")
    # the small version's iterations-10 arm again, written out: its stages are found and reused
    exp = _write(root, """\
name: e
tasks: [ac_2pin]
edits:
  collect: {unlabeled: 0, image_size: 32, supersample: 1, regrasp: false}
  eval: {policies: [delta], trials: 5, record: 0}
  train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
sweep: {field: collect.iterations, values: [10]}
conditions:
  - {label: turned, task: "variants/{task}.yaml"}
""")
    result = runner.invoke(app, ["experiment", str(exp), "--out", "runs/se", "--report", "rep"])
    assert result.exit_code == 0, result.output
    done = next(line for line in result.output.splitlines() if line.startswith("collect "))
    assert done.startswith("collect reused") and "train reused" in done and "eval:delta reused" in done
    assert "eval:delta@turned ran" in done
    seed0 = root / "runs/se/iterations-10/ac_2pin/seed0"
    under = json.loads((seed0 / "eval" / "delta@turned" / "summary.json").read_text())
    own = json.loads((seed0 / "eval" / "delta" / "summary.json").read_text())
    assert under["checkpoint"] == own["checkpoint"] and under["conditions"] == ["grasp_yaw"] and "conditions" not in own
    turns = [json.loads(line)["start_grip"][5] for line in (seed0 / "eval/delta@turned/trials.jsonl").read_text().splitlines()]
    plain = [json.loads(line)["start_grip"][5] for line in (seed0 / "eval/delta/trials.jsonl").read_text().splitlines()]
    assert max(abs(a - b) for a, b in zip(turns, plain)) > 0.05  # held up to 30 deg round: another evaluation
    page = (root / "rep" / "e.md").read_text()
    assert "| evaluated under |" in page and "| turned |" in page and "| its own task |" in page


def test_a_condition_must_be_one_the_experiment_has(tmp_path):
    text = "name: e\ntasks: [square_peg]\nconditions:\n  - {label: lit, task: x}\narms:\n  - {label: a, conditions: [dark]}\n"
    with pytest.raises(ExperimentError, match=r"exp.yaml:6: arms\[0\].conditions\[0\]: no condition 'dark' \(conditions: lit\)"):
        load_experiment(_write(tmp_path, text))


def test_the_robustness_study_evaluates_the_plain_network_under_every_condition():
    exp = load_experiment(resolve_experiment("robustness"))
    by = {a.arm: a for a in exp.arms}
    assert [c for c, _ in by["plain"].conditions] == ["lighting", "obstacles", "grasp_yaw", "board_motion"]
    assert all(Path(t).is_file() for a in exp.arms for _, t in a.conditions if "/" in t)
    assert by["grasp_data"].task == "bench/tasks/grasp_yaw_data/square_peg.yaml"
    assert [c for c, _ in by["grasp_data"].conditions] == ["nominal"]


def test_an_arms_task_file_is_named_by_the_tasks_name_where_the_task_is_given_as_a_file(tmp_path):
    exp = load_experiment(_write(tmp_path, """\
name: e
tasks: [usb_c, bench/heldout/usb_b.yaml]
arms:
  - {label: plain}
  - {label: lit, task: "bench/tasks/lighting_data/{task}.yaml"}
"""))
    by = {(a.arm, a.base_task): a for a in exp.arms}
    assert by[("lit", "bench/heldout/usb_b.yaml")].task == "bench/tasks/lighting_data/usb_b.yaml"
    assert by[("lit", "usb_c")].task == "bench/tasks/lighting_data/usb_c.yaml"
    assert by[("plain", "bench/heldout/usb_b.yaml")].task == "bench/heldout/usb_b.yaml"


def test_the_supersample_study_arms_spell_out_both_collection_settings():
    """Its arms keep their runs whatever the recipes' defaults become."""
    exp = load_experiment(Path(__file__).resolve().parents[1] / "bench" / "studies" / "supersample.yaml")
    got = {(a.arm, a.recipe.collect.supersample, a.recipe.collect.regrasp) for a in exp.arms}
    assert got == {("plain", 1, False), ("supersampled", 2, False), ("supersampled_regrasp", 2, True)}
    assert all(Path(a.task).is_file() for a in exp.arms if a.task.endswith(".yaml"))


@pytest.mark.parametrize("path", [*list_experiments(), Path(__file__).resolve().parents[1] / "bench" / "studies" /
                                  "zoom.yaml"], ids=lambda p: p.stem)
def test_experiments_measured_before_the_default_collection_changed_keep_their_stage_keys(path, tmp_path):
    """Their pages were made with one grasp and point-sampled views; each pins that collection, so
    its stages are keyed as under the recipe it named then (decisions/0027)."""
    import dataclasses

    from insertionctl.pipeline import plan, run_targets
    from insertionctl.spec import load_task

    def keys(spec, recipe):
        (t,) = run_targets([spec], recipe, tmp_path, [0])
        return {s.name: s.key for s in plan(t.spec, t.recipe, t.folder)}

    exp = load_experiment(path)
    for arm in exp.arms:
        if arm.recipe.collect.supersample > 1:  # an arm added later that asks for today's collection by name
            assert arm.recipe.collect.regrasp is True, arm.label
            continue
        then = dataclasses.replace(arm.recipe, collect=dataclasses.replace(arm.recipe.collect, supersample=1,
                                                                           regrasp=None))
        spec = load_task(resolve_task(arm.task) if not arm.task.endswith(".yaml") else arm.task)
        assert not spec.collection.regrasp
        assert keys(spec, arm.recipe) == keys(spec, then), arm.label


def test_the_grasp_yaw_study_turns_the_grasp_on_tasks_without_a_quarter_turn_symmetry():
    """Its rows compare with the robustness study's square_peg rows: the same edits, conditions
    and data files, on other tasks."""
    from insertionctl.spec import load_task

    study = load_experiment(Path(__file__).resolve().parents[1] / "bench" / "studies" / "grasp_yaw_tasks.yaml")
    robustness = load_experiment(resolve_experiment("robustness"))
    plain = {a.base_task: a for a in study.arms if a.arm == "plain"}
    data = {a.base_task: a for a in study.arms if a.arm == "grasp_data_nominal"}
    assert set(plain) == set(data) == {"ac_2pin", "usb"}
    square = {a.arm: a for a in robustness.arms}
    for task in ("ac_2pin", "usb"):
        assert plain[task].recipe.collect == square["plain"].recipe.collect
        assert plain[task].recipe.eval == square["plain"].recipe.eval
        turned = load_task(dict(plain[task].conditions)["grasp_yaw"])
        trained = load_task(data[task].task)
        assert turned.evaluation.grasp_yaw == trained.evaluation.grasp_yaw == pytest.approx(np.radians(45))
        assert trained.collection.grasp_yaws == load_task(square["grasp_data_nominal"].task).collection.grasp_yaws
