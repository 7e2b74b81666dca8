"""Failure end states: each failed trial is put where its own end state says it ended."""

import math

from insertionctl.evaluate import failures
from insertionctl.files import write_json
from insertionctl.evaluate.trials import append_trial

DEPTH = 0.012  # m


def row(success=False, above_mm=12.0, lateral_mm=0.4, yaw_deg=-2.5, error="", **extra):
    return {"success": success, "insertion_error_mm": above_mm, "lateral_error_mm": lateral_mm,
            "yaw_error_deg": yaw_deg, "error": error, **extra}


def test_each_end_state_has_its_mode():
    assert failures.mode_of(row(above_mm=12.0), DEPTH) == "on the face"
    assert failures.mode_of(row(above_mm=11.4), DEPTH) == "on the face"  # in a 0.5 mm chamfer
    assert failures.mode_of(row(above_mm=10.5), DEPTH) == "part-way down"
    assert failures.mode_of(row(above_mm=3.0), DEPTH) == "part-way down"
    assert failures.mode_of(row(above_mm=13.5), DEPTH) == "on the face"  # tilted on it
    assert failures.mode_of(row(above_mm=14.5), DEPTH) == "above the face"
    assert failures.mode_of(row(above_mm=math.nan, error="LeftRegion: 6.1 mm from the start"), DEPTH) == "left region"
    assert failures.mode_of(row(above_mm=math.nan, error="RobotError: no IK solution"), DEPTH) == "sim error"
    assert failures.mode_of(row(above_mm=0.2, steps_done=1), DEPTH) == "a later step"
    assert failures.mode_of(row(above_mm=12.0, steps_done=0), DEPTH) == "on the face"


def test_counts_and_medians_are_of_the_failures_only():
    rows = [row(success=True, lateral_mm=0.0, yaw_deg=0.1)] * 5 + [
        row(lateral_mm=0.3, yaw_deg=-2.0), row(lateral_mm=0.5, yaw_deg=3.0), row(above_mm=6.0, lateral_mm=0.1, yaw_deg=0.5)]
    s = failures.summarize(rows, DEPTH)
    assert s["trials"] == 8 and s["failures"] == 3
    assert s["modes"]["on the face"] == 2 and s["modes"]["part-way down"] == 1 and sum(s["modes"].values()) == 3
    assert s["lateral_mm"] == 0.3 and s["yaw_deg"] == 2.0  # median of |yaw| 2, 3, 0.5


def test_a_run_folder_is_read_from_its_trials_and_spec(tmp_path):
    write_json(tmp_path / "resolved_spec.json", {"socket": {"holes": [{"depth": 0.008}, {"depth": DEPTH}]}})
    for r in [row(success=True), row(above_mm=12.2), row(above_mm=7.0)]:
        append_trial(tmp_path / "trials.jsonl", r)
    s = failures.run_failures(tmp_path)
    assert s["modes"]["on the face"] == 1 and s["modes"]["part-way down"] == 1  # against the deepest hole
    table = failures.table([("usb", "0", s), ("aux", "1", None)])
    assert "| usb | 0 | 2/3 | 0 | 1 | 1 | 0 | 0 | 0 | 0.40 | 2.5 | - |" in table  # no grasp in the spec
    assert "| aux | 1 | - |" in table
    assert failures.run_failures(tmp_path / "nothing") is None


def test_failures_are_split_by_the_side_the_fresh_grasp_was_turned_to(tmp_path):
    nominal = 0.1  # rad
    grip = lambda turn: {"start_grip": [0.0, 0.0, 0.02, 0.0, 0.0, nominal + turn]}  # noqa: E731
    rows = [row(success=True, **grip(-0.01)), row(success=True, **grip(-0.02)), row(**grip(-0.005)),
            row(**grip(0.01)), row(**grip(0.015)), row(success=True, **grip(0.02))]
    assert failures.grasp_yaw_split(rows, nominal) == ((1, 3), (2, 3))
    assert failures.grasp_yaw_split([row()], nominal) is None  # trials from before start_grip was kept
    write_json(tmp_path / "resolved_spec.json", {"socket": {"holes": [{"depth": DEPTH}]},
                                                 "grasp": {"angle": [0.0, 0.0, nominal]}})
    for r in rows:
        append_trial(tmp_path / "trials.jsonl", r)
    s = failures.run_failures(tmp_path)
    assert s["grasp_yaw"] == ((1, 3), (2, 3))
    assert failures.table([("usb_c", "0", s)]).rstrip().endswith("| 1/3 / 2/3 |")
