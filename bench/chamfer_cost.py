"""What entry chamfers cost the simulation: each task built sharp and with its chamfer, side by
side in one run, timed over whole oracle trials (no cameras).

    PYTHONPATH=. python bench/chamfer_cost.py [--tasks hdmi,aux,square_peg] [--trials 5]

Prints per task the static bodies of the board and the median wall seconds per simulated
second, sharp and chamfered, with their ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

from insertionctl.policy.oracle import run_oracle
from insertionctl.sim.cell import SimCell
from insertionctl.spec import load_task, resolve_task


def wall_per_sim_second(spec, trials: int) -> tuple[int, float]:
    with SimCell(spec, cameras=False) as cell:
        run_oracle(cell, trials=1, seed=0)  # warm-up
        ratios = []
        for k in range(trials):
            t0 = time.perf_counter()
            r = run_oracle(cell, trials=1, seed=k)[0]
            ratios.append((time.perf_counter() - t0) / max(r.time_s, 1e-9))
        return len(cell.bodies.board), statistics.median(ratios)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="hdmi,aux,square_peg")
    ap.add_argument("--trials", type=int, default=5)
    args = ap.parse_args()
    print("task | board bodies sharp -> chamfered | wall s per simulated s sharp -> chamfered | ratio")
    for name in args.tasks.split(","):
        spec = load_task(resolve_task(name))
        sharp = dataclasses.replace(spec, socket=dataclasses.replace(spec.socket, chamfer=0.0))
        (n0, t0), (n1, t1) = wall_per_sim_second(sharp, args.trials), wall_per_sim_second(spec, args.trials)
        print(f"{name} | {n0} -> {n1} | {t0:.3f} -> {t1:.3f} | x{t1 / t0:.2f}")


if __name__ == "__main__":
    main()
