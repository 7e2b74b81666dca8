"""The contact step's before and after: each task's trained network evaluated with
`execution.contact_step_mm` off (null, Algorithm 2 as written) and at the task file's own
value, on the same trials.

    PYTHONPATH=. python bench/contact_step.py [--runs runs/bench ...] [--seed 0] [--tasks a,b]
                                              [--trials 200] [--out runs/contact_step]
                                              [--page docs/results/contact_step.md]

For every task with a network in RUNS/TASK/seedS/train (what `insertionctl run ... --seeds S
--out RUNS` leaves; a shipped task, or a held-out connector of bench/heldout/), the "on"
trials are the run's own eval stage where it ran with the step, else `insertionctl eval`
makes them in OUT/TASK/seedS/on. The "off" trials are OUT/TASK/seedS/off, made
by `insertionctl eval` from a copy of the task file with the step set to null unless that
folder holds them already (an eval stage of code older than the option, which behaves as
null, can be copied there). Prints a Markdown table, and with --page writes it headed by this
command: success, mean time and mean peak force of each, and how the failures ended
(`evaluate.failures`).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shlex
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from insertionctl.evaluate import failures  # noqa: E402
from insertionctl.evaluate.report import num  # noqa: E402
from insertionctl.spec import resolve_task  # noqa: E402


def task_file(task: str) -> Path:
    """A shipped task's file, or a held-out connector's (bench/heldout/TASK.yaml)."""
    held_out = ROOT / "bench" / "heldout" / f"{task}.yaml"
    return held_out if held_out.is_file() else Path(resolve_task(task))


def off_task(task: str, folder: Path) -> Path:
    """A copy of the task file with the contact step off; same name, so the same trials."""
    doc = yaml.safe_load(task_file(task).read_text())
    doc.setdefault("execution", {})["contact_step_mm"] = None
    out = folder / "contact_off" / f"{task}.yaml"  # a task file is named after its task
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def same_network(a: Path, b: Path) -> bool:
    """The same training folder, or a copy of it (a run folder copied from a study's): the
    same policy weights, byte for byte."""
    if a.resolve() == b.resolve():
        return True
    weights = [p / "policy.safetensors" for p in (a, b)]
    if not all(w.is_file() for w in weights):
        return False
    return len({hashlib.sha256(w.read_bytes()).hexdigest() for w in weights}) == 1


def evaluate(task_file: str, policy: str, checkpoint: Path, trials: int, out: Path) -> Path:
    summary = out / "summary.json"
    if summary.is_file():  # trials of another network in the folder would be reported as this one's
        made_by = json.loads(summary.read_text()).get("checkpoint")
        if not same_network(Path(made_by or ""), Path(checkpoint)):
            raise SystemExit(f"{out}: holds the trials of {made_by}, not of {checkpoint}; give another --out")
    else:
        cmd = [sys.executable, "-m", "insertionctl", "eval", "--task", task_file, "--policy", policy,
               "--checkpoint", str(checkpoint), "--trials", str(trials), "--workers", "2", "--out", str(out)]
        print("$ " + shlex.join(cmd[2:]), flush=True)
        subprocess.run(cmd, cwd=ROOT, check=True)
    return out


def stepless(eval_folder: Path) -> bool:
    """Whether an eval ran without the contact step (null, or code older than the option)."""
    ex = json.loads((eval_folder / "resolved_spec.json").read_text())["execution"]
    return ex.get("contact_step") is None


def cells(folder: Path) -> list[str]:
    s = json.loads((folder / "summary.json").read_text())
    f = failures.run_failures(folder)
    modes = "-" if not f or not f["failures"] else ", ".join(f"{n} {m}" for m, n in f["modes"].items() if n)
    return [f"{s['successes']}/{s['trials']}", num(s.get("time_mean_s")), num(s.get("peak_force_mean_n"), ".1f"), modes]


def network_args(doc: str, runs: list[Path], out: Path, extra=(), several_seeds: bool = False
                 ) -> tuple[argparse.Namespace, dict, list[str]]:
    """The options of a script that compares each trained network of some run folders with a
    variant of itself: (args, {task: run root}, the tasks to compare). `extra`: more options,
    as (names, keyword arguments) of `add_argument`. `several_seeds`: --seeds takes a list, and
    the runs are keyed (task, seed)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--runs", type=Path, nargs="+", default=runs, help="run folders holding TASK/seedS")
    if several_seeds:
        ap.add_argument("--seeds", "--seed", dest="seeds", default="0", help="training seeds, e.g. 0,1")
    else:
        ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", default=None, help="a,b: these tasks (default: every task with a network in RUNS)")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--out", type=Path, default=out)
    ap.add_argument("--page", type=Path, default=None)
    for names, kwargs in extra:
        ap.add_argument(*names, **kwargs)
    args = ap.parse_args()
    if several_seeds:
        try:
            args.seeds = [int(v) for v in args.seeds.split(",")]
        except ValueError:
            ap.error(f"--seeds {args.seeds!r}: give whole numbers, e.g. 0,1")
        found = {}
        for seed in args.seeds:
            found.update({(task, seed): root for task, root in find_networks(args.runs, seed).items()})
        return args, found, args.tasks.split(",") if args.tasks else sorted({task for task, _ in found})
    found = find_networks(args.runs, args.seed)
    return args, found, args.tasks.split(",") if args.tasks else list(found)


def find_networks(roots: list[Path], seed: int) -> dict[str, Path]:
    """{task: the run folder holding TASK/seedS with a finished training}; a stopped one
    (no stage.json) leaves a policy of its last checkpoint, and is left out."""
    return {p.parents[2].name: p.parents[3] for root in roots
            for p in sorted(root.glob(f"*/seed{seed}/train/policy.json")) if (p.parent / "stage.json").is_file()}


def main() -> None:
    args, runs, tasks = network_args(__doc__, [Path("runs/bench")], Path("runs/contact_step"))
    seed = f"seed{args.seed}"
    head = ["task", "policy", "off: success", "off: time (s)", "off: peak force (N)", "off: failures",
            "on: success", "on: time (s)", "on: peak force (N)", "on: failures"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in tasks:
        run = runs[task] / task / seed
        spec = json.loads((run / "collect" / "resolved_spec.json").read_text())
        policy = spec["execution"]["policy"]
        off = evaluate(str(off_task(task, args.out / task)), policy, run / "train", args.trials, args.out / task / seed / "off")
        on = run / "eval" / policy
        if not (on / "summary.json").is_file() or stepless(on):
            on = evaluate(str(task_file(task)), policy, run / "train", args.trials, args.out / task / seed / "on")
        lines.append("| " + " | ".join([task, policy, *cells(off), *cells(on)]) + " |")
    write_table(lines, args.page, "The contact step, off and on")


def write_table(lines: list[str], page: Path | None, title: str) -> None:
    """Print the table, and with a page, write it there headed by the command that made it."""
    table = "\n".join(lines) + "\n"
    print(table)
    if page:
        command = f"PYTHONPATH=. python bench/{Path(sys.argv[0]).name} " + shlex.join(sys.argv[1:])
        page.write_text(f"# {title}\n\nRegenerate this file: `{command}`\n\n{table}")


if __name__ == "__main__":
    main()
