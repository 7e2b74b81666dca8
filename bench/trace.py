"""Replay trials of a learned evaluation step by step: where the plug is, what the network asks
for, and what the right correction was at that moment.

    PYTHONPATH=. python bench/trace.py RUN/seed0 --trials 3,17 [--policy delta] [--every 5]
    PYTHONPATH=. python bench/trace.py RUN/seed0 --failures 10 --summary-only
    PYTHONPATH=. python bench/trace.py RUN/seed0 --task my_usb_c.yaml --eval runs/my_eval --trials 47

RUN/seedS is a run folder (train/ and eval/POLICY/ inside). Each trial is re-run from its own
seed and grasp, so it is the evaluation's trial (the same code and network give the same
outcome, which the script checks against trials.jsonl). Per step it prints the pin tips'
height above the socket face, the plug's offset and yaw from inserted, the wrist force, the
tool's tilt from L_final's, how far the plug has turned in the fingers from its grasp, and the
network's correction beside the true one (what would put the plug, as it now sits in the
fingers, at its inserted pose: with a tilted tool, that includes turning it back, so its x and
y are not the plug's offset). The summary splits the network's error into steps in free space
and steps pressed on the socket.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from insertionctl.backend import SimConfig, open_cell
from insertionctl.correction import correction
from insertionctl.evaluate.runner import build_policy
from insertionctl.evaluate.trials import run_trial, trial_grip
from insertionctl.policy.learned import LearnedModel
from insertionctl.policy.oracle import oracle_target
from insertionctl.pose import rotvec_from_rotation
from insertionctl.spec.loader import load_task
from insertionctl.spec.registry import resolve_task

CONTACT_N = 2.0  # a step counts as pressed on the socket above this wrist force (N)


def _trials_of(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines() if line.strip()]


class Tracer:
    """Wraps a corrector: logs each step's state, the network's answer and the true correction."""

    def __init__(self, cell, corrector):
        self.cell, self.corrector, self.rows = cell, corrector, []

    def __call__(self, obs):
        delta = np.asarray(self.corrector(obs), dtype=float)
        cell = self.cell
        true = correction(oracle_target(cell), obs.pose)
        held = cell.held_plug_in_tcp()
        now = cell.pose().inverse() @ cell.plug_pose()
        turned = float(np.linalg.norm(rotvec_from_rotation((held.inverse() @ now).rotation)))
        rel = cell.plug_in_hole()
        tilt = rotvec_from_rotation(obs.pose.rotation @ cell.final_pose.rotation.T)[:2]
        self.rows.append({
            "t": cell.time, "height_mm": 1e3 * (float(rel.position[2]) - cell.spec.socket.insertion_depth),
            "dx_mm": 1e3 * float(rel.position[0]), "dy_mm": 1e3 * float(rel.position[1]),
            "yaw_deg": math.degrees(cell.yaw_error()), "force_n": float(np.linalg.norm(obs.wrench.force)),
            "tool_tilt_deg": math.degrees(float(np.linalg.norm(tilt))),
            "in_fingers_deg": math.degrees(turned), "pred": delta, "true": true})
        return delta


def trace_trial(cell, model, policy_name: str, seed: int, trial: int, bounded: bool):
    policy = build_policy(policy_name, cell, model, bounded=bounded)
    tracer = Tracer(cell, policy.corrector)
    policy.corrector = tracer
    result = run_trial(cell, policy, trial, seed, trial_grip(cell, seed, trial))
    return result, tracer.rows


def _fmt(v: np.ndarray) -> str:
    return f"{v[0] * 1e3:+6.2f} {v[1] * 1e3:+6.2f} {math.degrees(v[5]):+6.2f}"


def print_rows(rows: list[dict], every: int) -> None:
    print(f"{'t (s)':>6} {'h (mm)':>7} {'dx':>6} {'dy':>6} {'yaw':>6} {'F (N)':>6} {'tilt':>5} {'turn':>5} | "
          f"{'network x, y (mm), yaw (deg)':>22} | {'true':>20}")
    for i, r in enumerate(rows):
        if i % every and i != len(rows) - 1:
            continue
        print(f"{r['t']:6.2f} {r['height_mm']:7.2f} {r['dx_mm']:+6.2f} {r['dy_mm']:+6.2f} {r['yaw_deg']:+6.2f} "
              f"{r['force_n']:6.1f} {r['tool_tilt_deg']:5.2f} {r['in_fingers_deg']:5.1f} | {_fmt(r['pred'])} | {_fmt(r['true'])}")


def error_summary(rows: list[dict]) -> dict[str, tuple[int, float, float, float]]:
    """Median |network - true| in x, y (mm) and yaw (deg), for steps in free space and pressed."""
    out = {}
    for name, pick in (("free", lambda r: r["force_n"] <= CONTACT_N), ("pressed", lambda r: r["force_n"] > CONTACT_N)):
        err = np.array([r["pred"] - r["true"] for r in rows if pick(r)])
        if len(err):
            out[name] = (len(err), float(np.median(np.abs(err[:, 0]))) * 1e3, float(np.median(np.abs(err[:, 1]))) * 1e3,
                         math.degrees(float(np.median(np.abs(err[:, 5])))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="run folder: train/ and eval/POLICY/ inside")
    ap.add_argument("--policy", default="delta")
    ap.add_argument("--task", help="task name or file (default: the evaluation's task, by name)")
    ap.add_argument("--eval", type=Path, help="the evaluation folder to replay (default RUN/eval/POLICY), e.g. one "
                                              "made with `insertionctl eval` and an edited task file, given as --task")
    ap.add_argument("--trials", default="", help="trial numbers, e.g. 3,17")
    ap.add_argument("--failures", type=int, default=0, help="also the first N failed trials of the evaluation")
    ap.add_argument("--successes", type=int, default=0, help="also the first N successful trials")
    ap.add_argument("--every", type=int, default=5, help="print every Nth step")
    ap.add_argument("--summary-only", action="store_true")
    args = ap.parse_args()
    folder = args.eval or args.run / "eval" / args.policy
    rows = _trials_of(folder)
    meta = json.loads((folder / "eval.json").read_text())
    picked = [int(t) for t in args.trials.split(",") if t]
    picked += [r["trial"] for r in rows if not r["success"]][:args.failures]
    picked += [r["trial"] for r in rows if r["success"]][:args.successes]
    spec = load_task(resolve_task(args.task or meta["task"]))
    model = LearnedModel(args.run / "train")
    totals: dict[str, list] = {"free": [], "pressed": []}
    with open_cell(spec, SimConfig(cameras=model.camera_config()), cameras=True) as cell:
        for trial in picked:
            result, steps = trace_trial(cell, model, args.policy, meta["seed"], trial, meta.get("bounded", False))
            kept = rows[trial]["success"] if trial < len(rows) else None
            same = "" if kept is None or kept == result.success else "  (differs from trials.jsonl!)"
            print(f"\n# trial {trial}: {'success' if result.success else 'failure'} in {result.time_s:.2f} s, "
                  f"{result.insertion_error_mm:.2f} mm above inserted, peak {result.peak_force_n:.1f} N{same}")
            if not args.summary_only:
                print_rows(steps, args.every)
            for name, (n, ex, ey, eyaw) in error_summary(steps).items():
                print(f"  network error, {name} ({n} steps): median |x| {ex:.2f} mm, |y| {ey:.2f} mm, |yaw| {eyaw:.2f} deg")
                totals[name].extend(r["pred"] - r["true"] for r in steps if (r["force_n"] > CONTACT_N) == (name == "pressed"))
    print("\n# all traced trials")
    for name, errs in totals.items():
        if errs:
            e = np.abs(np.array(errs))
            print(f"  {name}: {len(e)} steps, median |x| {np.median(e[:, 0]) * 1e3:.2f} mm, |y| {np.median(e[:, 1]) * 1e3:.2f} mm, "
                  f"|yaw| {math.degrees(np.median(e[:, 5])):.2f} deg")


if __name__ == "__main__":
    main()
