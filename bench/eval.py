"""Learned policy vs classical baselines, end to end, on several tasks.

    PYTHONPATH=. python bench/eval.py [--tasks square_peg,usb,ac_2pin] [--recipe compare] [--out runs/compare]

For each task: `insertionctl run --task T --recipe R --out OUT/T` (collect -> train -> 100
trials each of delta, straight, spiral and oracle on the same seeds), then one
`insertionctl report` over all of them: prints the Markdown table and writes OUT/report.md and
OUT/report.png, plus the wall time of every stage from its stage.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", default="square_peg,usb,ac_2pin")
    ap.add_argument("--recipe", default="compare")
    ap.add_argument("--out", default="runs/compare")
    args = ap.parse_args()
    out = Path(args.out)
    cli = [sys.executable, "-m", "insertionctl"]
    for task in args.tasks.split(","):
        subprocess.run(cli + ["run", "--task", task, "--recipe", args.recipe, "--out", str(out / task)], check=True, cwd=ROOT)
    subprocess.run(cli + ["report", *[str(out / t / "eval") for t in args.tasks.split(",")], "--out", str(out)],
                   check=True, cwd=ROOT)
    print("\nstage wall times (s):")
    for task in args.tasks.split(","):
        times = {}
        for f in sorted((out / task).rglob("stage.json")):
            d = json.loads(f.read_text())
            times[d["stage"]] = round(d["seconds"], 1)
        print(f"  {task}: {times}")


if __name__ == "__main__":
    main()
