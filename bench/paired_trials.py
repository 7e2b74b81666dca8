"""Evaluations of the same trials, side by side, trial for trial.

    PYTHONPATH=. python bench/paired_trials.py LABEL=EVAL_FOLDER LABEL=EVAL_FOLDER [...] [--out FILE.md]

Every evaluation at one eval seed starts its trial i from the same pose and grasp, so two of
them on one task differ only in what they ran. Each row after the first is read against the
first: the trials it inserted that the first did not (gained), the ones it lost, and how many
changed their time. Only the trials every folder has finished are compared (a run still
going, or stopped, counts its first N), and the table says how many that is.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from insertionctl.evaluate.trials import read_trials
from insertionctl.files import write_atomic


def unpaired(runs: list[tuple[str, list[dict]]], n: int) -> str | None:
    """The first trial whose start (grasp, offset) differs between the first run and another:
    another task or eval seed, whose trials cannot be read one against the other."""
    for label, rows in runs[1:]:
        for r, f in zip(rows[:n], runs[0][1][:n]):
            for key in ("start_grip", "start_offset_mm"):
                if key in r and key in f and not all(abs(a - b) < 1e-6 for a, b in zip(r[key], f[key])):
                    return f"{label}: trial {r['trial']} starts elsewhere than in {runs[0][0]} ({key}); not the same trials"
    return None


def table(runs: list[tuple[str, list[dict]]]) -> str:
    n = min(len(rows) for _, rows in runs)
    first = runs[0][1][:n]
    lines = [f"First {n} trials of each (eval seed and trial numbers shared).", "",
             "| evaluation | success | mean time, every trial (s) | mean peak force (N) | gained / lost against the first | time changed |",
             "|---|---|---|---|---|---|"]
    for i, (label, rows) in enumerate(runs):
        rows = rows[:n]
        ok = sum(r["success"] for r in rows)
        gained = sum(r["success"] and not f["success"] for r, f in zip(rows, first))
        lost = sum(f["success"] and not r["success"] for r, f in zip(rows, first))
        changed = sum(abs(r["time_s"] - f["time_s"]) > 1e-6 for r, f in zip(rows, first))
        lines.append(f"| {label} | {ok}/{n} | {statistics.mean(r['time_s'] for r in rows):.2f} "
                     f"| {statistics.mean(r['peak_force_n'] for r in rows):.1f} "
                     f"| {'-' if i == 0 else f'+{gained} / -{lost}'} | {'-' if i == 0 else changed} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="LABEL=FOLDER, the first is the reference")
    ap.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = ap.parse_args()
    runs = []
    for item in args.runs:
        label, sep, folder = item.partition("=")
        if not sep or not label:
            ap.error(f"{item!r}: give LABEL=FOLDER")
        rows = read_trials(Path(folder) / "trials.jsonl")
        if not rows:
            ap.error(f"{folder}: no trials.jsonl with finished trials")
        runs.append((label, rows))
    problem = unpaired(runs, min(len(rows) for _, rows in runs))
    if problem:
        ap.error(problem)
    text = table(runs)
    print(text, end="")
    if args.out is not None:
        write_atomic(args.out, text.encode())


if __name__ == "__main__":
    main()
