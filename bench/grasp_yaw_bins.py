"""Where in grasp yaw a policy inserts: the trials of evaluations run with a turned grasp
(`evaluation.grasp_yaw_deg`), binned by how far the grasp was turned from the nominal one.

    PYTHONPATH=. python bench/grasp_yaw_bins.py EVAL_FOLDER... [--task square_peg]
                                                [--edges=-45,-30,-20,-10,0,10,20,30,45]
                                                [--out docs/results/robustness/grasp_yaw_bins.md]

Each EVAL_FOLDER holds a `trials.jsonl` (a run's `eval/POLICY[@CONDITION]`). Prints (and with
--out writes as Markdown, headed by this command) one row per folder: successes / trials in
each bin of the signed extra yaw (deg), and the median end yaw error of the failures. The sign
matters: a network that reads the plug on one side of the nominal grasp may not on the other.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from insertionctl.evaluate.trials import read_trials  # noqa: E402
from insertionctl.files import write_atomic  # noqa: E402
from insertionctl.spec import load_task, resolve_task  # noqa: E402
from insertionctl.spec.grip import nominal_grip  # noqa: E402


def trials_of(folder: Path) -> list[dict]:
    rows = read_trials(folder / "trials.jsonl")
    if not rows:
        raise SystemExit(f"{folder / 'trials.jsonl'}: no trials there")
    return rows


def binned(trials: list[dict], nominal_yaw: float, edges: list[float]) -> list[tuple[int, int]]:
    """(successes, trials) per [edges[k], edges[k+1]) of the extra grasp yaw (deg); the last bin
    includes its upper edge."""
    counts = [[0, 0] for _ in edges[:-1]]
    for t in trials:
        extra = math.degrees(t["start_grip"][5] - nominal_yaw)
        k = int(np.searchsorted(edges, extra, side="right")) - 1
        if extra == edges[-1]:
            k = len(edges) - 2
        if 0 <= k < len(counts):
            counts[k][0] += bool(t["success"])
            counts[k][1] += 1
    return [tuple(c) for c in counts]


def _label(folder: Path) -> str:
    parts = folder.resolve().parts
    # .../ARM/TASK/seedS/eval/POLICY: the arm and the evaluation say which row it is
    return f"{parts[-5]} {parts[-1]}" if len(parts) >= 5 and parts[-2] == "eval" else str(folder)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--task", default="square_peg", help="the task whose nominal grasp the yaws are measured from")
    ap.add_argument("--edges", default="-45,-30,-20,-10,0,10,20,30,45", help="bin edges (deg), increasing")
    ap.add_argument("--out", type=Path, help="also write the table as Markdown here")
    args = ap.parse_args(argv)
    edges = [float(x) for x in args.edges.split(",")]
    if len(edges) < 2 or any(b <= a for a, b in zip(edges, edges[1:])):
        raise SystemExit(f"--edges: must be at least two increasing numbers (got {args.edges})")
    nominal = nominal_grip(load_task(resolve_task(args.task))).angle[2]
    heads = [f"{a:g} to {b:g}" for a, b in zip(edges, edges[1:])]
    rows = []
    for folder in args.folders:
        trials = trials_of(folder)
        # a trial stopped by a simulator error has no end pose (NaN)
        failed = [abs(t["yaw_error_deg"]) for t in trials if not t["success"] and t.get("yaw_error_deg") is not None
                  and math.isfinite(t["yaw_error_deg"])]
        cells = [f"{s}/{n}" if n else "-" for s, n in binned(trials, nominal, edges)]
        total = f"{sum(bool(t['success']) for t in trials)}/{len(trials)}"
        rows.append([_label(folder), *cells, total, f"{np.median(failed):.1f}" if failed else "-"])
    columns = ["evaluation", *heads, "all", "failures' median end yaw error (deg)"]
    table = Table(title=f"successes by extra grasp yaw (deg), {args.task}")
    for c in columns:
        table.add_column(c)
    for r in rows:
        table.add_row(*r)
    Console(width=200).print(table)
    if args.out:
        command = "PYTHONPATH=. python bench/grasp_yaw_bins.py " + " ".join(sys.argv[1:] if argv is None else argv)
        md = [f"```\n{command}\n```\n", "Successes / trials by the extra grasp yaw (deg) a trial drew, measured from "
              f"{args.task}'s nominal grasp.\n", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
        md += ["| " + " | ".join(r) + " |" for r in rows]
        write_atomic(args.out, ("\n".join(md) + "\n").encode())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
