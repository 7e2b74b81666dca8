"""Summaries, Markdown tables and plots of evaluation runs (one run = one task x one policy)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from insertionctl.evaluate.metrics import wilson_interval
from insertionctl.files import BadInput, write_atomic, write_figure, write_json


def summarize_trials(rows: list[dict]) -> dict:
    n = len(rows)
    ok = [r for r in rows if r["success"]]
    lo, hi = wilson_interval(len(ok), n)

    def stat(values, f):
        values = [v for v in values if v is not None and np.isfinite(v)]
        return float(f(values)) if values else float("nan")

    return {
        "trials": n,
        "successes": len(ok),
        "success_rate": len(ok) / n if n else 0.0,
        "success_ci95": [lo, hi],
        "time_mean_s": stat([r["time_s"] for r in ok], np.mean),
        "time_median_s": stat([r["time_s"] for r in ok], np.median),
        "peak_force_mean_n": stat([r["peak_force_n"] for r in rows], np.mean),
        "peak_force_median_n": stat([r["peak_force_n"] for r in rows], np.median),
        "peak_force_max_n": stat([r["peak_force_n"] for r in rows], np.max),
        # the oracle's trials carry no contact statistics
        "mean_contact_force_n": stat([r["mean_contact_force_n"] for r in rows if r.get("contact_s", 0) > 0], np.mean),
        "contact_mean_s": stat([r.get("contact_s") for r in rows], np.mean),
        "grip_drift_max_mm": stat([r.get("grip_drift_mm") for r in rows], np.max),
        # a trial stopped for leaving its localization region is a failure, not a simulator error
        "errors": sum(1 for r in rows if r.get("error") and not r["error"].startswith("LeftRegion")),
        "left_region": sum(1 for r in rows if (r.get("error") or "").startswith("LeftRegion")),
    }


def write_summary(out: Path, meta: dict, rows: list[dict], steps: list[dict] | None = None) -> dict:
    summary = {**meta, **summarize_trials(rows)}
    table = markdown_table([summary])
    if steps is not None:
        summary["steps"] = steps
        table += "\n" + steps_table(steps)
    write_json(Path(out) / "summary.json", summary)
    write_atomic(Path(out) / "table.md", table.encode())
    return summary


def num(value, spec: str = ".2f") -> str:
    """A table cell: `value` formatted, or "-" where there is no number (None as read back from
    strict JSON, or NaN, e.g. the mean time of a run without a success)."""
    if value is None or (isinstance(value, (float, np.floating)) and not np.isfinite(value)):
        return "-"
    return format(value, spec)


def _float(value) -> float:
    """A summary value for plotting: None (no number) as NaN, which matplotlib leaves out."""
    return float("nan") if value is None else float(value)


def steps_table(steps: list[dict]) -> str:
    """Per-step success of a multi-step run: of the trials that reached the step, how many it won."""
    lines = ["| step | kind | succeeded / reached | median time (s) | lock error median / max (deg) |",
             "|---|---|---|---|---|"]
    for s in steps:
        lock = (f"{num(s['lock_error_median_deg'], '.1f')} / {num(s['lock_error_max_deg'], '.1f')}"
                if "lock_error_median_deg" in s else "")
        lines.append(f"| {s['step']} | {s['kind']} | {s['successes']}/{s['attempted']} | {num(s['time_median_s'])} | {lock} |")
    return "\n".join(lines) + "\n"


def policy_label(summary: dict) -> str:
    """The policy as tables and plots name it: a bounded run apart from the same policy
    unbounded, and runs under scene variations apart from plain ones."""
    notes = ["bounded"] if summary.get("bounded") else []
    notes += summary.get("conditions") or []
    if summary.get("data_conditions"):
        notes.append("data with " + " and ".join(summary["data_conditions"]))
    return summary["policy"] + (f" ({', '.join(notes)})" if notes else "")


def markdown_table(summaries: list[dict]) -> str:
    head = ("| task | policy | success | 95% CI | mean time (s) | median time (s) | peak force mean / max (N) | "
            "contact (s) | sim errors | left region |\n|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for s in sorted(summaries, key=lambda s: (s["task"], policy_label(s))):
        lo, hi = s["success_ci95"]
        policy = policy_label(s)
        lines.append(f"| {s['task']} | {policy} | {s['successes']}/{s['trials']} ({100 * s['success_rate']:.1f}%) | "
                     f"{100 * lo:.1f}-{100 * hi:.1f}% | {num(s.get('time_mean_s'))} | {num(s.get('time_median_s'))} | "
                     f"{num(s.get('peak_force_mean_n'), '.1f')} / {num(s.get('peak_force_max_n'), '.1f')} | "
                     f"{num(s.get('contact_mean_s'))} | {s.get('errors', '-')} | {s.get('left_region', '-')} |")
    return head + "\n".join(lines) + "\n"


SUMMARY_KEYS = ("task", "policy", "successes", "trials", "success_rate", "success_ci95")  # what the table needs


def load_runs(paths: list[Path]) -> list[dict]:
    """summary.json of each run folder (or of every run folder below a given folder);
    FileNotFoundError or `files.BadInput`, one line naming the file, if one is not."""
    return [summary for _, summary in find_summaries(paths)]


def find_summaries(paths: list[Path]) -> list[tuple[Path, dict]]:
    """`load_runs` with each summary's file beside it: where a run lies says what `load_runs`
    alone cannot (the training seed of a benchmark run, its train/ folder)."""
    found = []
    for p in paths:
        p = Path(p)
        files = [p / "summary.json"] if (p / "summary.json").is_file() else sorted(p.rglob("summary.json"))
        if not files:
            raise FileNotFoundError(f"{p}: no summary.json (not an eval run folder)")
        found.extend((f, read_summary(f)) for f in files)
    return found


def read_summary(f: Path) -> dict:
    try:
        d = json.loads(Path(f).read_text())  # NaN too: summaries written before they became strict JSON
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        raise BadInput(f"{f}: not an eval summary ({' '.join(str(exc).split())})") from None
    missing = [k for k in SUMMARY_KEYS if k not in d] if isinstance(d, dict) else ["an object"]
    if missing:
        raise BadInput(f"{f}: not an eval summary (no {', '.join(missing)})")
    return d


def success_error_bars(summary: dict) -> tuple[float, float]:
    """How far the 95% interval reaches below and above the success rate, in percent points.
    Never negative (matplotlib refuses that): at 0% or 100% the Wilson bound and the rate
    differ by rounding only, either way."""
    rate, (lo, hi) = summary["success_rate"], summary["success_ci95"]
    return max(0.0, 100 * (rate - lo)), max(0.0, 100 * (hi - rate))


def plot_runs(summaries: list[dict], out: Path) -> Path:
    """Success rate (with 95% CI) and mean time per task, bars grouped by policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({s["task"] for s in summaries})
    policies = sorted({policy_label(s) for s in summaries})
    width = 0.8 / max(1, len(policies))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(max(6, 1.6 * len(tasks) * max(1, len(policies)) / 2), 6), sharex=True)
    x = np.arange(len(tasks))
    for j, pol in enumerate(policies):
        by = {s["task"]: s for s in summaries if policy_label(s) == pol}
        rate = [100 * by[t]["success_rate"] if t in by else np.nan for t in tasks]
        bars = [success_error_bars(by[t]) if t in by else (0.0, 0.0) for t in tasks]
        lo, hi = [b[0] for b in bars], [b[1] for b in bars]
        tm = [_float(by[t].get("time_mean_s")) if t in by else np.nan for t in tasks]
        a1.bar(x + j * width, rate, width, yerr=[lo, hi], capsize=3, label=pol)
        a2.bar(x + j * width, tm, width, label=pol)
    a1.set_ylabel("success (%)")
    a1.set_ylim(0, 105)
    a1.legend(fontsize=8, ncol=len(policies), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    a2.set_ylabel("mean time of successes (s)")
    a2.set_xticks(x + width * (len(policies) - 1) / 2, tasks)
    for a in (a1, a2):
        a.grid(axis="y", alpha=0.3)
    n = sorted({s["trials"] for s in summaries})
    a2.set_title(f"trials per bar: {', '.join(map(str, n))}", fontsize=8)
    fig.tight_layout()
    return write_figure(Path(out), fig)
