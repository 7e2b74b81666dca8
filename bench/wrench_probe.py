"""Does the network's wrench input move its answers on a plug pressed on the socket? Replays
trials of a learned evaluation (as bench/trace.py does) and asks the network about every
pressed step three times: with the wrench the sensor read, with no wrench, and with the force only.

    PYTHONPATH=. python bench/wrench_probe.py RUN/seedS --trials 12,30 [--task F]

--task replays the trials under another task file (other `execution` settings), as
bench/trace.py's --task does.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.trace import CONTACT_N, Tracer  # noqa: E402
from insertionctl.backend import SimConfig, open_cell  # noqa: E402
from insertionctl.evaluate.runner import build_policy  # noqa: E402
from insertionctl.evaluate.trials import run_trial, trial_grip  # noqa: E402
from insertionctl.policy.learned import LearnedModel  # noqa: E402
from insertionctl.robot.interface import Wrench  # noqa: E402
from insertionctl.spec.loader import load_task  # noqa: E402
from insertionctl.spec.registry import resolve_task  # noqa: E402

INPUTS = ("measured", "no wrench", "force only")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="run folder: train/ and eval/delta/ inside")
    ap.add_argument("--trials", required=True, help="trial numbers, e.g. 12,30")
    ap.add_argument("--task", help="task name or file (default: the evaluation's task, by name)")
    args = ap.parse_args()
    meta = json.loads((args.run / "eval" / "delta" / "eval.json").read_text())
    model = LearnedModel(args.run / "train")
    answers: list[tuple[np.ndarray, ...]] = []

    def ask(obs):  # the policy follows the measured answer; the other two are only recorded
        zero = np.zeros(3)
        out = (model.delta(obs), model.delta(replace(obs, wrench=Wrench(zero, zero))),
               model.delta(replace(obs, wrench=Wrench(obs.wrench.force, zero))))
        answers.append(out)
        return out[0]

    spec = load_task(resolve_task(args.task or meta["task"]))
    with open_cell(spec, SimConfig(cameras=model.camera_config()), cameras=True) as cell:
        for trial in (int(t) for t in args.trials.split(",")):
            answers.clear()
            policy = build_policy("delta", cell, model, bounded=meta.get("bounded", False))
            policy.corrector = tracer = Tracer(cell, ask)
            result = run_trial(cell, policy, trial, meta["seed"], trial_grip(cell, meta["seed"], trial))
            pressed = [(row["true"], out) for row, out in zip(tracer.rows, answers) if row["force_n"] > CONTACT_N]
            print(f"# trial {trial}: {'success' if result.success else 'failure'}, {len(pressed)} pressed steps")
            for i, name in enumerate(INPUTS):
                err = np.abs(np.array([out[i] - true for true, out in pressed]))
                if len(err):
                    print(f"  {name:>10}: median |x| {1e3 * np.median(err[:, 0]):.2f} mm, |y| {1e3 * np.median(err[:, 1]):.2f} mm, "
                          f"|yaw| {math.degrees(np.median(err[:, 5])):.2f} deg")


if __name__ == "__main__":
    main()
