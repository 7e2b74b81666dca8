"""The benchmark (the paper's Fig. 5 analogue), end to end, and the time it took.

    PYTHONPATH=. python bench/benchmark.py [--tasks usb,ac_2pin] [--seeds 0,1] [--out runs/bench]
                                           [--report docs/results/benchmark] [--dry-run]
                                           [--records docs/results/benchmark/records] [--skip-run]

One `insertionctl run TASKS --seeds S --recipe benchmark --out OUT` (default: every shipped
task; stages already done are reused, so a second call costs only what changed), then
`insertionctl report OUT --out REPORT`: REPORT/benchmark.md, benchmark.png and report.md.
With --records, the small files of OUT's runs of those tasks and seeds are first copied into
that folder (replacing the same task, seed and policy, keeping the rest) and the report is
made from it: a benchmark longer than one sitting grows there, session by session.
--skip-run reports (and keeps) what OUT already holds.
Then the wall time of every stage as its stage.json records it (a reused stage shows the time
of the run that made it), the totals per stage, and this call's own wall time.
Relative paths are taken from the current folder.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "insertionctl"]


def shown(path: Path) -> str:
    """`path` relative to the repository when inside it: the report heads itself with these
    paths, and a checkout elsewhere should read the same."""
    path = path if path.is_absolute() else Path.cwd() / path
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def task_args(tasks: str | None) -> list[str]:
    if tasks:
        return ["--task", tasks]
    return [f"tasks/{p.name}" for p in sorted((ROOT / "tasks").glob("*.yaml"))]


def call(args: list[str]) -> float:
    """Run one insertionctl command in the repository; its wall time (s). A failing stage
    has printed its own one line: exit with its status rather than a traceback here."""
    print("$ insertionctl " + " ".join(args), flush=True)
    started = time.time()
    r = subprocess.run(CLI + args, cwd=ROOT)
    if r.returncode:
        sys.exit(r.returncode)
    return time.time() - started


def stage_times(out: Path, since: float) -> list[tuple[str, str, float | None, bool]]:
    """(run folder, stage, seconds, ran in this call) of every finished stage below `out`; a
    stage `run` copied from another seed's folder counts None seconds."""
    from insertionctl.evaluate.records import copied, seconds as seconds_of, stage_record

    rows = []
    for f in sorted(out.rglob("stage.json")):
        d = stage_record(f.parent)
        if d is None or "stage" not in d:
            continue
        stage, seconds = str(d["stage"]), None if copied(d) else seconds_of(d) or 0.0
        folder = f.parent.parent.parent if stage.startswith("eval:") else f.parent.parent
        if stage.startswith("collect:"):  # a multi-task recipe: collect/TASK/stage.json
            folder = folder.parent
        rows.append((str(folder.relative_to(out)), stage, seconds, f.stat().st_mtime >= since))
    order = {"collect": 0, "train": 1, "eval": 2}  # the pipeline's, not the file names'
    return sorted(rows, key=lambda r: (r[0], order.get(r[1].split(":")[0], 3), r[1]))


def print_times(rows, run_s: float, report_s: float) -> None:
    by_run = defaultdict(list)
    totals = defaultdict(float)
    for folder, stage, seconds, ran in rows:
        if seconds is None:
            by_run[folder].append(f"{stage} copied")
            continue
        by_run[folder].append(f"{stage} {seconds:.0f} s" + ("" if ran else " (reused)"))
        totals[stage.split(":")[0] if stage.startswith("collect") else stage] += seconds
    print("\nstage wall times, from stage.json:")
    for folder, cells in by_run.items():
        print(f"  {folder}: " + ", ".join(cells))
    print("totals per stage (s, reused ones as first run): " + ", ".join(f"{k} {v:.0f}" for k, v in totals.items())
          + f"; all stages {sum(totals.values()):.0f}")
    print(f"this call: run {run_s:.0f} s, report {report_s:.0f} s, total {run_s + report_s:.0f} s")


def keep_records(out: Path, records: Path, out_shown: str, tasks: str | None = None,
                 seeds: str | None = None) -> list[Path]:
    """Keep the records of OUT's runs of `tasks` and `seeds` (a,b; None: all): OUT may hold
    other runs, such as a network retrained later, that must not replace what is kept."""
    from insertionctl.evaluate import benchmark, records as kept
    from insertionctl.evaluate.report import find_summaries

    runs = benchmark.benchmark_runs(find_summaries([out]))
    names = None if tasks is None else {Path(t).stem for t in tasks.split(",")}
    wanted = None if seeds is None else {int(x) for x in seeds.split(",")}
    runs = [r for r in runs if (names is None or r.task in names) and (wanted is None or r.seed in wanted)]
    return kept.keep(runs, out, records, out_shown)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", default=None, help="a,b: these tasks (default: every shipped task)")
    ap.add_argument("--seeds", default="0,1", help="training seeds (default 0,1)")
    ap.add_argument("--recipe", default="benchmark")
    ap.add_argument("--out", default="runs/bench", help="the run folder, TASK/seedS below it (default runs/bench)")
    ap.add_argument("--report", default="docs/results/benchmark", help="the report folder (default docs/results/benchmark)")
    ap.add_argument("--dry-run", action="store_true", help="print the plan only")
    ap.add_argument("--records", default=None, help="keep the runs' small files here and report from it")
    ap.add_argument("--skip-run", action="store_true", help="report (and keep) what OUT holds, run nothing")
    args = ap.parse_args()
    out, report = shown(Path(args.out)), shown(Path(args.report))
    started = time.time()
    run_s = 0.0 if args.skip_run else call(
        ["run", *task_args(args.tasks), "--seeds", args.seeds, "--recipe", args.recipe, "--out", out]
        + (["--dry-run"] if args.dry_run else []))
    if args.dry_run:
        return
    source = out
    if args.records:
        source = shown(Path(args.records))
        kept = keep_records(ROOT / out, ROOT / source, out, args.tasks, args.seeds)
        print(f"kept the records of {len(kept)} runs in {source}")
    report_s = call(["report", source, "--out", report])
    print_times(stage_times(ROOT / out, started), run_s, report_s)


if __name__ == "__main__":
    main()
