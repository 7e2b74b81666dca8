"""train.calibrate's before and after: each task's trained network as it was trained, and the
same weights with its output offsets (bench/calibrate.py), on the same trials.

    PYTHONPATH=. python bench/calibration.py [--runs runs/bench runs/heldout] [--seed 0]
                                             [--tasks a,b] [--trials 200] [--out runs/calibration]
                                             [--page docs/results/calibration.md]

For every task with a network in RUNS/TASK/seedS/train, "before" is the run's own eval stage
of the task's policy, and "after" is OUT/TASK/eval, made by `insertionctl eval` from
OUT/TASK/network unless it is there. A Markdown table: held-out errors, the offset, success,
mean time and peak force, and how the failures ended (`evaluate.failures`).
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.contact_step import cells, evaluate, network_args, task_file, write_table  # noqa: E402

AXES = (("x", "mm"), ("y", "mm"), ("rz", "deg"))


def calibrated(train: Path, folder: Path) -> Path:
    if not (folder / "policy.json").is_file():
        cmd = [sys.executable, str(ROOT / "bench" / "calibrate.py"), str(train), "--out", str(folder)]
        print("$ " + shlex.join(cmd[1:]), flush=True)
        subprocess.run(cmd, cwd=ROOT, check=True)
    return folder


def held_out(train: Path) -> dict:
    return json.loads((train / "validation.json").read_text())


def main() -> None:
    args, runs, tasks = network_args(__doc__, [Path("runs/bench"), Path("runs/heldout")], Path("runs/calibration"))
    seed = f"seed{args.seed}"
    head = ["task", "held-out x / y (mm), yaw (deg): before", "after", "offset added",
            "before: success", "time (s)", "peak force (N)", "failures",
            "after: success", "time (s)", "peak force (N)", "failures"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in tasks:
        run = runs[task] / task / seed
        policy = json.loads((run / "collect" / "resolved_spec.json").read_text())["execution"]["policy"]
        before = run / "eval" / policy
        if not (before / "summary.json").is_file():
            continue
        net = calibrated(run / "train", args.out / task / "network")
        after = evaluate(str(task_file(task)), policy, net, args.trials, args.out / task / "eval")
        v0, v1 = held_out(run / "train"), held_out(net)
        err = [" / ".join(f"{v[key][a]:.2f}" for a, _ in AXES) for v, key in ((v0, "delta"), (v1, "delta"))]
        offset = " / ".join(f"{v1['delta_offset'][a]:+.2f}" for a, _ in AXES)
        lines.append("| " + " | ".join([task, *err, offset, *cells(before), *cells(after)]) + " |")
    write_table(lines, args.page, "Output calibration, before and after")


if __name__ == "__main__":
    main()
