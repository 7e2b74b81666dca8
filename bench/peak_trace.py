"""Where a trial's peak contact force comes from: each chosen trial re-run with the wrist's
samples logged at its own rate, and the moment of the peak described.

    PYTHONPATH=. python bench/peak_trace.py RUN/seed0 --trials 0-7 [--task FILE] [--policy delta] [--samples 12]

RUN/seedS is a run folder (train/ inside); trials are re-run from their own seed and grasp
(eval seed 0 unless --seed), as bench/trace.py does. Per trial it prints the peak wrist force
and, at that sample, the pin tips' height above the socket's top face, the plug's distance from
the hole's axis and its yaw error, and the TCP's vertical speed over the samples just before
it; a plug that lands beside the hole shows the peak at a height near 0 (the face or the
chamfer) with the TCP still moving down. --samples N also prints the N samples either side.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from insertionctl.backend import SimConfig, open_cell
from insertionctl.evaluate.runner import build_policy
from insertionctl.evaluate.trials import run_trial, trial_grip
from insertionctl.policy.learned import LearnedModel
from insertionctl.spec.loader import load_task
from insertionctl.spec.registry import resolve_task

SPEED_SAMPLES = 3  # the TCP's speed is taken over this many samples before the peak's


def trial_numbers(text: str) -> list[int]:
    out = []
    for part in filter(None, text.split(",")):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


class SampleLog:
    """Wraps the cell's F/T sampling: each sample's time, plug pose in the hole, wrench and TCP height."""

    def __init__(self, cell):
        self.cell, self.rows = cell, []
        self._sample = cell.sensor.sample
        cell.sensor.sample = self

    def __call__(self):
        self._sample()
        cell = self.cell
        rel = cell.plug_in_hole()
        force = cell.wrench().force
        self.rows.append((cell.time, float(rel.position[2]) - cell.spec.socket.insertion_depth,
                          float(rel.position[0]), float(rel.position[1]), cell.yaw_error(),
                          *force, float(cell.pose().position[2])))


def describe(rows: np.ndarray, samples: int) -> list[str]:
    force = np.linalg.norm(rows[:, 5:8], axis=1)
    i = int(force.argmax())
    j = max(0, i - 1 - SPEED_SAMPLES)
    speed = (rows[i - 1, 8] - rows[j, 8]) / (rows[i - 1, 0] - rows[j, 0]) if i > SPEED_SAMPLES else float("nan")
    lines = [f"  peak {force[i]:.1f} N at {rows[i, 0]:.3f} s: height {rows[i, 1] * 1e3:+.2f} mm, "
             f"{math.hypot(rows[i, 2], rows[i, 3]) * 1e3:.2f} mm off the axis, yaw {math.degrees(rows[i, 4]):+.2f} deg, "
             f"Fz {rows[i, 7]:+.1f} N, TCP {speed * 1e3:+.1f} mm/s before"]
    for k in range(max(0, i - samples), min(len(rows), i + samples + 1)) if samples else ():
        r = rows[k]
        lines.append(f"    {r[0]:.3f} s  h {r[1] * 1e3:+.3f} mm  F {r[5]:+6.2f} {r[6]:+6.2f} {r[7]:+6.2f} N  "
                     f"|F| {force[k]:5.2f}  TCP z {r[8] * 1e3:.3f} mm")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="run folder: train/ inside")
    ap.add_argument("--trials", required=True, help="trial numbers, e.g. 0-7 or 3,17")
    ap.add_argument("--task", help="task name or file (default: the run's task, by the folder's name)")
    ap.add_argument("--policy", default="delta", help="delta, relation, oracle or spiral")
    ap.add_argument("--seed", type=int, default=0, help="evaluation seed")
    ap.add_argument("--samples", type=int, default=0, help="also print this many samples either side of the peak")
    args = ap.parse_args()
    spec = load_task(resolve_task(args.task or args.run.parent.name))
    learned = args.policy in ("delta", "relation")
    model = LearnedModel(args.run / "train") if learned else None
    config = SimConfig(cameras=model.camera_config()) if learned else SimConfig()
    with open_cell(spec, config, cameras=learned) as cell:
        log = SampleLog(cell)
        for trial in trial_numbers(args.trials):
            log.rows.clear()
            policy = build_policy(args.policy, cell, model)
            result = run_trial(cell, policy, trial, args.seed, trial_grip(cell, args.seed, trial))
            print(f"trial {trial}: {'success' if result.success else 'failure'} in {result.time_s:.2f} s")
            print("\n".join(describe(np.array(log.rows), args.samples)))


if __name__ == "__main__":
    main()
