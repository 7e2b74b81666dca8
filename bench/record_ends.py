"""Where recorded trials ended: per task, seed and policy, the largest distance off the hole's
axis and the largest turn from inserted at the end of any trial, and the median peak force.

    PYTHONPATH=. python bench/record_ends.py [RECORDS ...] [--summary]

RECORDS are benchmark records folders (default docs/results/benchmark/records and
docs/results/heldout/records). Tasks whose socket lets a round plug turn freely
(`Socket.turn_is_free`) are marked, since the runaway stop does not check their turn. With
--summary only the totals are printed: the learned and oracle trials of the tasks whose turn is
checked, and the free-turn tasks' trials that end past 20 deg.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.contact_step import task_file  # noqa: E402
from insertionctl.evaluate.trials import read_trials  # noqa: E402
from insertionctl.spec import load_task  # noqa: E402

DEFAULT = [ROOT / "docs/results/benchmark/records", ROOT / "docs/results/heldout/records"]
FAR_TURN_DEG = 20.0


def finite(values) -> list[float]:
    return [v for v in values if v is not None and math.isfinite(v)]


def rows_of(records: list[Path]) -> list[dict]:
    out = []
    for root in records:
        for trials in sorted(root.glob("*/seed*/eval/*/trials.jsonl")):
            policy, seed, task = trials.parent.name, trials.parents[2].name, trials.parents[3].name
            if policy == "spiral":  # it never turns the plug, and it ends wherever its search did
                continue
            rows = read_trials(trials)
            out.append({"task": task, "seed": seed, "policy": policy, "trials": len(rows),
                        "free": load_task(task_file(task)).socket.turn_is_free(),
                        "lateral": max(finite(r.get("lateral_error_mm") for r in rows), default=float("nan")),
                        "turns": [abs(v) for v in finite(r.get("yaw_error_deg") for r in rows)],
                        "peak": statistics.median(r["peak_force_n"] for r in rows) if rows else float("nan")})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("records", nargs="*", type=Path, default=DEFAULT)
    ap.add_argument("--summary", action="store_true")
    args = ap.parse_args()
    rows = rows_of(args.records)
    if not args.summary:
        print("| task | seed | policy | trials | free turn | largest end offset (mm) | largest end turn (deg) | median peak (N) |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['task']} | {r['seed']} | {r['policy']} | {r['trials']} | {'yes' if r['free'] else 'no'} | "
                  f"{r['lateral']:.2f} | {max(r['turns'], default=float('nan')):.1f} | {r['peak']:.1f} |")
    checked = [r for r in rows if not r["free"]]
    free = [r for r in rows if r["free"]]
    print(f"turn checked: {sum(r['trials'] for r in checked)} trials, ends at most "
          f"{max(r['lateral'] for r in checked):.2f} mm off the axis and "
          f"{max(max(r['turns'], default=0.0) for r in checked):.1f} deg off in yaw")
    print(f"free turn: {sum(r['trials'] for r in free)} trials, {sum(t > FAR_TURN_DEG for r in free for t in r['turns'])} "
          f"end past {FAR_TURN_DEG:g} deg, the largest {max(max(r['turns'], default=0.0) for r in free):.1f} deg")


if __name__ == "__main__":
    main()
