"""An experiment's page and figure: one row per arm, task, training seed and policy, read from
the arms' run folders (eval summaries, the network's held-out errors, stage times)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from insertionctl.evaluate.benchmark import AXIS_UNITS, read_validation, task_validation
from insertionctl.evaluate.report import _float, num, success_error_bars
from insertionctl.files import BadInput, write_atomic, write_figure
from insertionctl.layout import RunLayout

HELD_OUT_AXES = ("x", "y", "rz")  # the axes the localization error spans


@dataclass(frozen=True)
class Row:
    task: str
    arm: str
    value: object  # the sweep value, None without a sweep
    seed: int
    policy: str
    summary: dict
    validation: dict | None
    build_seconds: float  # the network's own stage times, collect and train (shared by a folder's rows)
    samples: int | None = None  # samples the network trained on (labeled and not), None: not read
    condition: str = ""  # the experiment condition it was evaluated under ("" : the arm's own evaluation)
    eval_seconds: float = 0.0  # this row's evaluation stage


def _stages(folder: Path, pattern: str) -> list[dict]:
    found = []
    for f in folder.glob(pattern):
        try:
            d = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(d, dict):
            found.append(d)
    return found


def _seconds(stages: list[dict]) -> float:
    return sum(float(d.get("seconds", 0.0)) for d in stages if isinstance(d.get("seconds"), (int, float)))


def _build_seconds(folder: Path) -> float:
    return _seconds([d for p in ("collect/stage.json", "collect/*/stage.json", "train/stage.json")
                     for d in _stages(folder, p)])


def _samples(folder: Path) -> int | None:
    counts = [d.get("samples") for p in ("collect/stage.json", "collect/*/stage.json") for d in _stages(folder, p)]
    return sum(counts) if counts and all(isinstance(c, int) for c in counts) else None


def collect_rows(runs, missing: list | None = None) -> list[Row]:
    """[(Arm, RunTarget, policies[, stale policies])] -> their rows. An evaluation not made
    yet, or stale (made from other inputs than the arm's now), is named in `missing` when
    given, else `BadInput` (one line, naming the file), as for one that cannot be read."""
    rows = []
    for arm, target, policies, *rest in runs:
        stale = rest[0] if rest else set()
        v = read_validation(target.folder)
        build, samples = _build_seconds(target.folder), _samples(target.folder)
        for policy in policies:
            stage = RunLayout(target.folder).eval(policy)
            f = stage / "summary.json"
            if missing is not None and (not f.is_file() or policy in stale):
                missing.append(f"{target.folder} {policy}" + (" (stale)" if f.is_file() else ""))
                continue
            try:
                summary = json.loads(f.read_text())
            except (OSError, ValueError) as e:
                raise BadInput(f"{f}: no evaluation summary ({type(e).__name__})") from None
            name, _, condition = policy.partition("@")
            rows.append(Row(target.spec.name, arm.arm, arm.value, target.recipe.train.seed, name, summary,
                            None if v is None else task_validation(v, target.spec.name), build, samples, condition,
                            _seconds(_stages(stage, "stage.json"))))
    return rows


def _held_out(v: dict | None) -> str:
    if v is None:
        return "-"
    d = v.get("delta") or {}
    return " / ".join(num(d.get(a)) for a in HELD_OUT_AXES)


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f}"


def table(rows: list[Row], sweep_label: str) -> str:
    units = " / ".join(f"{a} ({AXIS_UNITS[a]})" for a in HELD_OUT_AXES)
    # the median beside the mean: a trial or two that sit long on the face move a 50-trial mean
    head = ["task", "arm", sweep_label, "samples", "seed", "policy", "evaluated under", "success", "95% CI", "mean time (s)",
            "median time (s)", "peak force mean (N)", f"held-out error, {units}", "network time (min)",
            "evaluation time (s)"]
    unused = {"arm": not any(r.arm for r in rows), "evaluated under": not any(r.condition for r in rows)}
    keep = [i for i, h in enumerate(head) if h and not unused.get(h)]
    lines = ["| " + " | ".join(head[i] for i in keep) + " |", "|" + "---|" * len(keep)]
    for r in rows:
        s = r.summary
        lo, hi = s["success_ci95"]
        cells = [r.task, r.arm, "" if r.value is None else str(r.value), "-" if r.samples is None else str(r.samples),
                 str(r.seed), r.policy, r.condition or "its own task",
                 f"{s['successes']}/{s['trials']}", f"{100 * _float(lo):.0f}-{100 * _float(hi):.0f}%",
                 num(s.get("time_mean_s")), num(s.get("time_median_s")), num(s.get("peak_force_mean_n"), ".1f"),
                 _held_out(r.validation),
                 _minutes(r.build_seconds), f"{r.eval_seconds:.0f}"]
        lines.append("| " + " | ".join(cells[i] for i in keep) + " |")
    return "\n".join(lines) + "\n"


def _wall(rows: list[Row]) -> float:
    """Every network's collect and train time once (a folder's rows share it), and every row's
    evaluation."""
    per_folder = {(r.task, r.arm, repr(r.value), r.seed): r.build_seconds for r in rows}
    return sum(per_folder.values()) + sum(r.eval_seconds for r in rows)


def markdown(exp, rows: list[Row], command: str, missing: list[str] = (), strays: list[Path] = ()) -> str:
    parts = [f"# Experiment: {exp.name}{' (small version)' if exp.small else ''}\n", "```\n" + command + "\n```\n"]
    if exp.description:
        parts.append(" ".join(exp.description.split()) + "\n")
    if exp.paper:
        parts.append("**The paper:** " + " ".join(exp.paper.split()) + "\n")
    parts.append(table(rows, exp.sweep_label))
    parts.append(f"Stage time, summed over every arm: {_minutes(_wall(rows))} min (the stages' own times; a stage "
                 "reused from an earlier run counts its first run). Network time: that row's collection and training, "
                 "which the rows of one network share. Held-out error: the Delta head's median absolute "
                 "error on the network's validation iterations. Samples: what the collection recorded, the network's validation "
                 "iterations included.\n")
    if missing:
        why = " Stale: made from other inputs than the arm's now (an edited recipe or task), so not its " \
            "result." if any(m.endswith(" (stale)") for m in missing) else ""
        parts.append("Not run yet: " + ", ".join(f"`{m}`" for m in missing) + "." + why + "\n")
    if strays:
        parts.append("Not reported: " + ", ".join(f"`{f}`" for f in strays) + f" hold runs of no arm of {exp.source.name} "
                     "(an arm renamed or removed?).\n")
    return "\n".join(parts)


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def plot(exp, rows: list[Row], out: Path) -> Path:
    """Success (with its 95% interval), mean time and mean peak force against the swept value, a
    line per task, arm, policy, condition and seed; without a numeric sweep, a bar per arm and
    condition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = [r.value for r in rows]
    numeric = exp.sweep_field is not None and _numeric(values)

    def under(r: Row) -> str:
        return f"under {r.condition}" if r.condition else ""

    series: dict[tuple, list[Row]] = {}
    for r in rows:
        key = (r.task, r.arm, r.policy, under(r), f"seed {r.seed}") if numeric else (r.task, r.policy, f"seed {r.seed}")
        series.setdefault(key, []).append(r)
    categories = list(dict.fromkeys((r.arm, "" if r.value is None else str(r.value), under(r)) for r in rows))
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(max(7, 1.1 * len(categories)) + 3, 8), sharex=True)
    width = 0.8 / max(1, len(series))
    # more series than the ten default colours would repeat a colour, so take twenty
    colors = plt.cm.tab20.colors if len(series) > 10 else plt.cm.tab10.colors
    for j, (key, rs) in enumerate(series.items()):
        label = " ".join(k for k in key if k)
        color = colors[j % len(colors)]
        line = dict(marker="o", color=color, linestyle="--" if "relation" in key else "-", label=label)
        rate = [100 * r.summary["success_rate"] for r in rs]
        bars = np.array([success_error_bars(r.summary) for r in rs]).T
        times = [_float(r.summary.get("time_mean_s")) for r in rs]
        forces = [_float(r.summary.get("peak_force_mean_n")) for r in rs]
        if numeric:
            x = [float(r.value) for r in rs]
            a1.errorbar(x, rate, yerr=bars, capsize=3, **line)
            a2.plot(x, times, **line)
            a3.plot(x, forces, **line)
        else:
            x = np.array([categories.index((r.arm, "" if r.value is None else str(r.value), under(r))) for r in rs])
            a1.bar(x + j * width, rate, width, yerr=bars, capsize=3, color=color, label=label)
            a2.bar(x + j * width, times, width, color=color, label=label)
            a3.bar(x + j * width, forces, width, color=color, label=label)
    if numeric:
        if max(values) >= 8 * max(min(values), 1e-12):
            a3.set_xscale("log")
            ticks = sorted(set(values))
            a3.set_xticks(ticks, [str(v) for v in ticks])
        a3.set_xlabel(exp.sweep_label)
    else:
        # a long arm name breaks at its first underscore, so neighbouring ticks do not run together
        names = ["\n".join(p if len(p) <= 12 else p.replace("_", "_\n", 1) for p in c if p) or "base"
                 for c in categories]
        a3.set_xticks(np.arange(len(categories)) + width * (len(series) - 1) / 2, names, fontsize=8)
    a1.set_ylabel("success (%)")
    a1.set_ylim(0, 105)
    # beside the plot: inside, it hides bars or the points near 100%
    a1.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    a2.set_ylabel("mean time of successes (s)")
    a3.set_ylabel("mean peak force (N)")
    for a in (a1, a2, a3):
        a.grid(alpha=0.3)
    trials = sorted({r.summary["trials"] for r in rows})
    a1.set_title(f"{exp.name}: trials per point {', '.join(map(str, trials))}", fontsize=9)
    fig.tight_layout()
    return write_figure(out, fig)


def write(exp, rows: list[Row], folder: Path, command: str, missing: list[str] = (),
          strays: list[Path] = ()) -> list[Path]:
    page = folder / f"{exp.name}.md"
    write_atomic(page, markdown(exp, rows, command, missing, strays).encode())
    return [page, plot(exp, rows, folder / f"{exp.name}.png")]
