"""The benchmark report, the analogue of the paper's Fig. 5: per task and training seed, the
learned policy's success, time and contact forces beside the spiral search's and the
oracle's, the paper's target, and the network's held-out errors.

A benchmark is what `insertionctl run TASKS... --seeds 0,1 --recipe benchmark --out ROOT`
leaves: ROOT/TASK/seedS/{collect,train,eval/POLICY} (`pipeline.run_targets`); several tasks
without seeds leave ROOT/TASK/... and count too. Where a run lies is what says its seed, so
this reads `report.find_summaries`, which keeps each summary's file.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from insertionctl.evaluate import failures, records
from insertionctl.evaluate.report import _float, num, success_error_bars
from insertionctl.files import BadInput, write_atomic, write_figure
from insertionctl.layout import RunLayout

LEARNED = ("delta", "relation")
TARGET_SUCCESS = (975, 1000)  # the paper's 97.5%, as a fraction of integers: 195/200 meets it exactly
TARGET_FORCE_RATIO = 1 / 3  # learned peak force over the spiral search's
AXIS_UNITS = {"x": "mm", "y": "mm", "z": "mm", "rx": "deg", "ry": "deg", "rz": "deg"}  # = learn.trainer.UNITS
SEED_FOLDER = re.compile(r"seed(\d+)")


@dataclass(frozen=True)
class Run:
    """One eval run of a benchmark: TASK[/seedS]/eval/POLICY/summary.json."""

    task: str
    seed: int | None  # None: a run folder without seedS (the recipe's own seed)
    policy: str
    folder: Path  # TASK[/seedS]: holds eval/ and train/
    file: Path
    summary: dict


@dataclass
class Benchmark:
    tasks: list[str]
    seeds: list[int | None]
    learned: dict[tuple[str, int | None], Run]
    spiral: dict[str, Run]
    oracle: dict[str, Run]
    validation: dict[tuple[str, int | None], dict]
    root: Path
    recipe: str | None  # the recipe named in the runs' recipe.json, when they all name one
    shipped_tasks: list[str] = field(default_factory=list)
    made_in: str | None = None  # a records folder's: the `run --out` its runs were made in


def _run_of(f: Path, summary: dict) -> Run | None:
    """The run a summary belongs to, or None for an eval folder outside a `run` layout
    (`insertionctl eval --out DIR`)."""
    if f.parent.parent.name != "eval":
        return None
    folder = f.parent.parent.parent
    m = SEED_FOLDER.fullmatch(folder.name)
    return Run(summary["task"], int(m.group(1)) if m else None, summary["policy"], folder, f, summary)


def benchmark_runs(found: list[tuple[Path, dict]]) -> list[Run]:
    """The runs of `found` that make a benchmark (some under seedS, or of several tasks), or [].
    The same file reached twice (`report runs/bench runs/bench/usb`) counts once. Runs under
    scene variations are robustness studies, not benchmark rows."""
    runs, seen = [], set()
    for f, summary in found:
        run = _run_of(Path(f), summary)
        varied = summary.get("conditions") or summary.get("data_conditions")
        if run is not None and not varied and Path(f).resolve() not in seen:
            seen.add(Path(f).resolve())
            runs.append(run)
    if any(r.seed is not None for r in runs) or len({r.task for r in runs}) > 1:
        return runs
    return []


def _seed_order(seed: int | None) -> int:
    return -1 if seed is None else seed


def _pick_learned(runs: list[Run]) -> Run:
    """Of a task's delta and relation runs under one seed, the one its spec runs by default."""
    if len(runs) == 1:
        return runs[0]
    try:
        default = json.loads((runs[0].file.parent / "resolved_spec.json").read_text())["execution"]["policy"]
    except (OSError, ValueError, KeyError, TypeError):
        default = "delta"
    return next((r for r in runs if r.policy == default), runs[0])


def _unique(runs: list[Run]) -> None:
    """Two folders holding the same task, seed and policy (two roots given) would be merged
    silently; which one the user meant is theirs to say."""
    by: dict[tuple, Run] = {}
    for r in runs:
        key = (r.task, r.seed, r.policy)
        if key in by:
            seed = "" if r.seed is None else f" seed {r.seed}"
            raise BadInput(f"{r.file}: task {r.task}{seed} policy {r.policy} is also in {by[key].file}; "
                           "report one benchmark at a time")
        by[key] = r


def read_validation(folder: Path) -> dict | None:
    """TASK[/seedS]/train/validation.json, None where the run has none (no training yet, a
    run of baselines only, or nothing held out); `files.BadInput` for one that is not a
    validation report."""
    f = RunLayout(folder).train / "validation.json"
    if not f.is_file():
        return None
    try:
        d = json.loads(f.read_text())
    except ValueError as exc:
        raise BadInput(f"{f}: not a validation report ({' '.join(str(exc).split())})") from None
    if isinstance(d, dict) and set(d) <= {"step"}:
        return None  # a network trained on too few iterations to hold one out has no held-out errors
    if not isinstance(d, dict) or not isinstance(d.get("delta"), dict):
        raise BadInput(f"{f}: not a validation report (no delta)")
    return d


def task_validation(v: dict, task: str) -> dict:
    """The task's own rows of a network trained on several tasks: the pooled medians would
    hide a task it has not learned."""
    own = next((t for t in v.get("per_task") or [] if isinstance(t, dict) and t.get("task") == task), None)
    return {**v, **own} if own and isinstance(own.get("delta"), dict) else v


def recipe_of(eval_folder: Path) -> str | None:
    """The recipe named in an evaluation's recipe.json, None where it names none."""
    try:
        name = json.loads((eval_folder / "recipe.json").read_text())["name"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return name if isinstance(name, str) else None


def _recipe_name(runs: list[Run]) -> str | None:
    names = {recipe_of(r.file.parent) for r in runs}
    return names.pop() if len(names) == 1 and None not in names else None


def _root(runs: list[Run]) -> Path:
    """The folder `run --out` was given: the one holding the TASK folders."""
    roots = {str((r.folder.parent if r.seed is not None else r.folder).parent) for r in runs}
    try:
        return Path(os.path.commonpath(sorted(roots)))
    except ValueError:  # relative and absolute folders given together: no common one to name
        return Path(sorted(roots)[0])


def build(found: list[tuple[Path, dict]]) -> Benchmark | None:
    """The benchmark in `found` (`report.find_summaries`), None if it holds none."""
    from insertionctl.spec.registry import list_tasks

    runs = benchmark_runs(found)
    if not runs:
        return None
    _unique(runs)
    tasks = sorted({r.task for r in runs})
    seeds = sorted({r.seed for r in runs}, key=_seed_order)
    learned = {}
    for key in {(r.task, r.seed) for r in runs if r.policy in LEARNED}:
        learned[key] = _pick_learned([r for r in runs if (r.task, r.seed) == key and r.policy in LEARNED])

    def baseline(policy: str) -> dict[str, Run]:
        # a baseline does not depend on the training seed: every seed folder holds the same
        # trials, so one (the lowest seed's) stands for all rather than counting them twice
        by = {}
        for r in sorted((r for r in runs if r.policy == policy), key=lambda r: _seed_order(r.seed)):
            by.setdefault(r.task, r)
        return by

    folders = {(r.task, r.seed): r.folder for r in runs}
    validation = {key: task_validation(v, key[0]) for key, folder in folders.items()
                  if (v := read_validation(folder)) is not None}
    root = _root(runs)
    return Benchmark(tasks, seeds, learned, baseline("spiral"), baseline("oracle"), validation, root,
                     _recipe_name(runs), [p.stem for p in list_tasks()], records.made_in(root))


# ------------------------------------------------------------------ cells
def success_cell(s: dict | None) -> str:
    """k/n (rate) [Wilson 95% interval]."""
    if s is None:
        return "-"
    lo, hi = s["success_ci95"]
    return f"{s['successes']}/{s['trials']} ({100 * s['success_rate']:.1f}%) [{100 * lo:.1f}-{100 * hi:.1f}%]"


def meets_success_target(s: dict) -> bool:
    k, n = TARGET_SUCCESS
    return s["trials"] > 0 and s["successes"] * n >= k * s["trials"]


def meets_target(b: Benchmark, task: str) -> bool | None:
    """True when the learned policy meets the target on every seed; False when one seed
    misses it; None when no seed misses it but one has no run (not known yet)."""
    runs = [b.learned.get((task, seed)) for seed in b.seeds]
    if any(r is not None and not meets_success_target(r.summary) for r in runs):
        return False
    return None if any(r is None for r in runs) else True


def learned_peak_force(b: Benchmark, task: str) -> float:
    """Mean peak force of the learned policy over every seed's trials (N; NaN without data)."""
    pairs = [(_float(r.summary.get("peak_force_mean_n")), r.summary["trials"])
             for seed in b.seeds if (r := b.learned.get((task, seed))) is not None]
    pairs = [(f, n) for f, n in pairs if np.isfinite(f) and n > 0]
    return float(np.average([f for f, _ in pairs], weights=[n for _, n in pairs])) if pairs else float("nan")


def force_ratio(b: Benchmark, task: str) -> float:
    spiral = b.spiral.get(task)
    base = _float(spiral.summary.get("peak_force_mean_n")) if spiral else float("nan")
    learned = learned_peak_force(b, task)
    return learned / base if np.isfinite(base) and base > 0 else float("nan")


def _get(run: Run | None, key: str) -> float | None:
    return None if run is None else run.summary.get(key)


def seed_label(seed: int | None) -> str:
    return "learned" if seed is None else f"seed {seed}"


# ------------------------------------------------------------------ tables
def results_table(b: Benchmark) -> str:
    head = ["task", "policy"]
    for seed in b.seeds:
        s = seed_label(seed)
        head += [f"{s}: success [95% CI]", f"{s}: time (s)", f"{s}: peak force (N)", f"{s}: contact force (N)"]
    head += ["spiral: success [95% CI]", "spiral: peak force (N)", "oracle: time (s)", "oracle: peak force (N)",
             "meets target", "peak force learned / spiral"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in b.tasks:
        runs = [b.learned.get((task, seed)) for seed in b.seeds]
        policies = sorted({r.policy for r in runs if r is not None})
        row = [task, "/".join(policies) or "-"]
        for r in runs:
            row += [success_cell(r and r.summary), num(_get(r, "time_mean_s")),
                    num(_get(r, "peak_force_mean_n"), ".1f"), num(_get(r, "mean_contact_force_n"), ".1f")]
        spiral, oracle = b.spiral.get(task), b.oracle.get(task)
        meets = meets_target(b, task)
        row += [success_cell(spiral and spiral.summary), num(_get(spiral, "peak_force_mean_n"), ".1f"),
                num(_get(oracle, "time_mean_s")), num(_get(oracle, "peak_force_mean_n"), ".1f"),
                "-" if meets is None else "yes" if meets else "no", num(force_ratio(b, task))]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def target_lines(b: Benchmark) -> str:
    met = sum(meets_target(b, t) is True for t in b.tasks)
    ratios = [force_ratio(b, t) for t in b.tasks]
    known = [r for r in ratios if np.isfinite(r)]
    gentle = sum(r <= TARGET_FORCE_RATIO for r in known)
    return (f"Tasks meeting the target (learned success >= 97.5% on every seed): {met} of {len(b.tasks)}.\n"
            f"Tasks with learned peak force <= 1/3 of the spiral search's: {gentle} of {len(known)} with a spiral run.\n")


def axes_of(b: Benchmark) -> list[str]:
    axes: dict[str, None] = {}
    for v in b.validation.values():
        axes.update(dict.fromkeys(v["delta"]))
    return list(axes)


def validation_table(b: Benchmark) -> str:
    """Held-out median abs error of the Delta head per task and seed, beside predicting the
    training set's mean label (an error no lower than that is a network that learned nothing)."""
    axes = axes_of(b)
    units = {a: AXIS_UNITS.get(a, "") for a in axes}
    for v in b.validation.values():
        units.update({a: u for a, u in (v.get("units") or {}).items() if a in units})
    head = ["task", "seed", "held-out samples"] + [f"{a} ({units[a]}): net / mean" for a in axes]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in b.tasks:
        for seed in b.seeds:
            v = b.validation.get((task, seed))
            if v is None:
                cells = ["-"] * len(axes)
            else:
                base = v.get("delta_mean_baseline") or {}
                cells = [f"{num(v['delta'].get(a))} / {num(base.get(a))}" for a in axes]
            samples = "-" if v is None else str(v.get("samples", "-"))
            lines.append("| " + " | ".join([task, "-" if seed is None else str(seed), samples, *cells]) + " |")
    return "\n".join(lines) + "\n"


def failures_table(b: Benchmark) -> str:
    rows = [(task, "-" if seed is None else str(seed), failures.run_failures(run.file.parent) if run else None)
            for task in b.tasks for seed in b.seeds for run in [b.learned.get((task, seed))]]
    return failures.table(rows)


FAILURE_LEGEND = """\
End state of each failed trial, from its trials.jsonl: above the face (never reached it), on
the face (the tips from 1 mm below its height to 2 mm above: beside the hole, on its chamfer,
or tilted on it), part-way down the hole (jammed or wedged), a multi-step trial's later step
(it inserted, then a turn or a later insert failed), left the localization region (stopped),
or a simulator error. Offset and yaw: the plug's axis from the hole's, and its turn about it,
at the end. Grasp turned - / +: failures among the trials whose fresh grasp held the plug
turned below / above the nominal grasp's yaw. Failures gathered on one side point at a network
that does not read the plug in the fingers, and so leaves the grasp's yaw uncorrected.
"""


PAPER_WORST_TIME_S = 1.54  # the paper's slowest task's mean time (its Fig. 5)


def time_split(run: Run | None) -> tuple[float, float, float] | None:
    """Mean time of a run's successful trials (s), and its parts with and without contact."""
    from insertionctl.evaluate.trials import read_trials

    ok = [r for r in read_trials(run.file.parent / "trials.jsonl") if r.get("success") and r.get("time_s") is not None] \
        if run else []
    if not ok:
        return None
    time_s = np.array([float(r["time_s"]) for r in ok])
    contact = np.array([float(r.get("contact_s") or 0.0) for r in ok])
    return float(time_s.mean()), float((time_s - contact).mean()), float(contact.mean())


def time_table(b: Benchmark) -> str:
    """Per task and seed: the learned policy's mean time split into free space and contact,
    beside the oracle's on the same loop and controller, and the paper's slowest task."""
    head = ["task", "seed", "learned: time (s)", "free space (s)", "in contact (s)", "oracle: time (s)",
            "oracle: in contact (s)", "learned / oracle", "paper's slowest (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task in b.tasks:
        oracle = time_split(b.oracle.get(task))
        for seed in b.seeds:
            learned = time_split(b.learned.get((task, seed)))
            ratio = learned[0] / oracle[0] if learned and oracle else None
            lines.append("| " + " | ".join([task, "-" if seed is None else str(seed),
                                            *(num(v) for v in (learned or (None,) * 3)),
                                            num(oracle and oracle[0]), num(oracle and oracle[2]), num(ratio),
                                            f"{PAPER_WORST_TIME_S:.2f}"]) + " |")
    return "\n".join(lines) + "\n"


TIME_LEGEND = """\
Means over the successful trials. In contact: the time the wrist force was above 1 N; free
space: the rest. The oracle runs the learned policy's own loop (Algorithm 2, the same lowering
step, controller and starts) with the true correction, so its time is what the loop and the
controller's speed limits take. A learned time near the oracle's is set by them, not by the
policy; the excess over it is the policy's.
"""


def provenance_table(b: Benchmark) -> str:
    """Per task and seed: the commit and the recipe that ran the learned policy's trials (rows
    kept in a records folder can come from several sessions) and every stage's wall time."""
    lines = ["| task | seed | code | recipe | collect (s) | train (s) | learned eval (s) | spiral (s) | oracle (s) |",
             "|" + "---|" * 9]
    total = 0.0
    folders = {(r.task, r.seed): r.folder for r in [*b.learned.values(), *b.spiral.values(), *b.oracle.values()]}
    for task, seed in sorted(folders, key=lambda k: (k[0], _seed_order(k[1]))):
        layout = RunLayout(folders[(task, seed)])
        learned = b.learned.get((task, seed))
        stages = [records.stage_record(layout.collect), records.stage_record(layout.train),
                  records.stage_record(layout.eval(learned.policy)) if learned else None,
                  records.stage_record(layout.eval("spiral")), records.stage_record(layout.eval("oracle"))]
        # a stage copied from another seed's folder cost nothing here; its seconds are the source's
        times = [None if records.copied(st) else records.seconds(st) for st in stages]
        total += sum(t for t in times if t is not None)
        code = records.commit_label(stages[2] or stages[1])
        recipe = recipe_of(learned.file.parent) if learned else None
        cells = ["copied" if records.copied(st) else num(t, ".0f") for st, t in zip(stages, times)]
        lines.append("| " + " | ".join([task, "-" if seed is None else str(seed), code, recipe or "-", *cells]) + " |")
    return "\n".join(lines) + f"\n\nStage wall times above sum to {total / 3600:.1f} h on the machine that ran them.\n"


def run_command(b: Benchmark) -> tuple[str, bool]:
    """The `run` that made the folders, and whether its recipe came from them (else the
    benchmark recipe is assumed). `run` does not store its command line; the tasks, seeds
    and root are where it put them (a records folder names the root its runs were made in)."""
    from insertionctl.spec import list_tasks

    shipped = {p.stem for p in list_tasks()}
    # a task that is not shipped (a held-out connector) came from a file whose folder no record keeps
    tasks = "tasks/*.yaml" if b.shipped_tasks and set(b.tasks) == set(b.shipped_tasks) else \
        " ".join(f"tasks/{t}.yaml" if t in shipped else f"{t}.yaml" for t in b.tasks)
    seeds = [s for s in b.seeds if s is not None]
    seed_opt = f" --seeds {','.join(map(str, seeds))}" if seeds else ""
    root = b.made_in or b.root
    return f"insertionctl run {tasks}{seed_opt} --recipe {b.recipe or 'benchmark'} --out {root}", b.recipe is not None


LEGEND = """\
Success: trials inserted (a multi-step task: whole sequence completed) of those run, with the
Wilson 95% interval. Time: mean over the successful trials. Peak force: mean over the trials
of each trial's peak contact force. Contact force: mean over the trials with contact of the
mean contact force. Spiral and oracle do not depend on the training seed; the lowest seed's
run stands for them. Target (the paper's): learned success >= 97.5% on every seed, and a
learned peak force at most 1/3 of the spiral search's (the last column, seeds pooled).
"""


def markdown(b: Benchmark, report_command: str) -> str:
    made, from_folders = run_command(b)
    how = "recipe as recorded in the runs' recipe.json" if from_folders else \
        "recipe not recorded in the folders, or not the same in all of them (each row's is in the last table); " \
        "the benchmark recipe assumed"
    if b.made_in is not None:
        how += f"; their small files kept in {b.root} by `bench/benchmark.py --records`, one session's rows at a time"
    return (f"# Benchmark\n\nRegenerate this file: `{report_command}`\n\n"
            f"Runs made by: `{made}` ({how})\n\n"
            f"## Learned policy, spiral search and oracle\n\n{results_table(b)}\n{target_lines(b)}\n{LEGEND}\n"
            f"## Held-out error of the network (median abs error: network / predict-the-mean baseline)\n\n"
            f"{validation_table(b)}\n"
            f"## Where the time goes\n\n{time_table(b)}\n{TIME_LEGEND}\n"
            f"## How the learned policy's failures ended\n\n{failures_table(b)}\n{FAILURE_LEGEND}\n"
            f"## Where each row was measured: code and stage wall times\n\n{provenance_table(b)}")


# ------------------------------------------------------------------ figure
def plot(b: Benchmark, out: Path) -> Path:
    """Success (Wilson bars, the 97.5% target), mean time and mean peak force per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seeds = [(seed_label(s), {t: b.learned.get((t, s)) for t in b.tasks}) for s in b.seeds]
    spiral = ("spiral", b.spiral)
    oracle = ("oracle", b.oracle)
    colours = {name: f"C{i}" for i, name in enumerate([n for n, _ in seeds] + ["spiral", "oracle"])}
    panels = [("success (%)", seeds + [spiral]), ("mean time of successes (s)", seeds + [oracle]),
              ("mean peak force (N)", seeds + [spiral, oracle])]
    x = np.arange(len(b.tasks))
    fig, axes = plt.subplots(3, 1, figsize=(max(8.0, 0.3 * len(b.tasks) * (len(seeds) + 2) + 2), 9), sharex=True)
    for ax, (ylabel, series) in zip(axes, panels):
        width = 0.8 / len(series)
        for j, (name, by) in enumerate(series):
            runs = [by.get(t) for t in b.tasks]
            pos = x + (j - (len(series) - 1) / 2) * width
            if ylabel.startswith("success"):
                rate = [100 * r.summary["success_rate"] if r else np.nan for r in runs]
                bars = [success_error_bars(r.summary) if r else (0.0, 0.0) for r in runs]
                ax.bar(pos, rate, width, yerr=np.array(bars).T, capsize=2, color=colours[name], label=name)
            else:
                key = "time_mean_s" if ylabel.startswith("mean time") else "peak_force_mean_n"
                ax.bar(pos, [_float(_get(r, key)) if r else np.nan for r in runs], width, color=colours[name], label=name)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    axes[0].axhline(97.5, color="k", lw=0.8, ls="--", label="target 97.5%")
    for ax in axes:  # above the panel: inside it would hide the bars near 100%
        ax.legend(fontsize=7, ncol=len(seeds) + 3, loc="lower left", bbox_to_anchor=(0.0, 1.0), frameon=False)
    axes[0].set_ylim(0, 110)
    axes[-1].set_xticks(x, b.tasks, rotation=45, ha="right")
    fig.tight_layout()
    return write_figure(Path(out), fig)


def write(b: Benchmark, out: Path, report_command: str) -> list[Path]:
    """DIR/benchmark.md and DIR/benchmark.png."""
    md = Path(out) / "benchmark.md"
    write_atomic(md, markdown(b, report_command).encode())
    return [md, plot(b, Path(out) / "benchmark.png")]
