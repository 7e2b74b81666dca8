"""Multi-step execution (key and lock) and the transfer plan: similarity switching, per-step
ground truth, goal images, and which tasks a held-out recipe trains on."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from insertionctl.evaluate.multistep import STOP_SETTLE, capture_goals, ncc
from insertionctl.evaluate.runner import evaluate
from insertionctl.learn.recipe import RECIPES_DIR, load_recipe
from insertionctl.pipeline import plan, training_tasks
from insertionctl.sim.cell import SimCell
from insertionctl.spec import list_tasks, load_task, resolve_task


@pytest.fixture(scope="module")
def lock():
    return load_task(resolve_task("lock_3step"))


def test_ncc_ignores_brightness_and_contrast_but_not_content():
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 255, (32, 64))
    assert ncc(a, a) == pytest.approx(1.0)
    assert ncc(a, 0.5 * a + 40) == pytest.approx(1.0)
    assert abs(ncc(a, rng.uniform(0, 255, (32, 64)))) < 0.1
    assert ncc(a, np.full_like(a, 7.0)) == 0.0  # a blank view matches nothing


def test_goal_images_tell_the_turned_states_apart(lock):
    """The goals are demonstrated with the lock's true angle; each goal view must match itself
    far better than the other steps' (the cameras turn with the key: only the board differs)."""
    with SimCell(lock) as cell:
        goals = capture_goals(cell)
        reached = math.degrees(cell.lock_angle())
    assert len(goals) == 3
    assert abs(reached - 0.0) < 1.0  # the last goal turned the lock back to 0 deg
    grey = [np.concatenate([g.left, g.right], 1).mean(-1) for g in goals]
    cross = [[ncc(a, b) for b in grey] for a in grey]
    assert cross[0][1] < 0.8 and cross[1][2] < 0.8  # 90 deg apart: clearly different views
    # the TCP leads the lock by the key's play, so the turn-back goal is not the insert goal
    assert 0.8 < cross[0][2] < 0.99


def test_sequence_completes_with_oracle_insertion_and_similarity_switching(lock, tmp_path):
    s = evaluate(lock, "oracle", 2, 0, tmp_path / "run")
    assert s["successes"] == 2, s["steps"]
    steps = s["steps"]
    assert [st["kind"] for st in steps] == ["insert", "rotate", "rotate"]
    assert all(st["attempted"] == 2 and st["successes"] == 2 for st in steps)
    assert steps[1]["lock_error_max_deg"] < 5.0 and steps[2]["lock_error_max_deg"] < 5.0
    rows = [json.loads(line) for line in (tmp_path / "run" / "trials.jsonl").read_text().splitlines()]
    for r in rows:
        turns = r["step_results"][1:]
        # each turn ended on the similarity, at its threshold or past its peak, not by overshooting
        assert all(t["outcome"] in ("similar", "peak") for t in turns), turns
        assert abs(turns[0]["lock_deg"] - 90.0) < 5.0 and abs(turns[1]["lock_deg"]) < 5.0
    assert sorted(p.name for p in (tmp_path / "run" / "goals").iterdir()) == [f"goal_step{i}.png" for i in range(3)]
    assert "| 2 | rotate | 2/2 |" in (tmp_path / "run" / "table.md").read_text()


def test_a_turn_that_never_matches_its_goal_gives_up_and_fails_on_ground_truth(lock, tmp_path):
    """With an unreachable similarity the turn must stop at angle + overshoot (commanded), and
    the trial is judged by the lock's true angle, not by the switch: the TCP lags the command
    and the key has play, so 91 deg commanded leaves the lock well short of 90 - 5."""
    spec = dataclasses.replace(lock, execution=dataclasses.replace(lock.execution, similarity_threshold=1.0,
                                                                   turn_overshoot=math.radians(1)))
    s = evaluate(spec, "oracle", 1, 0, tmp_path / "run")
    assert s["successes"] == 0
    row = json.loads((tmp_path / "run" / "trials.jsonl").read_text().splitlines()[0])
    first_turn = row["step_results"][1]
    assert first_turn["outcome"] == "overshoot" and not first_turn["success"]
    assert 45.0 < first_turn["lock_deg"] < 85.0
    # it stopped at 91 deg commanded: 75 deg at 30 deg/s, the last 16 at a third of that, then
    # the hold before switching
    expected = math.radians(75) / spec.execution.turn_rate + 3 * math.radians(16) / spec.execution.turn_rate + STOP_SETTLE
    assert first_turn["time_s"] == pytest.approx(expected, abs=0.2)
    assert row["step_results"][2]["outcome"] == "not_run" and row["steps_done"] == 1


def _one_trial(spec, tmp_path, **execution) -> dict:
    tuned = dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, **execution))
    s = evaluate(tuned, "oracle", 1, 0, tmp_path / "run")
    row = json.loads((tmp_path / "run" / "trials.jsonl").read_text().splitlines()[0])
    return {"summary": s, "row": row, "turns": row["step_results"][1:]}


def test_goals_are_captured_at_each_steps_true_angle(lock, monkeypatch):
    """Goal 1 is the lock at 90 deg, goal 2 back at 0, by the lock's joint, not by the TCP."""
    import insertionctl.evaluate.multistep as multistep

    reached = []
    original = multistep.turn_lock_to

    def recording(cell, angle, hold, rate, timeout=8.0):
        reached.append((angle, original(cell, angle, hold, rate, timeout)))
        return reached[-1][1]

    monkeypatch.setattr(multistep, "turn_lock_to", recording)
    with SimCell(lock) as cell:
        capture_goals(cell)
    assert [math.degrees(a) for a, _ in reached] == pytest.approx([90.0, 0.0])
    for target, got in reached:
        assert abs(got - target) < math.radians(1.0), (math.degrees(target), math.degrees(got))


def test_a_switch_that_fires_early_fails_on_the_locks_true_angle(lock, tmp_path):
    """A threshold every view passes ends each turn at once, 'similar' by the images; the lock
    has barely moved, so the step fails: the trial is judged by the joint, not the switch."""
    t = _one_trial(lock, tmp_path, similarity_threshold=-1.0)
    first = t["turns"][0]
    assert first["outcome"] == "similar" and not first["success"]
    assert abs(first["lock_deg"]) < 10.0 and first["target_deg"] == pytest.approx(90.0)
    assert t["row"]["steps_done"] == 1 and not t["row"]["success"] and t["summary"]["successes"] == 0
    assert t["turns"][1]["outcome"] == "not_run"


def test_a_turn_that_passes_its_goal_stops_at_the_similarity_peak(lock, tmp_path):
    """With a threshold no view reaches and room to overshoot, the turn ends when the similarity,
    having risen, falls from its best: just past the goal, where the lock is within tolerance."""
    t = _one_trial(lock, tmp_path, similarity_threshold=1.0, turn_overshoot=math.radians(20))
    outcomes = [turn["outcome"] for turn in t["turns"]]
    assert outcomes == ["peak", "peak"], t["turns"]
    for turn, step in zip(t["turns"], lock.steps[1:]):
        assert turn["similarity"] < turn["similarity_best"] and turn["similarity_best"] >= 0.8
        assert abs(turn["lock_deg"] - turn["target_deg"]) <= math.degrees(step.tolerance)
        assert turn["success"]
    assert t["row"]["success"] and t["row"]["steps_done"] == 3


def test_insert_only_evaluates_one_step(lock, tmp_path):
    s = evaluate(lock, "oracle", 1, 0, tmp_path / "run", insert_only=True)
    assert s["successes"] == 1 and "steps" not in s and s["sequence"] == ["insert"]


def test_hold_out_trains_on_every_other_shipped_task(tmp_path):
    recipe = load_recipe(RECIPES_DIR / "transfer.yaml")
    held = load_task(resolve_task("half_circle"))
    names = [t.name for t in training_tasks(held, recipe)]
    assert "half_circle" not in names and sorted(names) == sorted(p.stem for p in list_tasks() if p.stem != "half_circle")
    stages = plan(held, recipe, tmp_path)
    collects = [s.name for s in stages if s.name.startswith("collect")]
    assert collects == [f"collect:{n}" for n in names]
    train = next(s for s in stages if s.name == "train")
    assert train.needs == collects
    # the held-out task gave no data: editing it re-runs its evaluations, never the training
    edited = dataclasses.replace(held, evaluation=dataclasses.replace(held.evaluation, b_xy=0.004))
    again = {s.name: s.key for s in plan(edited, recipe, tmp_path)}
    keys = {s.name: s.key for s in stages}
    assert again["train"] == keys["train"] and again["eval:relation"] != keys["eval:relation"]


def test_hold_out_with_nothing_left_to_train_on_is_refused(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text("name: r\ntasks: [half_circle]\nhold_out: true\n")
    with pytest.raises(ValueError, match="leaves no task"):
        plan(load_task(resolve_task("half_circle")), load_recipe(path), tmp_path)


def test_editing_how_a_task_executes_does_not_recollect_or_retrain(lock, tmp_path):
    recipe = load_recipe(RECIPES_DIR / "default.yaml")
    keys = {s.name: s.key for s in plan(lock, recipe, tmp_path)}
    tuned = dataclasses.replace(lock, execution=dataclasses.replace(lock.execution, similarity_threshold=0.9),
                                description="reworded")
    again = {s.name: s.key for s in plan(tuned, recipe, tmp_path)}
    assert again["collect"] == keys["collect"] and again["train"] == keys["train"]
    assert again["eval:relation"] != keys["eval:relation"]
    # the scene itself does count: a wider clearance is another dataset
    wider = dataclasses.replace(lock, plug=dataclasses.replace(lock.plug, clearance=lock.plug.clearance + 1e-4))
    assert {s.name: s.key for s in plan(wider, recipe, tmp_path)}["collect"] != keys["collect"]
