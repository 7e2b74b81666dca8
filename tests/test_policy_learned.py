"""The learned residual policies in closed loop: a small network trained on real collected
data must insert where going straight down does not, from the same starts."""

from __future__ import annotations

import numpy as np
import pytest

from insertionctl.evaluate.runner import evaluate
from insertionctl.evaluate.trials import read_trials
from insertionctl.spec import load_task, resolve_task

TRIALS = 10
SEED = 3

XDIST_GROUP = "trained_square_peg"  # shares the session network with test_train (conftest)
pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("restore_torch_threads")]


@pytest.fixture(scope="module")
def runs(trained_square_peg, tmp_path_factory):
    """Delta, Relation and straight on the same trial seeds (so the same starts and grasps)."""
    spec = load_task(resolve_task("square_peg"))
    out = tmp_path_factory.mktemp("closed_loop")
    checkpoint = trained_square_peg.out / "checkpoint.pt"
    summaries = {p: evaluate(spec, p, TRIALS, SEED, out / p, checkpoint if p != "straight" else None)
                 for p in ("delta", "relation", "straight")}
    return summaries, {p: read_trials(out / p / "trials.jsonl") for p in summaries}


def test_the_policies_start_from_the_same_targets_and_grasps(runs):
    _, rows = runs
    ref = rows["straight"]
    for p in ("delta", "relation"):
        assert len(rows[p]) == TRIALS
        assert np.allclose([r["start_offset_mm"] for r in rows[p]], [r["start_offset_mm"] for r in ref])
        assert np.allclose([r["start_yaw_deg"] for r in rows[p]], [r["start_yaw_deg"] for r in ref])
        assert [r["start_grip"] for r in rows[p]] == [r["start_grip"] for r in ref]


@pytest.mark.parametrize("policy, at_least", [("delta", 6), ("relation", 4)])
def test_a_trained_network_inserts_where_straight_down_does_not(runs, trained_square_peg, policy, at_least):
    summaries, rows = runs
    straight = summaries["straight"]["successes"]
    got = summaries[policy]["successes"]
    note = (policy, got, straight, trained_square_peg.validation["delta"])
    print(f"{policy} {got}/{TRIALS}, straight {straight}/{TRIALS}, held-out Delta {note[3]}")  # shown by pytest -rP
    assert straight <= 1, note  # +-5 mm against 0.5 mm of clearance: straight down lands on the board
    assert got >= at_least and got >= straight + at_least - 1, note
    # a success is a real insertion, judged by the simulator, with a small final lateral error
    ok = [r for r in rows[policy] if r["success"]]
    assert all(r["insertion_error_mm"] < 1.0 and r["lateral_error_mm"] < 0.6 for r in ok), ok
    # and the successes corrected a start error well beyond the clearance
    assert max(np.hypot(*r["start_offset_mm"][:2]) for r in ok) > 2.0


# ------------------------------------------------------------------ the deployable policy
def _observations(dataset_path, n=4):
    import h5py

    from insertionctl.pose import Pose
    from insertionctl.robot.interface import Observation, Wrench

    with h5py.File(dataset_path) as f:
        s = f["samples"]
        rows = range(0, len(s["kind"]), max(1, len(s["kind"]) // n))
        return [Observation(s["left"][i], s["right"][i], Wrench(s["force"][i].astype(float), s["moment"][i].astype(float)),
                            Pose.from_xyz_quat(s["pose"][i][:3], s["pose"][i][3:]), 0.0) for i in rows][:n]


def test_the_deployable_policy_holds_inference_weights_only_and_predicts_what_the_checkpoint_does(
        trained_square_peg, square_peg_dataset):
    import json

    from safetensors import safe_open

    from insertionctl.policy.learned import LearnedModel

    out = trained_square_peg.out
    manifest = json.loads((out / "policy.json").read_text())
    assert manifest["step"] == trained_square_peg.steps and manifest["datasets"][0]["task"] == "square_peg"
    with safe_open(str(out / "policy.safetensors"), "pt") as f:
        names = list(f.keys())
    assert names and not [n for n in names if "key_backbone" in n or "key_projection" in n]
    assert "goal/square_peg/images" in names
    # no momentum encoder, no optimiser moments: well under half the training checkpoint
    assert (out / "policy.safetensors").stat().st_size < 0.5 * (out / "checkpoint.pt").stat().st_size
    deployed, trained = LearnedModel(out / "policy.json"), LearnedModel(out / "checkpoint.pt")
    assert LearnedModel(out).path.name == "policy.json"  # a training folder gives its policy
    goal = _observations(square_peg_dataset, 1)[0]
    for obs in _observations(square_peg_dataset):
        assert np.array_equal(deployed.delta(obs), trained.delta(obs))
        assert np.array_equal(deployed.relation(obs, deployed.features(goal)), trained.relation(obs, trained.features(goal)))


def test_damaged_policy_weights_are_one_line(trained_square_peg, tmp_path):
    import shutil

    from insertionctl.learn.checkpoint import CheckpointError
    from insertionctl.policy.learned import LearnedModel

    shutil.copy(trained_square_peg.out / "policy.json", tmp_path / "policy.json")
    (tmp_path / "policy.safetensors").write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{broken}")
    with pytest.raises(CheckpointError, match=r"policy.safetensors: not readable policy weights") as e:
        LearnedModel(tmp_path / "policy.json")
    assert "\n" not in str(e.value)
