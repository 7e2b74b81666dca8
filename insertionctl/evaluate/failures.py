"""Where failed trials ended: above the socket, on its face, or part-way down the hole, and
how far off in position and yaw. A success rate says how often a policy fails; this says how,
which is what points at a cause (a precision limit leaves pins on the face beside the hole, a
wedging law leaves them part-way down, a runaway leaves the region)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from insertionctl.evaluate.report import num
from insertionctl.evaluate.trials import read_trials

ENTRY_BAND = 1e-3  # m: tips this far below the face are on it still (in a chamfer's depth and then some)
TILT_BAND = 2e-3  # m: and this far above it (a plug tilted on the face, a shell's rim on a post)
MODES = ("above the face", "on the face", "part-way down", "a later step", "left region", "sim error")


def _resolved(resolved_spec: Path) -> dict | None:
    try:
        return json.loads(Path(resolved_spec).read_text())
    except (OSError, ValueError):
        return None


def hole_depth(resolved_spec: Path) -> float | None:
    """The deepest hole of the socket (m), from a run's resolved_spec.json; None if unreadable."""
    try:
        return max(float(h["depth"]) for h in _resolved(resolved_spec)["socket"]["holes"])
    except (KeyError, TypeError, ValueError):
        return None


def nominal_grasp_yaw(resolved_spec: Path) -> float | None:
    """The nominal grasp's yaw in the fingers (rad), from a run's resolved_spec.json."""
    try:
        return float(_resolved(resolved_spec)["grasp"]["angle"][2])
    except (KeyError, TypeError, ValueError, IndexError):
        return None


def mode_of(row: dict, depth: float) -> str:
    """A failed trial's end state. `insertion_error_mm` is how far the tips stand above full
    insertion, so a tip resting on the face stands about the hole's depth above it."""
    error = row.get("error") or ""
    if error.startswith("LeftRegion"):
        return "left region"
    if error:
        return "sim error"
    if row.get("steps_done", 0) >= 1:  # a multi-step trial inserted, then a turn or a later insert failed
        return "a later step"
    above = float(row.get("insertion_error_mm", float("nan"))) * 1e-3
    if not np.isfinite(above) or above > depth + TILT_BAND:
        return "above the face"
    return "on the face" if above >= depth - ENTRY_BAND else "part-way down"


def grasp_yaw_split(rows: list[dict], nominal_yaw: float) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """(failures, trials) among the trials whose grasp was turned below the nominal grasp's yaw,
    and among those turned above it; None without start grasps. A network that never learnt to
    read the plug in the fingers (all its data from one grasp) leaves a fresh grasp's yaw
    uncorrected, and its failures then gather on one side."""
    turned = [(r, r["start_grip"][5] - nominal_yaw) for r in rows if r.get("start_grip")]
    if not turned:
        return None
    return tuple((sum(not r.get("success") for r, t in turned if side * t > 0), sum(side * t > 0 for _, t in turned))
                 for side in (-1, 1))


def summarize(rows: list[dict], depth: float, nominal_yaw: float | None = None) -> dict:
    """Counts per mode, the median end offset (mm) and |yaw| (deg) of the failures, and with the
    nominal grasp's yaw (rad) the failures on either side of it (`grasp_yaw_split`)."""
    failed = [r for r in rows if not r.get("success")]
    counts = {m: 0 for m in MODES}
    for r in failed:
        counts[mode_of(r, depth)] += 1

    def median(key, f=lambda v: v):
        values = [f(float(r[key])) for r in failed if r.get(key) is not None and np.isfinite(float(r[key]))]
        return float(np.median(values)) if values else float("nan")

    return {"trials": len(rows), "failures": len(failed), "modes": counts,
            "lateral_mm": median("lateral_error_mm"), "yaw_deg": median("yaw_error_deg", abs),
            "grasp_yaw": None if nominal_yaw is None else grasp_yaw_split(rows, nominal_yaw)}


def run_failures(eval_folder: Path) -> dict | None:
    """`summarize` of one eval folder's trials.jsonl; None without trials or a readable spec."""
    spec = Path(eval_folder) / "resolved_spec.json"
    depth = hole_depth(spec)
    rows = read_trials(Path(eval_folder) / "trials.jsonl")
    if depth is None or not rows:
        return None
    return summarize(rows, depth, nominal_grasp_yaw(spec))


def table(rows: list[tuple[str, str, dict | None]]) -> str:
    """One line per (task, seed label, `summarize` or None)."""
    head = ["task", "seed", "failures", *MODES, "median end offset (mm)", "median end yaw error (deg)",
            "failed, grasp turned - / +"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for task, seed, s in rows:
        if s is None:
            cells = ["-"] * (len(head) - 2)
        else:
            split = s.get("grasp_yaw")
            cells = [f"{s['failures']}/{s['trials']}", *(str(s["modes"][m]) for m in MODES),
                     num(s["lateral_mm"]), num(s["yaw_deg"], ".1f"),
                     "-" if split is None else " / ".join(f"{f}/{n}" for f, n in split)]
        lines.append("| " + " | ".join([task, seed, *cells]) + " |")
    return "\n".join(lines) + "\n"
