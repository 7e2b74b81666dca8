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

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.contact_step import cells, evaluate, task_file  # noqa: E402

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
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, nargs="+", default=[Path("runs/bench"), Path("runs/heldout")])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", default=None, help="a,b: these tasks (default: every task with a network in RUNS)")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--out", type=Path, default=Path("runs/calibration"))
    ap.add_argument("--page", type=Path, default=None)
    args = ap.parse_args()
    seed = f"seed{args.seed}"
    runs = {p.parents[2].name: p.parents[3] for root in args.runs
            for p in sorted(root.glob(f"*/{seed}/train/policy.json"))}
    tasks = args.tasks.split(",") if args.tasks else sorted(runs)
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
    table = "\n".join(lines) + "\n"
    print(table)
    if args.page:
        command = "PYTHONPATH=. python bench/calibration.py " + shlex.join(sys.argv[1:])
        args.page.write_text(f"# Output calibration, before and after\n\nRegenerate this file: `{command}`\n\n{table}")


if __name__ == "__main__":
    main()
