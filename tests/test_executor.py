"""The executor seam without a cluster: local worker processes for fresh-grasp trials, carry's
sequential path, and the options' bad input (Ray missing, an unknown executor, a cluster
that does not answer)."""

from __future__ import annotations

import importlib.util
import json

import pytest
from typer.testing import CliRunner

from insertionctl.cli import app
from insertionctl.evaluate.runner import evaluate
from insertionctl.executor import Executor
from insertionctl.spec import load_task, resolve_task

runner = CliRunner()


def _rows(folder):
    return [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]


def test_local_workers_give_the_trials_of_a_sequential_run(tmp_path):
    """Two worker processes run the trials out of order; the file is the sequential one, byte
    for byte, and the recorded trial's GIF is there under the same name."""
    spec = load_task(resolve_task("square_peg"))
    one = evaluate(spec, "oracle", 3, 4, tmp_path / "one", record=1)
    two = evaluate(spec, "oracle", 3, 4, tmp_path / "two", record=1, executor=Executor("local", 2))
    assert (tmp_path / "one" / "trials.jsonl").read_bytes() == (tmp_path / "two" / "trials.jsonl").read_bytes()
    assert [r["trial"] for r in _rows(tmp_path / "two")] == [0, 1, 2]
    assert sorted(p.name for p in (tmp_path / "two" / "episodes").iterdir()) == \
        sorted(p.name for p in (tmp_path / "one" / "episodes").iterdir())
    assert one["successes"] == two["successes"]


def test_parallel_trials_resume_an_interrupted_folder(tmp_path):
    """Trials already in the folder are kept; the workers run only the missing ones."""
    spec = load_task(resolve_task("square_peg"))
    evaluate(spec, "oracle", 3, 0, tmp_path / "ref")
    evaluate(spec, "oracle", 1, 0, tmp_path / "part")
    first = (tmp_path / "part" / "trials.jsonl").read_text()
    (tmp_path / "part" / "trials.jsonl").write_text(first + '{"trial": 1, "tor')  # killed mid-write
    evaluate(spec, "oracle", 3, 0, tmp_path / "part", executor=Executor("local", 2))
    assert (tmp_path / "part" / "trials.jsonl").read_bytes() == (tmp_path / "ref" / "trials.jsonl").read_bytes()


def test_carry_stays_sequential_and_says_so(tmp_path):
    r = runner.invoke(app, ["eval", "--task", "square_peg", "--policy", "oracle", "--trials", "1", "--grasp", "carry",
                            "--workers", "2", "--out", str(tmp_path / "e")])
    assert r.exit_code == 0, r.output
    assert "--grasp carry: each trial starts with the grip the last one left" in r.output
    assert len(_rows(tmp_path / "e")) == 1


@pytest.mark.parametrize("command", [["collect", "--task", "square_peg"],
                                     ["eval", "--task", "square_peg", "--policy", "spiral"],
                                     ["run", "--task", "square_peg"]])
def test_executor_ray_without_ray_is_one_line_exit_2(command, tmp_path, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a))
    r = runner.invoke(app, command + ["--executor", "ray", "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert r.output.strip().splitlines() == ["--executor ray: Ray is not installed; install it with pip install -e '.[ray]'"]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, line", [
    (["--executor", "dask"], "--executor: 'dask' is not local or ray"),
    (["--ray-address", "127.0.0.1:6379"], "--ray-address: only with --executor ray"),
])
def test_bad_executor_options(args, line, tmp_path):
    r = runner.invoke(app, ["collect", "--task", "square_peg", "--out", str(tmp_path / "o"), *args])
    assert r.exit_code == 2 and r.output.strip().splitlines() == [line]
    assert not (tmp_path / "o").exists()


def test_a_cluster_that_does_not_answer_exits_69_before_writing(tmp_path):
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = runner.invoke(app, ["collect", "--task", "square_peg", "--iterations", "1", "--executor", "ray",
                            "--ray-address", f"127.0.0.1:{port}", "--out", str(tmp_path / "o")])
    assert r.exit_code == 69, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"--ray-address 127.0.0.1:{port}: no Ray cluster answers there")
    assert not (tmp_path / "o").exists()


def test_run_takes_the_recipes_worker_counts_unless_the_command_gives_one():
    from insertionctl.executor import make_executor
    from insertionctl.pipeline import RunContext

    from insertionctl.cellfile import load_cell

    def ctx(ex, cell=None):
        return RunContext(spec=None, recipe=None, stages={}, progress=None, cell=cell, executor=ex)

    assert ctx(make_executor("local")).executor_for(2) == Executor("local", 2)
    assert ctx(make_executor("local", 3)).executor_for(2) == Executor("local", 3)
    # the recipe's count is for simulations: a real arm runs one worker unless the command asks for more
    ur5e = load_cell("ur5e_example")
    assert ctx(make_executor("local"), ur5e).executor_for(2) == Executor("local", 1)
    assert ctx(make_executor("local"), load_cell("sim")).executor_for(2) == Executor("local", 2)
    if importlib.util.find_spec("ray") is not None:  # on a cluster: one worker per CPU unless told
        assert ctx(make_executor("ray", None, "10.0.0.1:6379")).executor_for(2) == Executor("ray", None, "10.0.0.1:6379")
