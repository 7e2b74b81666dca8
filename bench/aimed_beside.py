"""The face search's proxy on every task: the oracle's residual loop aimed beside the hole.

    PYTHONPATH=. python bench/aimed_beside.py [--tasks a,b] [--clearances 1.5,3] [--yaw-deg 0,2]
                                              [--trials 2] [--radius-mm 0.6]

A network that is accurate but not quite accurate enough converges to a fixed point beside
the hole. This stands in for one: the oracle's true correction, aimed `k` clearances off
along the diagonal of x and y (and `yaw` deg off about z), with `execution.face_search_mm`
off and then at `--radius-mm`. Prints one markdown row per task and offset: successes, mean
time and mean peak force of each. No network is needed, so it runs on every shipped
single-insert task in minutes (decisions/0031).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from insertionctl.backend import SimConfig, open_cell
from insertionctl.correction import correction
from insertionctl.evaluate.trials import run_trials
from insertionctl.policy.base import ResidualPolicy
from insertionctl.policy.oracle import oracle_target
from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.spec import list_tasks, load_task


def aimed_beside(cell, offset: np.ndarray, yaw: float):
    def corrector(obs):
        t = oracle_target(cell)
        return correction(Pose(t.position + offset, rotation_from_rotvec([0.0, 0.0, yaw]) @ t.rotation), obs.pose)
    return corrector


def run(spec, face_search, k: float, yaw: float, trials: int) -> list[dict]:
    spec = dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, face_search=face_search))
    ex = spec.execution
    offset = k * spec.plug.clearance * np.r_[1.0, 1.0, 0.0] / math.sqrt(2.0)
    with open_cell(spec, SimConfig(), cameras=False) as cell:
        policy = ResidualPolicy("aimed_beside", aimed_beside(cell, offset, yaw), ex.transition_radius / ex.lowering_rate,
                                needs_images=False, corrects_tilt=True)
        return run_trials(cell, policy, trials, 0, None)


def cell_text(rows: list[dict]) -> str:
    ok = sum(r["success"] for r in rows)
    return (f"{ok}/{len(rows)}, {np.mean([r['time_s'] for r in rows]):.2f} s, "
            f"{np.mean([r['peak_force_n'] for r in rows]):.1f} N")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", default=None, help="a,b (default: every shipped single-insert task)")
    ap.add_argument("--clearances", default="1.5,3", help="aim offsets, in clearances along the x-y diagonal")
    ap.add_argument("--yaw-deg", default="0", help="aim errors about z (deg), each with every offset")
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--radius-mm", type=float, default=0.6)
    args = ap.parse_args()
    specs = [load_task(p) for p in list_tasks()] if not args.tasks else \
        [load_task(p) for p in list_tasks() if p.stem in args.tasks.split(",")]
    specs = [s for s in specs if len(s.steps) <= 1]  # the multi-step lock runs its own sequence
    print(f"| task | clearance (mm) | aim offset (mm) | yaw (deg) | search off | search {args.radius_mm} mm |")
    print("|---|---|---|---|---|---|")
    for spec in specs:
        for yaw in (float(v) for v in args.yaw_deg.split(",")):
            for k in (float(v) for v in args.clearances.split(",")):
                off = run(spec, None, k, math.radians(yaw), args.trials)
                on = run(spec, args.radius_mm * 1e-3, k, math.radians(yaw), args.trials)
                print(f"| {spec.name} | {spec.plug.clearance * 1e3:.2f} | {k * spec.plug.clearance * 1e3:.2f} | {yaw:g} "
                      f"| {cell_text(off)} | {cell_text(on)} |", flush=True)


if __name__ == "__main__":
    main()
