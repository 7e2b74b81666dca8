"""Multi-step sequences (the paper's key and lock): insert, then turn, then turn back.

Each step has a goal image pair, captured once per task in the cell at the step's goal state
(`capture_goals`), as the paper pre-saves one image per step and camera. The insert step is
Algorithm 2 with the task's residual policy toward the first goal, finished by Algorithm 2's own
z criterion. A rotate step turns the key about its axis at `turn_rate` under the impedance
controller and ends when the similarity of the current pair to the step's goal pair reaches
`similarity_threshold` (the switch to the next step); it fails once it has turned
`turn_overshoot` past its nominal angle without getting there. Ground truth only judges:
a rotate step succeeds when the lock's joint angle is within the step's tolerance of its target.

The wrist cameras turn with the key, and the key and cylinder look the same at any angle, so
what tells the turn apart is the board and table around them: a task whose scene is symmetric
under the turn cannot be switched by images (see tasks/lock_3step.yaml).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from insertionctl.evaluate.trials import (clear_trial_variations, drive, force_stats, grip_of, inserted_far_enough,
                                          place_trial_obstacles, start_trial, TrialScene, trial_rng, _grip_tuple)
from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.robot.exceptions import RobotError
from insertionctl.robot.interface import Cell, Observation
from insertionctl.spec.grip import Grip

PRESS = 0.001  # m: rotate steps command this far below where the insert ended, keeping the key seated
GOAL_SERVO_TOLERANCE = math.radians(0.3)  # the goal demonstration turns the lock to within this
DEMO_CREEP_FROM = math.radians(5.0)  # the goal demonstration creeps over the last this much
DEMO_CREEP_RATE = math.radians(2.0)  # rad/s
STOP_SETTLE = 0.2  # s: after a turn the TCP is held where it is for this long before the next step


# ------------------------------------------------------------------ similarity
def grey_pair(obs: Observation) -> np.ndarray:
    """Both views side by side in grey, as float: what `ncc` compares."""
    return np.concatenate([obs.left, obs.right], axis=1).astype(np.float64).mean(axis=-1)


def ncc(a: np.ndarray, b: np.ndarray) -> float:
    """Normalised cross-correlation in [-1, 1]: blind to brightness and contrast changes."""
    a, b = a - a.mean(), b - b.mean()
    den = math.sqrt(float((a * a).sum() * (b * b).sum()))
    return float((a * b).sum() / den) if den > 0 else 0.0


def ncc_similarity(goal: Observation):
    g = grey_pair(goal)
    return lambda obs: ncc(grey_pair(obs), g)


def feature_similarity(model, goal: Observation):
    """Cosine of the backbone features (the space the contrastive loss shapes)."""
    import torch

    g = model.features(goal)
    return lambda obs: float(torch.nn.functional.cosine_similarity(model.features(obs), g).item())


def make_similarity(kind: str, goal: Observation, model=None):
    if kind == "ncc":
        return ncc_similarity(goal)
    if kind == "features":
        if model is None:
            raise ValueError("similarity 'features' needs a trained network (--checkpoint)")
        return feature_similarity(model, goal)
    raise ValueError(f"unknown similarity {kind!r} (choose ncc or features)")


# ------------------------------------------------------------------ goals
def turn_lock_to(cell: Cell, angle: float, hold: Pose, rate: float, timeout: float = 8.0) -> float:
    """The goal demonstration: turn the TCP about the vertical with the lock's true angle as
    feedback until the lock is at `angle`, and stop there. Returns the lock angle reached."""
    direction = math.copysign(1.0, angle - cell.lock_angle())
    # fast to a few degrees short, stop, then creep: at full speed the commanded pose leads the
    # TCP, and stopping the command at the goal still carries the lock past it
    _servo(cell, angle - direction * DEMO_CREEP_FROM, hold, rate, timeout)
    _servo(cell, angle, cell.pose(), DEMO_CREEP_RATE, timeout)
    return cell.lock_angle()


def _servo(cell: Cell, angle: float, hold: Pose, rate: float, timeout: float) -> None:
    tick = cell.control_period
    pressed = hold.position - np.array([0.0, 0.0, PRESS])
    direction = math.copysign(1.0, angle - cell.lock_angle())
    t_end = cell.time + timeout
    turned = 0.0
    while cell.time < t_end and direction * (angle - cell.lock_angle()) > GOAL_SERVO_TOLERANCE:
        turned += direction * rate * tick
        cell.command(Pose(pressed, rotation_from_rotvec([0.0, 0.0, turned]) @ hold.rotation))
        cell.advance(tick)
    stop_turning(cell)


def stop_turning(cell: Cell, settle: float = STOP_SETTLE) -> None:
    """Hold the TCP where it is now (the commanded pose leads it while turning) and let it settle."""
    cell.command(cell.pose())
    cell.advance(settle)


def goal_observation(cell: Cell) -> Observation:
    """The final-state observation (plug inserted, nominal grasp): the Relation policy's goal
    image pair, captured once per task as the paper pre-saves it."""
    cell.reset(cell.final_pose)
    cell.advance(0.1)
    return cell.observe()


def capture_goals(cell: Cell) -> list[Observation]:
    """One goal observation per step, nominal grasp: the inserted plug, then the lock turned to
    each rotate step's cumulative angle by a ground-truth demonstration (the key pushes the
    cylinder, so the TCP is ahead of the lock by the key's play, as it will be in a trial)."""
    spec = cell.spec
    goals = [goal_observation(cell)]
    hold = cell.pose()
    target = 0.0
    for step in spec.steps[1:]:
        target += step.angle
        turn_lock_to(cell, target, hold, spec.execution.turn_rate)
        goals.append(cell.observe())
    return goals


def save_goals(goals: list[Observation], folder: Path) -> list[Path]:
    """Each step's goal pair as a PNG (left | right), kept with the run's artifacts."""
    from insertionctl.files import write_png

    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"goal_step{i}.png" for i in range(len(goals))]
    for g, path in zip(goals, paths):
        write_png(path, np.concatenate([g.left, g.right], axis=1))
    return paths


# ------------------------------------------------------------------ the turn
class TurnPolicy:
    """A rotate step: turn about the vertical through the TCP at a commanded rate (a third over
    the last `slow_from` of the nominal angle and beyond), holding x, y and a light press. Done
    when the view matches the goal view (similarity >= threshold), or once the similarity,
    having risen above `floor`, falls `drop` below its best: the turn has just passed the goal."""

    needs_images = True

    def __init__(self, angle: float, rate: float, period: float, similarity, threshold: float, overshoot: float,
                 floor: float = 0.8, drop: float = 0.005, slow_from: float = math.radians(15.0), slow: float = 1 / 3):
        self.name = "turn"
        self.angle, self.rate, self.period = angle, rate, period
        self.similarity, self.threshold, self.overshoot = similarity, threshold, overshoot
        self.floor, self.drop, self.slow_from, self.slow = floor, drop, slow_from, slow
        self.best = -1.0
        self.last = float("nan")
        self.outcome = "timeout"

    def start(self, cell, hold: Pose) -> None:
        self.hold = hold
        self.turned = 0.0

    def done(self, obs: Observation) -> bool:
        self.last = self.similarity(obs)
        if self.last >= self.threshold:
            self.outcome = "similar"
            return True
        if self.best >= self.floor and self.last < self.best - self.drop:
            self.outcome = "peak"
            return True
        self.best = max(self.best, self.last)
        if abs(self.turned) >= abs(self.angle) + self.overshoot:
            self.outcome = "overshoot"
            return True
        return False

    def next_point(self, cell, obs: Observation) -> Pose:
        slow = abs(self.turned) >= abs(self.angle) - self.slow_from
        self.turned += math.copysign(self.rate * self.period * (self.slow if slow else 1.0), self.angle)
        pressed = self.hold.position - np.array([0.0, 0.0, PRESS])
        return Pose(pressed, rotation_from_rotvec([0.0, 0.0, self.turned]) @ self.hold.rotation)


# ------------------------------------------------------------------ a trial
@dataclass(frozen=True)
class StepResult:
    step: int
    kind: str
    success: bool
    time_s: float
    peak_force_n: float
    similarity: float  # to this step's goal when the step ended
    similarity_best: float  # the highest it reached during the step
    outcome: str  # insert: finished / timeout; rotate: similar / peak / overshoot / timeout; not_run
    insertion_error_mm: float  # pin tips above full insertion when the step ended
    lock_deg: float  # lock joint angle when the step ended (nan without a lock)
    target_deg: float  # the lock angle this step should reach (nan for an insert)


@dataclass(frozen=True)
class SequenceTrial:
    trial: int
    policy: str
    success: bool  # every step succeeded
    steps_done: int  # steps that succeeded, in order
    time_s: float  # residual policy start to the end of the last step run
    peak_force_n: float
    mean_contact_force_n: float
    contact_s: float
    insertion_error_mm: float
    start_offset_mm: tuple[float, float, float]
    start_yaw_deg: float
    grip_drift_mm: float
    grip: tuple[float, ...]
    step_results: list[dict] = field(default_factory=list)
    error: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def _step_result(cell, i, kind, success, t, forces, similarity, outcome, target, best=float("nan")) -> StepResult:
    lock = math.degrees(cell.lock_angle()) if cell.has_lock else float("nan")
    return StepResult(i, kind, bool(success), t, force_stats(cell, forces)[0], similarity, best, outcome,
                      cell.insertion_error() * 1e3, lock, math.degrees(target) if kind == "rotate" else float("nan"))


class SequenceRunner:
    """Runs one multi-step trial; passed to `run_trials` as its `runner`."""

    def __init__(self, similarities: list):
        self.similarities = similarities  # one per step: observation -> similarity to its goal

    def __call__(self, cell: Cell, policy, trial: int, seed: int, grip: Grip, recorder=None) -> SequenceTrial:
        spec = cell.spec
        ex, ev = spec.execution, spec.evaluation
        rng = trial_rng(seed, trial)
        forces: list[float] = []
        results: list[StepResult] = []
        offset, yaw, start_time = np.zeros(3), 0.0, 0.0
        try:
            place_trial_obstacles(cell, seed, trial)
            start, offset, yaw = start_trial(cell, rng, grip)
            scene = TrialScene(cell, seed, trial)
            policy.start(cell, start)
            start_time = cell.time
            step_forces: list[float] = []
            finished, _ = drive(cell, policy, ev.timeout, lambda obs: inserted_far_enough(cell, obs), step_forces, recorder,
                                scene)
            forces += step_forces
            ok = cell.insertion_error() < ev.success_tolerance
            sim0 = self.similarities[0](cell.observe())
            results.append(_step_result(cell, 0, "insert", ok, cell.time - start_time, step_forces, sim0,
                                        "finished" if finished else "timeout", 0.0))
            target = 0.0
            for i, step in enumerate(spec.steps[1:], start=1):
                target += step.angle
                if not results[-1].success:
                    break
                turn = TurnPolicy(step.angle, ex.turn_rate, ex.step_period, self.similarities[i],
                                  ex.similarity_threshold, ex.turn_overshoot)
                turn.start(cell, cell.pose())
                t0, step_forces = cell.time, []
                drive(cell, turn, ev.timeout, turn.done, step_forces, recorder, scene)
                stop_turning(cell)
                forces += step_forces
                ok = abs(cell.lock_angle() - target) <= step.tolerance
                results.append(_step_result(cell, i, "rotate", ok, cell.time - t0, step_forces, turn.last, turn.outcome,
                                            target, max(turn.best, turn.last)))
            error = ""
        except RobotError as exc:
            error = f"{type(exc).__name__}: {exc}"
        finally:
            clear_trial_variations(cell)
        rows = [asdict(r) for r in results]
        for i in range(len(results), len(spec.steps)):
            rows.append({"step": i, "kind": spec.steps[i].kind, "success": False, "outcome": "not_run"})
        done = len(list(itertools.takewhile(lambda r: r["success"], rows)))
        peak, mean_contact, contact_s = force_stats(cell, forces)
        err = cell.insertion_error() * 1e3 if not error else float("nan")
        return SequenceTrial(trial, policy.name, not error and done == len(spec.steps), done, cell.time - start_time, peak,
                             mean_contact, contact_s, err, tuple(float(v) * 1e3 for v in offset), math.degrees(yaw),
                             cell.grip_drift() * 1e3 if not error else float("nan"),
                             _grip_tuple(grip_of(cell) if not error else grip), rows, error)


def summarize_steps(rows: list[dict], steps) -> list[dict]:
    """Per step: how many trials reached it, and how many it succeeded in."""
    out = []
    for i, step in enumerate(steps):
        cells = [r["step_results"][i] for r in rows if len(r.get("step_results", [])) > i]
        run = [c for c in cells if c.get("outcome") != "not_run"]
        ok = [c for c in run if c["success"]]
        entry = {"step": i, "kind": step.kind, "attempted": len(run), "successes": len(ok),
                 "time_median_s": float(np.median([c["time_s"] for c in ok])) if ok else float("nan")}
        if step.kind == "rotate":
            errs = [abs(c["lock_deg"] - c["target_deg"]) for c in run]
            entry["lock_error_median_deg"] = float(np.median(errs)) if errs else float("nan")
            entry["lock_error_max_deg"] = float(np.max(errs)) if errs else float("nan")
        out.append(entry)
    return out
