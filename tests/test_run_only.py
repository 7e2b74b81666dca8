"""`run --only` (and `experiment --only`): the named stages and what they read, nothing else,
with the keys the whole plan gives them."""

import json
from pathlib import Path

from typer.testing import CliRunner

from insertionctl.cli import app
from insertionctl.learn.recipe import load_recipe, resolve_recipe
from insertionctl.pipeline import only_stages, plan
from insertionctl.spec import load_task, resolve_task

runner = CliRunner()

RECIPE = """\
name: only
train: {image_size: 32, batch_size: 16, steps: 12, eval_every: 12, threads: 0}
collect: {iterations: 6, unlabeled: 10, workers: 1, image_size: 32}
eval: {policies: [delta, oracle], trials: 1, record: 0}
"""


def test_a_baseline_alone_runs_without_collecting_or_training(tmp_path):
    recipe = tmp_path / "r.yaml"
    recipe.write_text(RECIPE)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", "--task", "square_peg", "--recipe", str(recipe), "--out", str(out),
                                 "--only", "eval:oracle"])
    assert result.exit_code == 0, result.output
    assert json.loads((out / "eval" / "oracle" / "summary.json").read_text())["trials"] == 1
    assert not (out / "collect").exists() and not (out / "train").exists() and not (out / "eval" / "delta").exists()
    # the same stage key as in the whole plan: the full run reuses it
    whole = runner.invoke(app, ["run", "--task", "square_peg", "--recipe", str(recipe), "--out", str(out), "--dry-run"])
    rows = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in whole.output.splitlines()
            if line.startswith("│")}
    assert rows == {"collect": "run", "train": "run", "eval:delta": "run", "eval:oracle": "reuse"}


def test_a_learned_evaluation_brings_the_stages_it_reads():
    spec = load_task(resolve_task("square_peg"))
    stages = plan(spec, load_recipe(resolve_recipe("default")), Path("/nonexistent/run"))
    assert [s.name for s in only_stages(stages, {"eval:delta"})] == ["collect", "train", "eval:delta"]
    assert [s.name for s in only_stages(stages, {"train"})] == ["collect", "train"]
    assert [s.name for s in only_stages(stages, {"eval"})] == [s.name for s in stages]
    keys = {s.name: s.key for s in stages}
    assert all(s.key == keys[s.name] for s in only_stages(stages, {"eval:delta"}))


def test_a_stage_no_plan_has_is_one_line_and_exit_2(tmp_path):
    result = runner.invoke(app, ["run", "--task", "square_peg", "--out", str(tmp_path / "r"), "--only", "eval:spiral",
                                 "--dry-run"])
    assert result.exit_code == 2
    assert "--only: no stage 'eval:spiral' in the plan (collect, eval:delta, train)" in result.output
    result = runner.invoke(app, ["run", "--task", "square_peg", "--out", str(tmp_path / "r"), "--only", "evaluate", "--dry-run"])
    assert result.exit_code == 2 and "--only: unknown stage 'evaluate'" in result.output
    result = runner.invoke(app, ["experiment", "robustness", "--arm", "plain", "--only", "eval:spiral", "--dry-run"])
    assert result.exit_code == 2 and "--only: no stage 'eval:spiral'" in result.output
    chosen = runner.invoke(app, ["experiment", "robustness", "--arm", "plain", "--only", "eval:delta", "--dry-run"])
    assert chosen.exit_code == 0
    names = [line.split("│")[1].strip() for line in chosen.output.splitlines() if line.startswith("│")]
    assert names == ["collect", "train", "eval:delta"]
