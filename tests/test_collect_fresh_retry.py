"""An iteration that blows up on a cell that has run other iterations is run again on a fresh
cell, so what a dataset holds does not depend on how its iterations were spread over workers;
one unstable on a fresh cell is still dropped. On the kinematic FakeCell (no simulator)."""

from __future__ import annotations

import numpy as np

import insertionctl.collect.runner as runner
from insertionctl.collect.runner import CollectSettings, collect
from insertionctl.collect.targets import LABELED, labeled_plan
from insertionctl.robot.exceptions import RobotError
from insertionctl.spec import load_task, resolve_task
from fake_cell import FakeCell

SPEC = load_task(resolve_task("square_peg"))


class HistoryCell(FakeCell):
    """Every reset after its third fails, as a simulation carrying contact state might."""

    opened = 0

    def __init__(self, spec, bad_start=None):
        super().__init__(spec)
        self.resets = 0
        self.bad_start = bad_start
        HistoryCell.opened += 1

    def reset(self, tcp, grip=None, lock_angle=0.0):
        self.resets += 1
        if self.resets > 3:
            raise RobotError("plug penetrates 15 mm at t=0.000 s")
        if self.bad_start is not None and np.allclose(tcp.position, self.bad_start):
            raise RobotError("unstable from this start on any cell")
        super().reset(tcp, grip, lock_angle)


def _collect(tmp_path, monkeypatch, name, make):
    monkeypatch.setattr(runner, "open_cell", lambda spec, config, cameras=True: make(spec))
    return collect(SPEC, tmp_path / name, CollectSettings(8, 0, seed=0, workers=1))


def test_a_blow_up_on_a_used_cell_is_run_again_on_a_fresh_one(tmp_path, monkeypatch):
    clean = _collect(tmp_path, monkeypatch, "clean", FakeCell)
    HistoryCell.opened = 0
    history = _collect(tmp_path, monkeypatch, "history", HistoryCell)
    assert clean.unstable == 0 and history.unstable == 0
    assert HistoryCell.opened > 1  # the retries did need fresh cells
    assert (tmp_path / "history" / "dataset.h5").read_bytes() == (tmp_path / "clean" / "dataset.h5").read_bytes()


def test_an_iteration_unstable_on_a_fresh_cell_is_still_dropped(tmp_path, monkeypatch):
    bad = labeled_plan(SPEC, FakeCell(SPEC).final_pose, 0, 5).start.position
    summary = _collect(tmp_path, monkeypatch, "bad", lambda spec: HistoryCell(spec, bad))
    assert summary.unstable == 1
    import json

    import h5py

    with h5py.File(tmp_path / "bad" / "dataset.h5") as f:
        unstable = json.loads(f.attrs["unstable_json"])
        assert [(u["family"], u["index"]) for u in unstable] == [(LABELED, 5)]
        assert unstable[0]["reason"] == "RobotError: unstable from this start on any cell"
        assert sorted(set(f["samples"]["iteration"][...].tolist())) == [0, 1, 2, 3, 4, 6, 7]
