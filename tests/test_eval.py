"""Evaluation: the trial protocol, baselines, resume, reports, and the `run` pipeline."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from insertionctl.code_version import code_version
from insertionctl.evaluate.report import load_runs
from insertionctl.evaluate.runner import evaluate
from insertionctl.evaluate.trials import grip_of, read_trials, sample_start
from insertionctl.learn.recipe import load_recipe
from insertionctl.pipeline import plan
from insertionctl.robot import camera_rig as cameras
from insertionctl.sim.cell import SimCell
from insertionctl.spec.grip import sample_grip
from insertionctl.sim.exceptions import SimulationUnstable
from insertionctl.spec import load_task, resolve_task

CLI = [sys.executable, "-m", "insertionctl"]


@pytest.fixture(scope="module")
def spec():
    return load_task(resolve_task("square_peg"))


def test_start_targets_follow_the_localization_error(spec):
    ev = spec.evaluation
    with SimCell(spec, cameras=False) as cell:
        rng = np.random.default_rng(0)
        starts = [sample_start(cell, rng) for _ in range(400)]
    off = np.array([s[1] for s in starts])
    yaw = np.array([s[2] for s in starts])
    assert np.abs(off[:, :2]).max() <= ev.b_xy and np.abs(off[:, :2]).max() > 0.9 * ev.b_xy
    assert np.abs(yaw).max() <= ev.b_theta and np.abs(yaw).max() > 0.9 * ev.b_theta
    # uniform, not normal: a quarter of the draws in each quarter of the range
    counts = np.histogram(off[:, 0], bins=4, range=(-ev.b_xy, ev.b_xy))[0]
    assert np.all(np.abs(counts / len(off) - 0.25) < 0.07)
    # the pin tips always start above the board
    assert off[:, 2].min() > spec.socket.insertion_depth


def test_grip_of_inverts_the_grasp(spec):
    with SimCell(spec, cameras=False) as cell:
        for k in range(5):
            g = sample_grip(spec, np.random.default_rng(k))
            cell.reset(cell.approach_pose(0.03), g)
            back = grip_of(cell)
            assert np.allclose(back.offset, g.offset, atol=1e-5) and np.allclose(back.angle, g.angle, atol=1e-4)


def test_oracle_inserts_with_minimal_contact_straight_does_not(spec, tmp_path):
    oracle = evaluate(spec, "oracle", 4, 0, tmp_path / "oracle")
    assert oracle["successes"] == 4 and oracle["peak_force_max_n"] < 5.0
    straight = evaluate(spec, "straight", 4, 0, tmp_path / "straight")
    # +-5 mm / +-5 deg against a 0.5 mm clearance: straight down lands on the board
    assert straight["successes"] <= 1 and straight["peak_force_mean_n"] > 2.0
    rows = read_trials(tmp_path / "straight" / "trials.jsonl")
    assert len(rows) == 4 and all(r["time_s"] >= spec.evaluation.timeout - 0.1 for r in rows if not r["success"])
    # the final yaw error: the oracle's within what the walls allow; straight keeps its start's,
    # give or take the grasp's angle and the turn friction gives it on the board
    assert all(abs(r["yaw_error_deg"]) < 1.0 for r in read_trials(tmp_path / "oracle" / "trials.jsonl"))
    assert all(abs(r["yaw_error_deg"] - r["start_yaw_deg"]) < 2.0 for r in rows)
    assert max(abs(r["start_yaw_deg"]) for r in rows) > 1.5
    # the same seeds give both policies the same start targets: offsets and yaw
    a = read_trials(tmp_path / "oracle" / "trials.jsonl")
    assert len(a) == len(rows) == 4
    assert np.allclose([r["start_offset_mm"] for r in a], [r["start_offset_mm"] for r in rows], atol=1e-9)
    assert np.allclose([r["start_yaw_deg"] for r in a], [r["start_yaw_deg"] for r in rows], atol=1e-9)


def _keeps_twisting_in_the_hole(cell, spec):
    """A corrector exact above the hole that, once the pins are 2 mm in, keeps asking for
    1.5 deg more yaw, as the trained networks did while the peg entered (traced on square_peg)."""
    from insertionctl.correction import correction
    from insertionctl.policy.oracle import oracle_target

    z_in = cell.final_pose.position[2] + spec.socket.insertion_depth - 0.002
    twist = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, math.radians(-1.5)]
    return lambda obs: correction(oracle_target(cell), obs.pose) if obs.pose.position[2] > z_in else twist


@pytest.mark.parametrize("engaged_depth", [None, 0.002])
def test_inside_the_hole_the_residual_step_only_lowers(spec, engaged_depth):
    import dataclasses

    from insertionctl.evaluate.trials import run_trial
    from insertionctl.policy.base import ResidualPolicy

    ex = dataclasses.replace(spec.execution, engaged_depth=engaged_depth)
    s = dataclasses.replace(spec, execution=ex)
    with SimCell(s, cameras=False) as cell:
        policy = ResidualPolicy("twist", _keeps_twisting_in_the_hole(cell, s), ex.transition_radius / ex.lowering_rate,
                                needs_images=False)
        grip = sample_grip(s, np.random.default_rng(0))
        trials = [run_trial(cell, policy, i, 0, grip) for i in range(2)]
    if engaged_depth is None:
        # Algorithm 2 as written: the twist goes through the wrist's stiffness into the walls
        # and wedges the peg short of the bottom (or drives it into a wall)
        assert not any(t.success for t in trials)
        assert all(t.peak_force_n > 10.0 for t in trials)
    else:
        # past the engaged depth the step only lowers: the walls guide the peg in, lightly
        assert all(t.success for t in trials)
        assert all(t.peak_force_n < 5.0 for t in trials)


def test_carry_starts_each_trial_with_the_grip_the_last_one_left(spec, tmp_path):
    evaluate(spec, "oracle", 3, 5, tmp_path / "c", grasp="carry")
    evaluate(spec, "oracle", 3, 5, tmp_path / "f")
    carry, fresh = read_trials(tmp_path / "c" / "trials.jsonl"), read_trials(tmp_path / "f" / "trials.jsonl")
    for prev, row in zip(carry, carry[1:]):
        assert row["start_grip"] == prev["grip"]
    assert fresh[0]["start_grip"] == carry[0]["start_grip"]  # trial 0's draw is shared
    assert fresh[1]["start_grip"] != carry[1]["start_grip"]
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["grasp"] == "carry"
    # resuming a carry folder with fresh would mix two protocols in one table
    with pytest.raises(ValueError, match="grasp 'carry', not 'fresh'"):
        evaluate(spec, "oracle", 4, 5, tmp_path / "c")
    with pytest.raises(ValueError, match="--regrasp"):
        evaluate(spec, "oracle", 4, 5, tmp_path / "f2", regrasp=True)
    assert len(read_trials(tmp_path / "c" / "trials.jsonl")) == 3


def test_a_failing_trial_is_recorded_and_the_run_goes_on(spec, tmp_path, monkeypatch):
    original = SimCell.advance
    calls = {"n": 0}

    def flaky(self, duration):
        calls["n"] += 1
        if calls["n"] == 30:
            raise SimulationUnstable("injected")
        return original(self, duration)

    monkeypatch.setattr(SimCell, "advance", flaky)
    s = evaluate(spec, "oracle", 3, 0, tmp_path)
    rows = read_trials(tmp_path / "trials.jsonl")
    assert s["errors"] == 1 and len(rows) == 3
    bad = [r for r in rows if r["error"]]
    assert bad[0]["error"].startswith("SimulationUnstable") and not bad[0]["success"]


def test_report_merges_runs_and_rejects_other_folders(spec, tmp_path):
    for policy in ("oracle", "spiral"):
        evaluate(spec, policy, 2, 0, tmp_path / "runs" / policy)
    r = subprocess.run(CLI + ["report", str(tmp_path / "runs"), "--out", str(tmp_path / "rep")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    table = (tmp_path / "rep" / "report.md").read_text()
    assert "| square_peg | oracle |" in table and "| square_peg | spiral |" in table
    assert (tmp_path / "rep" / "report.png").stat().st_size > 2000
    assert len(load_runs([tmp_path / "runs"])) == 2
    (tmp_path / "empty").mkdir()
    bad = subprocess.run(CLI + ["report", str(tmp_path / "empty")], capture_output=True, text=True)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ the run pipeline
TINY = """\
name: tiny
train: {image_size: 32, batch_size: 16, steps: 12, eval_every: 12, threads: 0}
collect: {iterations: 6, unlabeled: 10, workers: 1, image_size: 32}
eval: {policies: [default, oracle], trials: 2, record: 1}
"""


def test_wilson_interval_matches_known_values():
    from insertionctl.evaluate.metrics import wilson_interval

    # 0/100: the upper bound is z^2 / (n + z^2); 50/100 and 195/200 from the closed form
    assert wilson_interval(0, 100)[0] == pytest.approx(0.0, abs=1e-12)
    assert wilson_interval(0, 100)[1] == pytest.approx(1.959964 ** 2 / (100 + 1.959964 ** 2), rel=1e-6)
    assert wilson_interval(50, 100) == pytest.approx((0.4038, 0.5962), abs=1e-4)
    assert wilson_interval(195, 200) == pytest.approx((0.9428, 0.9893), abs=1e-4)
    assert wilson_interval(100, 100)[1] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("lower", [0.0, 3.5e-18])
def test_report_plots_runs_that_never_or_always_succeed(tmp_path, lower):
    """At 0% the Wilson lower bound is 0, or a rounding above it; at 100% the upper
    is 1 likewise. The error bars must never come out negative (matplotlib refuses them, and
    `report` crashed on usb straight), and must keep their real length elsewhere."""
    from insertionctl.evaluate.report import plot_runs, success_error_bars, summarize_trials

    row = {"time_s": 1.0, "peak_force_n": 2.0, "mean_contact_force_n": 1.0, "contact_s": 0.5}
    never = {**summarize_trials([{**row, "success": False}] * 100), "task": "t", "policy": "never"}
    always = {**summarize_trials([{**row, "success": True}] * 100), "task": "t", "policy": "always"}
    half = {**summarize_trials([{**row, "success": i % 2 == 0} for i in range(100)]), "task": "t", "policy": "half"}
    never["success_ci95"][0] = lower
    always["success_ci95"][1] = 1.0 - lower
    assert success_error_bars(never)[0] == 0.0 and success_error_bars(never)[1] > 3.0
    assert success_error_bars(always)[1] == 0.0 and success_error_bars(always)[0] > 3.0
    assert success_error_bars(half) == pytest.approx((100 * (0.5 - 0.4038), 100 * (0.5962 - 0.5)), abs=0.01)
    path = plot_runs([never, always, half], tmp_path / "report.png")
    assert path.exists() and path.stat().st_size > 1000


def test_plan_reuses_up_to_date_stages_and_reruns_stale_ones(spec, tmp_path, monkeypatch):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    recipe = load_recipe(path)
    stages = plan(spec, recipe, tmp_path / "run")
    assert [s.name for s in stages] == ["collect", "train", "eval:delta", "eval:oracle"]
    assert all(s.status == "run" for s in stages)
    for s in stages:  # pretend every stage finished
        s.folder.mkdir(parents=True)
        (s.folder / "stage.json").write_text(json.dumps({"key": s.key}))
    assert all(s.status == "reuse" for s in plan(spec, recipe, tmp_path / "run"))
    path.write_text(TINY.replace("steps: 12", "steps: 13"))
    status = {s.name: s.status for s in plan(spec, load_recipe(path), tmp_path / "run")}
    assert status == {"collect": "reuse", "train": "stale", "eval:delta": "stale", "eval:oracle": "reuse"}
    path.write_text(TINY.replace("image_size: 32}", "image_size: 32, supersample: 2}"))
    antialiased = {s.name: s.status for s in plan(spec, load_recipe(path), tmp_path / "run")}
    assert antialiased == {"collect": "stale", "train": "stale", "eval:delta": "stale", "eval:oracle": "reuse"}
    forced = {s.name: s.status for s in plan(spec, recipe, tmp_path / "run", {"collect"})}
    assert forced["collect"] == "forced" and forced["train"] == "stale" and forced["eval:oracle"] == "reuse"
    # a dataset rendered by another camera rig is stale, and so is everything trained on it
    monkeypatch.setattr(cameras, "CameraConfig", partial(cameras.CameraConfig, distance=0.2))
    moved = {s.name: s.status for s in plan(spec, recipe, tmp_path / "run")}
    assert moved == {"collect": "stale", "train": "stale", "eval:delta": "stale", "eval:oracle": "reuse"}


def test_run_end_to_end_then_reuse(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    cmd = CLI + ["run", "tasks/square_peg.yaml", "--recipe", str(tmp_path / "tiny.yaml"), "--out", str(tmp_path / "run")]
    root = Path(__file__).resolve().parents[1]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=root)
    assert r.returncode == 0, r.stderr[-2000:]
    run = tmp_path / "run"
    for stage in ("collect", "train", "eval/delta", "eval/oracle"):
        done = json.loads((run / stage / "stage.json").read_text())
        assert done["key"] and (run / stage / "resolved_spec.json").exists() and (run / stage / "recipe.json").exists()
        assert done["code"] == code_version()  # which code made it, for records kept past the run
    assert (run / "collect" / "dataset.h5").exists() and (run / "train" / "checkpoint.pt").exists()
    delta = json.loads((run / "eval" / "delta" / "summary.json").read_text())
    assert delta["trials"] == 2 and delta["policy"] == "delta" and delta["errors"] == 0
    assert list((run / "eval" / "delta" / "episodes").glob("*.gif"))
    oracle = json.loads((run / "eval" / "oracle" / "summary.json").read_text())
    assert oracle["successes"] == 2
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=root)
    assert again.returncode == 0, again.stderr[-2000:]
    assert all(f"{name} reused" in again.stdout for name in ("collect", "train", "eval:delta", "eval:oracle"))
    forced = subprocess.run(cmd + ["--force", "eval:oracle", "--dry-run"], capture_output=True, text=True, cwd=root)
    status = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in forced.stdout.splitlines()
              if line.startswith("│")}
    assert status == {"collect": "reuse", "train": "reuse", "eval:delta": "reuse", "eval:oracle": "forced"}
    assert not math.isnan(delta["peak_force_mean_n"])


def test_a_folder_another_process_writes_is_refused_and_left_intact(spec, tmp_path):
    out = tmp_path / "eval"
    evaluate(spec, "oracle", 1, 0, out)
    before = (out / "trials.jsonl").read_bytes()
    # a real second process holds the folder, as a concurrent `insertionctl eval` would
    holder = subprocess.Popen([sys.executable, "-c", "import sys\nfrom insertionctl.files import folder_lock\n"
                               f"with folder_lock({str(out)!r}):\n    print('held', flush=True)\n    sys.stdin.read()"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        res = subprocess.run(CLI + ["eval", "--task", "square_peg", "--policy", "oracle", "--trials", "2", "--out", str(out)],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 75, res.stderr
        lines = [line for line in res.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and str(out) in lines[0] and f"pid {holder.pid}" in lines[0]
        assert (out / "trials.jsonl").read_bytes() == before
    finally:
        holder.kill()  # killed, not released: the kernel frees the lock
        holder.wait()
    resumed = evaluate(spec, "oracle", 2, 0, out)
    assert resumed["trials"] == 2 and (out / "trials.jsonl").read_bytes().startswith(before)
