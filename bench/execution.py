"""Execution settings side by side: each trained network evaluated under variants of its task
file's `execution` section, on the same trials.

    PYTHONPATH=. python bench/execution.py --variant algorithm2:tilt_limit_deg=null,unload_every=null
        --variant default: [--runs runs/bench ...] [--seeds 0,1] [--tasks a,b] [--trials 200]
        [--out runs/execution] [--page docs/results/execution_supersample.md]

A variant is NAME:KEY=VALUE,KEY=VALUE (YAML values, so `null` is None); `NAME:` alone is the
task file as it is. For every task with a network in RUNS/TASK/seedS/train, each variant's
trials are OUT/TASK/seedS/NAME, made by `insertionctl eval` from a copy of the task file with those
keys set, unless that folder holds them already. A variant that sets nothing reuses the run's
own eval stage when it ran with the same task settings. Execution settings change no collected
sample and no weight, so the rows differ only in how the network's answers are followed.
Prints a Markdown table (success, mean time, mean peak force and how the failures ended, per
variant), and with --page writes it headed by this command.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.contact_step import cells, evaluate, network_args, task_file, write_table  # noqa: E402
from insertionctl.spec import load_task  # noqa: E402
from insertionctl.spec.fingerprint import spec_hash  # noqa: E402


def parse_variant(text: str) -> tuple[str, dict]:
    name, _, sets = text.partition(":")
    if not name:
        raise SystemExit(f"--variant {text!r}: give it a name, NAME:KEY=VALUE,...")
    values = {}
    for item in filter(None, sets.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            raise SystemExit(f"--variant {text!r}: {item!r} is not KEY=VALUE")
        values[key.strip()] = yaml.safe_load(value)
    return name, values


def variant_task(task: str, values: dict, folder: Path, regrasp: bool | None = None) -> Path:
    """A copy of the task file with `values` set under execution; same name, so the same trials.
    `regrasp`: the run's collection.regrasp, which its recipe may have set in place of the
    file's, so a copy that sets nothing is the run's own spec."""
    doc = yaml.safe_load(task_file(task).read_text())
    doc.setdefault("execution", {}).update(values)
    if regrasp is not None:
        doc.setdefault("collection", {})["regrasp"] = bool(regrasp)
    out = folder / f"{task}.yaml"  # a task file is named after its task
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(doc, sort_keys=False))
    return out


def main() -> None:
    args, runs, tasks = network_args(__doc__, [Path("runs/bench")], Path("runs/execution"), several_seeds=True,
                                     extra=[(("--variant",), {"action": "append", "required": True,
                                                              "help": "NAME:KEY=VALUE,... (repeat)"})])
    variants = [parse_variant(v) for v in args.variant]
    head = ["task", "seed", "policy"]
    for name, _ in variants:
        head += [f"{name}: success", f"{name}: time (s)", f"{name}: peak force (N)", f"{name}: failures"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    totals = [(0, 0)] * len(variants)  # each variant's successes and trials
    for task in tasks:
        for s in args.seeds:
            if (task, s) not in runs:
                print(f"{task}: no finished training at seed {s} in {', '.join(map(str, args.runs))}; left out")
                continue
            line, counts = variant_row(task, s, runs[(task, s)], variants, args)
            lines.append(line)
            totals = [(n + dn, t + dt) for (n, t), (dn, dt) in zip(totals, counts)]
    if len(lines) > 3:  # more than one network: the variants' trials pooled
        pooled = ["all", "", ""]
        for n, t in totals:
            pooled += [f"{n}/{t}", "", "", ""]
        lines.append("| " + " | ".join(pooled) + " |")
    write_table(lines, args.page, "Execution settings, side by side")


def variant_row(task: str, s: int, root: Path, variants: list[tuple[str, dict]], args) -> tuple[str, list]:
    """One network's table row, each variant's trials made unless they are there, and each
    variant's (successes, trials)."""
    seed = f"seed{s}"
    run = root / task / seed
    spec = json.loads((run / "collect" / "resolved_spec.json").read_text())
    policy = spec["execution"]["policy"]
    row, counts = [task, str(s), policy], []
    for name, values in variants:
        folder = args.out / task / seed / name
        file = variant_task(task, values, args.out / task / f"{name}_task", spec["collection"].get("regrasp"))
        own = run / "eval" / policy
        if not values and (own / "summary.json").is_file() and \
                json.loads((own / "summary.json").read_text()).get("spec_hash") == spec_hash(load_task(file)):
            folder = own
        else:
            evaluate(str(file), policy, run / "train", args.trials, folder)
        row += cells(folder)
        summary = json.loads((folder / "summary.json").read_text())
        counts.append((summary["successes"], summary["trials"]))
    return "| " + " | ".join(row) + " |", counts


if __name__ == "__main__":
    main()
