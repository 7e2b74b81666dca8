"""How much of the hole each wrist camera sees past the distractor boxes, trial by trial.

    PYTHONPATH=. python bench/obstacle_occlusion.py --task bench/tasks/obstacles/square_peg.yaml
        [--trials 50] [--seed 0] [--out FILE.md] [LABEL=EVAL_DIR ...]

For each evaluation trial, the same boxes, grasp and start as `insertionctl eval` draws (trial
seed and index), then rays from each camera's eye to points around the hole's rim, at the
trial's start pose and at a pose 5 mm above the true target (where the last corrections are
read). A ray that meets a box is a hidden rim point. Beside it, the share of each view's
pixels the boxes change at the start pose (the frame rendered with and without them). Each
LABEL=EVAL_DIR puts every trial's outcome in that evaluation's trials.jsonl beside it, so
hidden rims can be set against failures.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np
import pybullet as pb

from insertionctl.evaluate.trials import (
    TRIAL_VARIATION, start_trial, trial_grip, trial_rng, true_target,
)
from insertionctl.geometry.outline import hole_outline, transform
from insertionctl.pose import Pose
from insertionctl.robot.camera_rig import camera_poses_in_tcp
from insertionctl.sim.cell import SimCell
from insertionctl.spec import load_task
from insertionctl.spec.frames import board_in_world, socket_in_world
from insertionctl.spec.obstacles import obstacles_for

RIM_POINTS = 24
ABOVE_FACE = 0.0005  # m: rim points just above the board, so a ray does not graze its top face


def rim_points(spec) -> np.ndarray:
    """(N, 3) world points spaced evenly along each hole's outline, just above the board."""
    frame = socket_in_world(spec.board, spec.socket)
    points = []
    for hole in spec.socket.holes:
        outline = transform(hole_outline(hole.profile), hole.offset, hole.yaw)
        edges = np.roll(outline, -1, axis=0) - outline
        along = np.r_[0.0, np.cumsum(np.linalg.norm(edges, axis=1))]
        for s in np.linspace(0.0, along[-1], RIM_POINTS // len(spec.socket.holes), endpoint=False):
            k = int(np.searchsorted(along, s, side="right")) - 1
            p = outline[k] + edges[k] * (s - along[k]) / (along[k + 1] - along[k])
            points.append(frame.transform_point(np.r_[p, ABOVE_FACE]))
    return np.array(points)


def hidden_fraction(client: int, eyes: list[np.ndarray], rim: np.ndarray) -> list[float]:
    """Per eye, the fraction of rim points whose ray from the eye meets a box in `client`."""
    out = []
    for eye in eyes:
        hits = pb.rayTestBatch([eye.tolist()] * len(rim), rim.tolist(), physicsClientId=client)
        out.append(float(np.mean([h[0] >= 0 for h in hits])))
    return out


def boxes_client(spec, boxes) -> int:
    """A bare client holding only the trial's boxes, placed as the cell places them."""
    client = pb.connect(pb.DIRECT)
    board = board_in_world(spec.board)
    for o in boxes:
        pose = board @ Pose.from_xyz_rpy((o.center[0], o.center[1], o.size[2] / 2), (0.0, 0.0, o.yaw))
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in o.size], physicsClientId=client)
        pb.createMultiBody(0.0, shape, basePosition=pose.position.tolist(), baseOrientation=pose.quaternion.tolist(),
                           physicsClientId=client)
    return client


def outcomes(folder: Path) -> dict[int, bool]:
    rows = [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines() if line.strip()]
    return {r["trial"]: bool(r["success"]) for r in rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", required=True)
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="the evaluation's seed")
    ap.add_argument("evals", nargs="*", help="LABEL=FOLDER of an evaluation of this task (its trials.jsonl)")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    spec = load_task(a.task)
    if spec.evaluation.obstacles is None:
        raise SystemExit(f"{a.task}: evaluation.obstacles is off; nothing hides the hole")
    evals = [tuple(e.split("=", 1)) for e in a.evals]
    if any(len(e) != 2 for e in evals):
        raise SystemExit("give each evaluation as LABEL=FOLDER")
    results = {label: outcomes(Path(folder)) for label, folder in evals}
    rim = rim_points(spec)
    lines = ["| trial | boxes | rim hidden at start: left / right | rim hidden 5 mm above: left / right | "
             "box pixels at start: left / right | "
             + " | ".join(label for label, _ in evals) + " |",
             "|---|---|---|---|---|" + "---|" * len(evals)]
    hidden, pixels = [], []
    cell = SimCell(spec)
    eyes_tcp, _, _ = camera_poses_in_tcp(cell.cfg.cameras)
    try:
        for i in range(a.trials):
            grip = trial_grip(cell, a.seed, i)
            # the draw `evaluate.trials.place_trial_obstacles` makes for this trial
            boxes = obstacles_for(spec.evaluation.obstacles, spec.board, spec.socket, a.seed, TRIAL_VARIATION, i)
            cell.set_obstacles(boxes)
            start, _, _ = start_trial(cell, trial_rng(a.seed, i), grip)
            near = true_target(cell, grip)
            near = Pose(near.position + np.r_[0.0, 0.0, 0.005], near.rotation)
            client = boxes_client(spec, boxes)
            try:
                at_start = hidden_fraction(client, [start.transform_point(e) for e in eyes_tcp], rim)
                above = hidden_fraction(client, [near.transform_point(e) for e in eyes_tcp], rim)
            finally:
                pb.disconnect(client)
            with_boxes = cell.render(start)
            cell.set_obstacles(())
            changed = [float(np.mean(np.any(w != b, axis=2))) for w, b in zip(with_boxes, cell.render(start))]
            hidden.append(max(at_start + above) > 0.0)
            pixels.append(max(changed))
            marks = ["ok" if results[label].get(i) else "**fail**" if i in results[label] else "-" for label, _ in evals]
            row = (f"| {i} | {len(boxes)} | {at_start[0]:.2f} / {at_start[1]:.2f} | {above[0]:.2f} / {above[1]:.2f} | "
                   f"{changed[0]:.2f} / {changed[1]:.2f} | "
                   + " | ".join(marks) + " |")
            print(row, flush=True)
            lines.append(row)
    finally:
        cell.close()
    summary = [f"Trials with any rim point hidden, at either pose: {sum(hidden)} of {len(hidden)}."]
    for label, _ in evals:
        failed = [i for i in range(len(pixels)) if i in results[label] and not results[label][i]]
        passed = [i for i in range(len(pixels)) if results[label].get(i)]
        summary.append(f"{label}: {len(failed)} failures, {sum(hidden[i] for i in failed)} of them with a hidden rim; "
                       f"median box pixels (the larger view) {_median(pixels, failed)} in failures, "
                       f"{_median(pixels, passed)} in successes.")
    print("\n".join(summary))
    if a.out:
        command = "PYTHONPATH=. python bench/obstacle_occlusion.py " + shlex.join(sys.argv[1:])
        a.out.write_text(f"# The hole and the boxes in view, trial by trial\n\nRegenerate: `{command}`\n\n"
                         + "\n".join(lines) + "\n\n" + "\n\n".join(summary) + "\n")


def _median(values: list[float], rows: list[int]) -> str:
    return f"{np.median([values[i] for i in rows]):.2f}" if rows else "-"


if __name__ == "__main__":
    main()
