"""How collection and fresh-grasp evaluation scale: 1 and 2 local worker processes, Ray with
2 workers on one local node, and Ray on two 1-CPU nodes started by `ray start`, side by side.

    PYTHONPATH=. python bench/scale.py [--task square_peg] [--iterations 150] [--trials 200] [--quick]

Each configuration collects `--iterations` Algorithm 1 iterations (64 px, no unlabeled
samples) and runs `--trials` spiral-search trials with a fresh grasp each, into fresh folders.
Every run's dataset and trials are checked against the first configuration's (equal bytes).
Then the driver's own cost is timed: writing every shard again, and appending every trial
row (with its fsync), which bound how many workers one driver can keep fed. Prints a table and
writes docs/results/scale.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RAY = [str(Path(sys.executable).with_name("ray"))]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """None: no Ray; 'local': ray.init starts a 2-CPU instance; 'two-nodes': a 1-CPU head and a
    1-CPU second node from `ray start`, joined by address."""

    def __init__(self, kind: str | None):
        self.kind, self.address, self.startup = kind, None, 0.0

    def __enter__(self):
        if self.kind is None:
            return self
        import ray

        t = time.perf_counter()
        if self.kind == "local":
            ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
        else:
            port = _free_port()
            self.address = f"127.0.0.1:{port}"
            quiet = dict(check=True, capture_output=True)
            subprocess.run(RAY + ["start", "--head", f"--port={port}", "--num-cpus=1", "--include-dashboard=false"], **quiet)
            subprocess.run(RAY + ["start", f"--address={self.address}", "--num-cpus=1"], **quiet)
            ray.init(address=self.address, log_to_driver=False, logging_level="ERROR")
        self.startup = time.perf_counter() - t
        return self

    def __exit__(self, *exc):
        if self.kind is None:
            return
        import ray

        ray.shutdown()
        if self.kind == "two-nodes":
            subprocess.run(RAY + ["stop", "--force"], capture_output=True)


def measure(spec, name, executor, cluster_kind, iterations, trials, scratch: Path) -> dict:
    from insertionctl.backend import SimConfig
    from insertionctl.collect.runner import CollectSettings, collect
    from insertionctl.evaluate.runner import evaluate
    from insertionctl.robot.camera_rig import CameraConfig

    folder = scratch / name.replace(" ", "_")
    with Cluster(cluster_kind) as cluster:
        t = time.perf_counter()
        collect(spec, folder / "collect", CollectSettings(iterations, 0, seed=0, workers=executor.workers or 1,
                                                          cell=SimConfig(cameras=CameraConfig(size=64)), executor=executor))
        collect_s = time.perf_counter() - t
        t = time.perf_counter()
        evaluate(spec, "spiral", trials, 0, folder / "eval", executor=executor)
        eval_s = time.perf_counter() - t
    shard_bytes = sum(p.stat().st_size for p in (folder / "collect" / "shards").glob("*.npz"))
    return {"name": name, "startup_s": cluster.startup, "collect_s": collect_s, "eval_s": eval_s, "folder": folder,
            "shard_bytes": shard_bytes}


def driver_costs(folder: Path) -> tuple[float, float]:
    """Seconds per shard written and per trial row appended, as the driver does them."""
    from insertionctl.collect import shards
    from insertionctl.evaluate.trials import append_trial, read_trials

    records = [shards.read_shard(p) for p in sorted((folder / "collect" / "shards").glob("*.npz"))]
    rows = read_trials(folder / "eval" / "trials.jsonl")
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        for r in records:
            shards.write_shard(Path(tmp), r)
        per_shard = (time.perf_counter() - t) / len(records)
        t = time.perf_counter()
        for row in rows:
            append_trial(Path(tmp) / "trials.jsonl", row)
        per_row = (time.perf_counter() - t) / len(rows)
    return per_shard, per_row


def projection(rows, args, it_s, tr_s, per_shard, per_row) -> list[str]:
    """What `run tasks/*.yaml --seeds 0,1 --recipe benchmark` would take on N 2-core machines,
    from this run's rates: every task's own iteration count, 3 policies x 200 trials, and one
    training per target on a whole node."""
    from insertionctl.spec import load_task
    from insertionctl.spec.registry import list_tasks

    ray2 = next(r for r in rows if r["name"].startswith("ray, 1 node"))
    efficiency = (rows[0]["collect_s"] + rows[0]["eval_s"]) / (ray2["collect_s"] + ray2["eval_s"]) / 2
    tasks = [load_task(p) for p in list_tasks()]
    targets = 2 * len(tasks)
    iterations = 2 * sum(t.collection.iterations for t in tasks)
    trials = targets * 3 * 200
    sim_cpu_s = iterations * it_s + trials * tr_s
    train_s = targets * args.train_minutes * 60
    out = ["", f"Projection for the {len(tasks)}-task, 2-seed benchmark ({targets} runs: {iterations} collection "
           f"iterations, {trials} trials of three policies, {targets} trainings of {args.train_minutes:g} min on a "
           f"2-core node), from the rates above, taking spiral trials for every policy (an upper bound: oracle and "
           f"learned trials end sooner) and the measured 2-worker Ray efficiency of {efficiency:.2f}:", "",
           "| 2-core machines | simulation | training | total |", "|---|---|---|---|"]
    for n in (1, 2, 4, 8, 16, 32):
        sim = sim_cpu_s / (2 * n * efficiency)
        train = max(train_s / n, args.train_minutes * 60)  # a training is one node's work: the floor
        out.append(f"| {n} | {sim / 3600:.1f} h | {train / 3600:.1f} h | {(sim + train) / 3600:.1f} h |")
    out += ["", f"The driver writes {iterations} shards and {trials} trial rows in "
            f"{iterations * per_shard + trials * per_row:.0f} s in all, so it is never the bottleneck at these sizes. "
            f"It would be beyond about {it_s / per_shard:.0f} collecting workers, where shards arrive faster than it "
            f"writes them ({1 / per_shard:.0f} per second)."]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="square_peg")
    ap.add_argument("--iterations", type=int, default=150)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="30 iterations and 20 trials")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "scale.md")
    ap.add_argument("--train-minutes", type=float, default=6.0,
                    help="one default-recipe training on a 2-core node, for the projection (bench/train.py)")
    args = ap.parse_args()
    if args.quick:
        args.iterations, args.trials = 30, 20
    from rich.console import Console
    from rich.table import Table

    from insertionctl.executor import Executor
    from insertionctl.spec import load_task, resolve_task

    spec = load_task(resolve_task(args.task))
    configs = [("local, 1 worker", Executor("local", 1), None), ("local, 2 workers", Executor("local", 2), None),
               ("ray, 1 node, 2 workers", Executor("ray", 2), "local"),
               ("ray, 2 nodes x 1 CPU, 2 workers", Executor("ray", 2), "two-nodes")]
    scratch = Path(tempfile.mkdtemp(prefix="insertionctl-scale-"))
    try:
        rows = [measure(spec, *c, args.iterations, args.trials, scratch) for c in configs]
        ref = rows[0]["folder"]
        for r in rows:
            r["same"] = all((r["folder"] / f).read_bytes() == (ref / f).read_bytes()
                            for f in ("collect/dataset.h5", "eval/trials.jsonl"))
        per_shard, per_row = driver_costs(ref)
        shard_mb = rows[0]["shard_bytes"] / 1e6
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    base, two = rows[0], rows[1]
    lines = [f"Command: `PYTHONPATH=. python bench/scale.py --task {args.task} --iterations {args.iterations} "
             f"--trials {args.trials}`", "",
             f"Machine: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}, Python "
             f"{platform.python_version()}; spiral-search trials with a fresh grasp each; 64 px collection, no "
             "unlabeled samples.", "",
             "| executor | startup s | collect s | speed-up | eval s | speed-up | overhead vs local 2 (collect, eval) | "
             "same bytes as local 1 |", "|---|---|---|---|---|---|---|---|"]
    table = Table(title=f"{args.task}: {args.iterations} iterations, {args.trials} fresh-grasp trials")
    for col in ("executor", "startup s", "collect s", "x", "eval s", "x", "overhead vs local 2", "same"):
        table.add_column(col)
    for r in rows:
        over = "" if r is base or r is two else \
            f"{r['collect_s'] - two['collect_s']:+.1f} s, {r['eval_s'] - two['eval_s']:+.1f} s"
        cells = [r["name"], f"{r['startup_s']:.1f}", f"{r['collect_s']:.1f}", f"{base['collect_s'] / r['collect_s']:.2f}",
                 f"{r['eval_s']:.1f}", f"{base['eval_s'] / r['eval_s']:.2f}", over, "yes" if r["same"] else "NO"]
        table.add_row(*cells)
        lines.append("| " + " | ".join(cells) + " |")
    it_s = base["collect_s"] / args.iterations
    tr_s = base["eval_s"] / args.trials
    lines += ["", f"One worker: {it_s:.2f} s per iteration, {tr_s:.2f} s per trial. The driver writes a shard in "
              f"{per_shard * 1e3:.1f} ms ({shard_mb / args.iterations * 1e3:.0f} kB each, {shard_mb:.1f} MB in all) and "
              f"appends a trial row in {per_row * 1e3:.2f} ms, so one driver keeps up with about "
              f"{it_s / per_shard:.0f} collecting and {tr_s / per_row:.0f} evaluating workers before its writes "
              "become the bottleneck."]
    lines += projection(rows, args, it_s, tr_s, per_shard, per_row)
    Console().print(table)
    print("\n".join(lines[-12:]))
    import json

    raw = [{k: v for k, v in r.items() if k != "folder"} for r in rows]
    (ROOT / "bench" / "results").mkdir(exist_ok=True)
    (ROOT / "bench" / "results" / "scale.json").write_text(json.dumps(
        {"args": {k: str(v) for k, v in vars(args).items()}, "rows": raw, "per_shard_s": per_shard,
         "per_row_s": per_row, "shard_mb": shard_mb}, indent=2) + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("# Scaling collection and evaluation\n\n" + "\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
