"""train.calibrate's before and after: each task's trained network as it was trained, and the
same weights with its output offsets (bench/calibrate.py), on the same trials.

    PYTHONPATH=. python bench/calibration.py [--runs runs/bench runs/heldout] [--seed 0]
                                             [--tasks a,b] [--trials 200] [--out runs/calibration]
                                             [--page docs/results/calibration.md]

For every task with a network in RUNS/TASK/seedS/train, one side is the run's own eval stage
of the task's policy and the other is OUT/TASK/eval (OUT/seedS/TASK/eval for a seed other
than 0), made by `insertionctl eval` from OUT/.../network unless it is there: the run's network
calibrated, or, where the run's network is calibrated already (the default recipe's), the
same network without its offsets (`bench/calibrate.py --off`; network_plain and eval_plain). A Markdown table: held-out errors, the offset, success,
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


def is_calibrated(train: Path) -> bool:
    return "output_offset" in json.loads((train / "policy.json").read_text())


def variant(train: Path, folder: Path, off: bool) -> Path:
    """The run's network with its offsets made (off False) or removed (off True) in `folder`."""
    if not (folder / "policy.json").is_file():
        cmd = [sys.executable, str(ROOT / "bench" / "calibrate.py"), str(train), *(["--off"] if off else []),
               "--out", str(folder)]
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
        own = run / "eval" / policy
        if not (own / "summary.json").is_file():
            continue
        out = args.out / task if args.seed == 0 else args.out / seed / task  # seed 0: where its pages were made
        off = is_calibrated(run / "train")
        suffix = "_plain" if off else ""
        net = variant(run / "train", out / f"network{suffix}", off)
        other = evaluate(str(task_file(task)), policy, net, args.trials, out / f"eval{suffix}")
        (before, b_net), (after, a_net) = ((other, net), (own, run / "train")) if off else \
            ((own, run / "train"), (other, net))
        v0, v1 = held_out(b_net), held_out(a_net)
        err = [" / ".join(f"{v[key][a]:.2f}" for a, _ in AXES) for v, key in ((v0, "delta"), (v1, "delta"))]
        offset = " / ".join(f"{v1['delta_offset'][a]:+.2f}" for a, _ in AXES)
        lines.append("| " + " | ".join([task, *err, offset, *cells(before), *cells(after)]) + " |")
    write_table(lines, args.page, "Output calibration, before and after")


if __name__ == "__main__":
    main()
