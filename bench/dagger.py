"""Data from the policy's own states (DAgger-style), measured before it is built into `run`:
roll a trained network's Delta policy out, label every state where it was asked for a
correction with L_final - E, fine-tune the network on its collection plus those states, and
evaluate the result on the run's own trials.

    PYTHONPATH=. python bench/dagger.py RUN/TASK/seedS [--rollouts 100] [--steps 300]
        [--task FILE] [--out runs/dagger] [--trials 200] [--trial-seed 0]

The label is what backward learning gives any visited pose: the trial's grasp is taken with
the plug inserted, so L_final is known for it, on a real cell as here. The rollouts use trial
seed 100 + the training seed, never the evaluation's. Output in OUT/TASK/seedS: rollouts/
(dataset.h5), train/ (the fine-tuned network) and eval/delta/. Prints the run's evaluation
beside the fine-tuned one, and the network's error over the rollout states, free and pressed.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.contact_step import cells, task_file  # noqa: E402
from insertionctl.backend import SimConfig, open_cell  # noqa: E402
from insertionctl.collect.dataset import open_dataset, write_dataset  # noqa: E402
from insertionctl.collect.episode import IterationRecord, record_columns  # noqa: E402
from insertionctl.correction import correction  # noqa: E402
from insertionctl.evaluate.runner import build_policy  # noqa: E402
from insertionctl.evaluate.trials import run_trial, trial_grip  # noqa: E402
from insertionctl.learn.recipe import resolve_recipe  # noqa: E402
from insertionctl.policy.learned import LearnedModel  # noqa: E402
from insertionctl.spec import load_task  # noqa: E402
from insertionctl.spec.fingerprint import canonical_json  # noqa: E402
from insertionctl.spec.task import with_regrasp  # noqa: E402

PRESSED_N = 2.0  # a state counts as pressed on the socket above this wrist force (N)


class Recorder:
    """Wraps a corrector: keeps each observation it is asked about, labelled L_final - E."""

    def __init__(self, corrector, final):
        self.corrector, self.final, self.rows, self.errors = corrector, final, [], []

    def __call__(self, obs):
        delta = np.asarray(self.corrector(obs), dtype=float)
        label = correction(self.final, obs.pose)
        self.rows.append((obs, label, "low", 0.0, 0.0))
        self.errors.append((float(np.linalg.norm(obs.wrench.force)), delta - label))
        return delta


def roll_out(spec, model: LearnedModel, rollouts: int, seed: int) -> tuple[list[IterationRecord], list, int]:
    """One iteration record per rollout trial, the network's errors, and the rollouts that inserted."""
    records, errors, inserted = [], [], 0
    with open_cell(spec, SimConfig(cameras=model.camera_config()), cameras=True) as cell:
        for trial in range(rollouts):
            grip = trial_grip(cell, seed, trial)
            policy = build_policy("delta", cell, model)
            rec = Recorder(policy.corrector, cell.final_pose_for(grip))
            policy.corrector = rec
            result = run_trial(cell, policy, trial, seed, grip)
            inserted += bool(result.success)
            if rec.rows:
                records.append(IterationRecord(0, trial, record_columns(rec.rows, trial)))
            errors += rec.errors
            print(f"\rrollout {trial + 1}/{rollouts}: {inserted} inserted, {sum(r.size for r in records)} states",
                  end="", flush=True)
    print()
    return records, errors, inserted


def write_rollouts(path: Path, source: Path, records: list[IterationRecord], note: dict) -> None:
    """The rollout states as a dataset of the run's task, with the collection's goal and cameras."""
    ds = open_dataset(source)
    attrs = dict(ds.attrs)
    for key in ("format", "format_version", "kind_names"):
        attrs.pop(key, None)
    n = sum(r.size for r in records)
    attrs.update(counts_json=canonical_json({"high": 0, "low": n, "unlabeled": 0}), unstable_json="[]", discarded=0,
                 complete=True, dagger_json=canonical_json(note))
    g = ds.goal()
    goal = IterationRecord(2, 0, {k: np.asarray(v) for k, v in g.items()}) if g is not None else None
    write_dataset(path, records, attrs, goal)


def error_lines(errors: list) -> list[str]:
    out = []
    for name, pick in (("free", lambda f: f <= PRESSED_N), ("pressed", lambda f: f > PRESSED_N)):
        e = np.abs(np.array([d for f, d in errors if pick(f)]))
        if len(e):
            out.append(f"network error over the rollout states, {name} ({len(e)}): median |x| "
                       f"{np.median(e[:, 0]) * 1e3:.2f} mm, |y| {np.median(e[:, 1]) * 1e3:.2f} mm, "
                       f"|yaw| {math.degrees(np.median(e[:, 5])):.2f} deg")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a run's TASK/seedS folder: collect/ and train/ inside")
    ap.add_argument("--task", help="task file (default: the shipped task or bench/heldout/TASK.yaml)")
    ap.add_argument("--rollouts", type=int, default=100)
    ap.add_argument("--steps", type=int, default=300, help="fine-tuning steps")
    ap.add_argument("--lr", type=float, default=None, help="fine-tuning learning rate (default: the recipe's)")
    ap.add_argument("--threads", type=int, default=None, help="training threads (default: the recipe's)")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--trial-seed", type=int, default=0, help="the evaluation's seed (the run's own is 0)")
    ap.add_argument("--out", type=Path, default=Path("runs/dagger"))
    args = ap.parse_args()
    run = args.run
    resolved = json.loads((run / "collect" / "resolved_spec.json").read_text())
    name = resolved["name"]
    task = Path(args.task) if args.task else task_file(name)
    spec = with_regrasp(load_task(task), resolved["collection"]["regrasp"])
    train_seed = int(json.loads((run / "train" / "recipe.json").read_text())["train"]["seed"])
    out = args.out / name / run.name
    rollouts = out / "rollouts" / "dataset.h5"
    if rollouts.is_file():  # made by an earlier call: only with the same number of rollouts
        made = json.loads(open_dataset(rollouts).attrs["dagger_json"])["rollouts"]
        if made != args.rollouts:
            raise SystemExit(f"{rollouts}: holds {made} rollouts, not {args.rollouts}; give another --out")
    else:
        records, errors, inserted = roll_out(spec, LearnedModel(run / "train"), args.rollouts, 100 + train_seed)
        write_rollouts(rollouts, run / "collect" / "dataset.h5", records,
                       {"from": str(run / "train"), "rollouts": args.rollouts, "trial_seed": 100 + train_seed,
                        "inserted": inserted})
        (out / "rollouts" / "errors.txt").write_text("\n".join(error_lines(errors)) + "\n")
    print((out / "rollouts" / "errors.txt").read_text(), end="")
    recipe = yaml.safe_load(Path(resolve_recipe("benchmark")).read_text())
    recipe["name"] = "dagger_finetune"
    recipe["train"].update(seed=train_seed, steps=args.steps)
    recipe["train"].update({k: v for k, v in (("lr", args.lr), ("threads", args.threads)) if v is not None})
    (out / "recipe.yaml").write_text(yaml.safe_dump(recipe, sort_keys=False))
    py = [sys.executable, "-m", "insertionctl"]
    # `train` resumes a stopped fine-tuning from its checkpoint, and leaves a finished one be
    subprocess.run(py + ["train", "--task", f"{task},{task}", "--dataset", str(run / "collect" / "dataset.h5"),
                         "--dataset", str(rollouts), "--init", str(run / "train"), "--recipe", str(out / "recipe.yaml"),
                         "--out", str(out / "train")], cwd=ROOT, check=True)
    ev = out / "eval" / "delta"
    if not (ev / "summary.json").is_file():
        subprocess.run(py + ["eval", "--task", str(task), "--policy", "delta", "--checkpoint", str(out / "train"),
                             "--trials", str(args.trials), "--seed", str(args.trial_seed), "--workers", "2",
                             "--out", str(ev)], cwd=ROOT, check=True)
    head = "| network | success | time (s) | peak force (N) | failures |"
    print(head + "\n|---|---|---|---|---|")
    for label, folder in (("trained", run / "eval" / "delta"), ("fine-tuned on its own states", ev)):
        if (folder / "summary.json").is_file():
            print("| " + " | ".join([label, *cells(folder)]) + " |")


if __name__ == "__main__":
    main()
