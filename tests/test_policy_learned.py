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
