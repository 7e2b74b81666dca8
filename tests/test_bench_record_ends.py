"""bench/record_ends.py: where recorded trials ended, the spiral left out, and the totals split
by whether the runaway stop checks the task's turn."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def write(root: Path, task: str, policy: str, rows: list[dict]) -> None:
    folder = root / task / "seed0" / "eval" / policy
    folder.mkdir(parents=True)
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


def row(lateral, yaw, peak=5.0):
    return {"lateral_error_mm": lateral, "yaw_error_deg": yaw, "peak_force_n": peak, "success": True}


def test_ends_are_split_by_free_turn_and_the_spiral_is_left_out(tmp_path):
    write(tmp_path, "usb", "delta", [row(0.3, 1.0), row(0.6, -2.5)])
    write(tmp_path, "usb", "spiral", [row(7.0, 40.0)])  # ends wherever its search did
    write(tmp_path, "dc12v", "delta", [row(0.2, 25.0), row(0.1, float("nan")), row(0.1, -30.0)])
    out = subprocess.run([sys.executable, "bench/record_ends.py", str(tmp_path), "--summary"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert "turn checked: 2 trials, ends at most 0.60 mm off the axis and 2.5 deg off in yaw" in out
    assert "free turn: 3 trials, 2 end past 20 deg, the largest 30.0 deg" in out
