"""One iteration of Algorithm 1 on a cell: reset, move through the targets under
impedance control, record pose, both images and the wrench every t_max / P_rc seconds."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from insertionctl.collect.targets import KINDS, IterationPlan
from insertionctl.correction import correction
from insertionctl.pose import Pose
from insertionctl.robot.exceptions import RobotError
from insertionctl.robot.impedance import pose_error
from insertionctl.robot.interface import Cell
from insertionctl.spec.lighting import LightSwitch

REACH_POSITION = 5e-4  # a target counts as reached within this distance (m)
REACH_ANGLE = np.deg2rad(0.3)  # and this angle (rad)


@dataclass
class IterationRecord:
    """The samples of one iteration as columns, or why it was dropped (`unstable`)."""

    family: int
    index: int
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    unstable: str = ""  # reason; the iteration's samples are then discarded
    discarded: int = 0  # samples dropped with an unstable iteration

    @property
    def size(self) -> int:
        return len(self.columns["kind"]) if self.columns else 0


def _reached(cell: Cell, target: Pose) -> bool:
    e = pose_error(target, cell.pose())
    return bool(np.linalg.norm(e[:3]) < REACH_POSITION and np.linalg.norm(e[3:]) < REACH_ANGLE)


def run_iteration(cell: Cell, plan: IterationPlan, limit: int | None = None) -> IterationRecord:
    """Run `plan` on `cell`, at most `limit` samples. Labels are L_final - E with E the
    measured TCP pose at the moment of the record (see `insertionctl.correction`), and
    L_final the one for the plan's grasp."""
    spec = cell.spec
    period = spec.collection.t_max / spec.collection.points_per_move
    final = cell.final_pose if plan.grip is None else cell.final_pose_for(plan.grip)
    rows: list[tuple] = []
    try:
        if plan.obstacles:
            cell.set_obstacles(plan.obstacles)
        cell.reset(plan.start, plan.grip)
        t0 = cell.time
        lights = LightSwitch(cell, plan.lights) if plan.lights else None
        for target, kind, count in zip(plan.targets, plan.kinds, plan.records):
            cell.command(target)
            t_move = cell.time
            taken = 0
            while limit is None or len(rows) < limit:
                if lights is not None:
                    lights.update()
                obs = cell.observe()
                label = np.full(6, np.nan) if kind == "unlabeled" else correction(final, obs.pose)
                rows.append((obs, label, kind, obs.time - t0, cell.grip_drift()))
                taken += 1
                if count and taken == count:
                    break
                cell.advance(period)
                if not count and (cell.time - t_move >= spec.collection.t_max - 1e-9 or _reached(cell, target)):
                    break
    except RobotError as exc:  # a simulation blow-up or a real cell's stop
        return IterationRecord(plan.family, plan.index, unstable=f"{type(exc).__name__}: {exc}", discarded=len(rows) + 1)
    finally:
        if plan.lights:
            cell.set_lighting(None)
        if plan.obstacles:
            cell.set_obstacles(())
    return IterationRecord(plan.family, plan.index, record_columns(rows, plan.index))


def record_columns(rows: list[tuple], index: int) -> dict[str, np.ndarray]:
    """The dataset columns of one iteration's rows of (observation, label, kind, time, grip drift)."""
    obs = [r[0] for r in rows]
    return {
        "left": np.stack([o.left for o in obs]).astype(np.uint8),
        "right": np.stack([o.right for o in obs]).astype(np.uint8),
        "force": np.array([o.wrench.force for o in obs], dtype=np.float32),
        "moment": np.array([o.wrench.moment for o in obs], dtype=np.float32),
        "pose": np.array([np.r_[o.pose.position, o.pose.quaternion] for o in obs], dtype=np.float64),
        "label": np.array([r[1] for r in rows], dtype=np.float64),
        "kind": np.array([KINDS.index(r[2]) for r in rows], dtype=np.uint8),
        "iteration": np.full(len(rows), index, dtype=np.int32),
        "time": np.array([r[3] for r in rows], dtype=np.float64),
        "grip_drift": np.array([r[4] for r in rows], dtype=np.float32),
    }
