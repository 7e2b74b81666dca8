"""The paper's test procedure: N consecutive trials of Algorithm 2 from random targets.

Target T = L_final (as the plug is really held) plus a localization error drawn uniformly
from B_xy x B_theta x B_z; the pin tips start b_z + 2 mm above the board, +- b_z. The grasp:
- `fresh` (the default): each trial draws its own grasp from the spec's grasp noise, from its
  own seed. A run of N trials then covers N grasps; with `carry` one draw serves the whole
  run, so its success rate says how one grasp went (docs/decisions/0009-fresh-grasp-per-trial.md).
- `carry`: the paper's protocol. The plug is not re-seated between trials; each starts with the
  grip the previous one left, so slip accumulates (`regrasp_on_failure` re-grasps after a
  failure). Where the plug does not slip, that is one grasp for the whole run.
Time is counted from the moment the residual policy starts at T, as the paper subtracts the
reaching time.
Success: the pin tips end less than `success_tolerance` above full insertion (ground truth).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from insertionctl.files import dumps_json
from insertionctl.policy.region import LeftRegion
from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.robot.exceptions import RobotError
from insertionctl.robot.interface import Cell
from insertionctl.spec.grip import Grip, sample_grip
from insertionctl.spec.board_motion import BoardMover, board_move_for
from insertionctl.spec.lighting import LightSwitch, lights_for
from insertionctl.spec.obstacles import obstacles_for

GRASP_MODES = ("fresh", "carry")
CONTACT_FORCE = 1.0  # N: above this the plug is in contact, for contact duration and mean force
START_CLEARANCE = 0.002  # m: the lowest start has the pin tips this far above the board
TRIAL_VARIATION = 7  # scene-variation draws of trial i: lighting_rng / obstacle_rng(seed, TRIAL_VARIATION, i)


@dataclass(frozen=True)
class Trial:
    trial: int
    policy: str
    success: bool
    time_s: float  # residual policy start to finish (or timeout)
    steps: int
    peak_force_n: float
    mean_contact_force_n: float  # mean |F| while in contact (0 if never)
    contact_s: float  # time with |F| above CONTACT_FORCE
    insertion_error_mm: float  # pin tips above full insertion at the end
    lateral_error_mm: float
    start_offset_mm: tuple[float, float, float]  # T - true target, x y z
    start_yaw_deg: float
    grip_drift_mm: float
    finished: bool  # Algorithm 2's own finish flag (z < z_final) was reached
    grip: tuple[float, ...]  # plug-in-TCP grip after the trial: offset x y z (m), angle r p y (rad)
    error: str = ""
    yaw_error_deg: float = float("nan")  # plug about the hole axis at the end, from inserted
    start_grip: tuple[float, ...] = ()  # the grip the trial started with, as `grip`
    board_move: tuple[float, ...] = ()  # evaluation.board_motion's move: shift x, y (mm), turn (deg), start (s)

    def as_dict(self) -> dict:
        d = asdict(self)
        if not self.board_move:  # a still board's row stays as rows were before the option
            d.pop("board_move")
        return d


def trial_rng(seed: int, trial: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(7, trial)))


def true_target(cell: Cell, grip: Grip) -> Pose:
    """The TCP pose that inserts the plug as it is really held (the oracle's L_final); a cell
    that cannot measure the plug (a real one) gives L_final as registered for `grip`."""
    from insertionctl.policy.oracle import oracle_target

    try:
        return oracle_target(cell)
    except RobotError:
        return cell.final_pose_for(grip)


def sample_start(cell: Cell, rng: np.random.Generator) -> tuple[Pose, np.ndarray, float]:
    """T: L_final raised to the start height, plus the uniform localization error."""
    ev = cell.spec.evaluation
    final = cell.final_pose
    dxy = rng.uniform(-ev.b_xy, ev.b_xy, 2)
    dyaw = rng.uniform(-ev.b_theta, ev.b_theta)
    dz = rng.uniform(-ev.b_z, ev.b_z)
    height = cell.spec.socket.insertion_depth + START_CLEARANCE + ev.b_z + dz
    rot = rotation_from_rotvec([0.0, 0.0, dyaw]) @ final.rotation
    return Pose(final.position + np.r_[dxy, height], rot), np.r_[dxy, height], float(dyaw)


def start_trial(cell: Cell, rng: np.random.Generator, grip: Grip) -> tuple[Pose, np.ndarray, float]:
    """Put the TCP at this trial's T holding the plug per `grip` (the lock, if any, at 0).
    Returns T, its offset from where the plug really inserts (m), and its yaw error (rad).
    The first reset, in free space, is what lets the true target account for the grip."""
    cell.reset(cell.approach_pose(0.05), grip)
    start, _, yaw = sample_start(cell, rng)
    offset = start.position - true_target(cell, grip).position
    cell.reset(start, grip)
    return start, offset, yaw


def grip_of(cell: Cell) -> Grip:
    """The grip as the plug now sits in the fingers: inverts `spec.frames.plug_in_tcp`,
    which is TOOL_DOWN * R(angle) * translate(-offset)."""
    from insertionctl.spec.frames import TOOL_DOWN

    # where the grasp holds the plug (changed only by a real slip), not the momentary relative
    # pose: carrying the elastic give under a press into the next trial would ratchet the
    # plug's yaw in the fingers from trial to trial
    rel = cell.held_plug_in_tcp()
    r = TOOL_DOWN.rotation.T @ rel.rotation  # R(angle) = Rz(yaw) Ry(pitch) Rx(roll)
    angle = (math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1.0, min(1.0, r[2, 0]))), math.atan2(r[1, 0], r[0, 0]))
    offset = -rel.rotation.T @ rel.position
    return Grip(tuple(float(v) for v in offset), tuple(float(a) for a in angle))


def run_trial(cell: Cell, policy, trial: int, seed: int, grip: Grip, recorder=None) -> Trial:
    spec = cell.spec
    ev = spec.evaluation
    rng = trial_rng(seed, trial)
    forces: list[float] = []
    start_time = 0.0
    steps = 0
    offset, yaw = np.zeros(3), 0.0
    try:
        place_trial_obstacles(cell, seed, trial)
        start, offset, yaw = start_trial(cell, rng, grip)
        scene = TrialScene(cell, seed, trial)
        policy.start(cell, start)
        start_time = cell.time
        finished, steps = drive(cell, policy, ev.timeout, lambda obs: inserted_far_enough(cell, obs), forces, recorder,
                                scene)
        err = cell.insertion_error()
        peak, mean_contact, contact_s = force_stats(cell, forces)
        return Trial(trial, policy.name, bool(err < ev.success_tolerance), cell.time - start_time, steps, peak,
                     mean_contact, contact_s, err * 1e3, cell.lateral_error() * 1e3,
                     tuple(float(v) * 1e3 for v in offset), math.degrees(yaw),
                     cell.grip_drift() * 1e3, finished, _grip_tuple(grip_of(cell)),
                     yaw_error_deg=math.degrees(cell.yaw_error()), start_grip=_grip_tuple(grip), board_move=scene.record())
    except RobotError as exc:  # a simulation blow-up, a real cell's stop, or leaving the region
        height, lateral, turned = stopped_where(cell, exc)
        return Trial(trial, policy.name, False, cell.time - start_time, steps, float(max(forces, default=0.0)), 0.0, 0.0,
                     height, lateral, tuple(float(v) * 1e3 for v in offset), math.degrees(yaw), float("nan"),
                     False, _grip_tuple(grip), f"{type(exc).__name__}: {exc}", yaw_error_deg=turned,
                     start_grip=_grip_tuple(grip))
    finally:
        clear_trial_variations(cell)


def stopped_where(cell: Cell, exc: RobotError) -> tuple[float, float, float]:
    """Where a trial stopped by `exc` left the plug: height above inserted and distance off the
    hole's axis (mm), and its turn from inserted (deg). Only a stop for leaving the region leaves
    a cell that can say (not a simulation blow-up, nor a real cell's stop); NaN otherwise."""
    if not isinstance(exc, LeftRegion):
        return float("nan"), float("nan"), float("nan")
    try:
        return cell.insertion_error() * 1e3, cell.lateral_error() * 1e3, math.degrees(cell.yaw_error())
    except RobotError:
        return float("nan"), float("nan"), float("nan")


def place_trial_obstacles(cell: Cell, seed: int, trial: int) -> None:
    """Put the task's `evaluation.obstacles` for this trial on the board (none when off)."""
    spec = cell.spec
    if spec.evaluation.obstacles is not None:
        cell.set_obstacles(obstacles_for(spec.evaluation.obstacles, spec.board, spec.socket, seed, TRIAL_VARIATION, trial))


def clear_trial_variations(cell: Cell) -> None:
    """Back to the bare, nominally lit scene, as a trial without variations finds it."""
    ev = cell.spec.evaluation
    if ev.lighting is not None:
        cell.set_lighting(None)
    if ev.obstacles is not None:
        cell.set_obstacles(())
    if ev.board_motion is not None:
        cell.move_board(None)


class TrialScene:
    """What changes in the scene while a trial runs: its light switches and its board's move;
    `update` once per control tick."""

    def __init__(self, cell: Cell, seed: int, trial: int):
        ev = cell.spec.evaluation
        schedule = lights_for(ev.lighting, seed, TRIAL_VARIATION, trial, ev.timeout)
        self.lights = LightSwitch(cell, schedule) if schedule else None
        self.move = board_move_for(ev.board_motion, seed, TRIAL_VARIATION, trial)
        self.board = None if self.move is None else BoardMover(cell, self.move)

    def update(self) -> None:
        if self.lights is not None:
            self.lights.update()
        if self.board is not None:
            self.board.update()

    def record(self) -> tuple[float, ...]:
        """The board's move for the trial's row: shift x, y (mm), turn (deg), start (s); () without."""
        return () if self.move is None else self.move.as_row()


def inserted_far_enough(cell: Cell, obs) -> bool:
    """Algorithm 2's own finish: the TCP is within z_final of z0 (as the robot knows it)."""
    return bool(obs.pose.position[2] - cell.final_pose.position[2] < cell.spec.execution.z_final)


def drive(cell: Cell, policy, timeout: float, done, forces: list[float], recorder=None,
          scene: TrialScene | None = None) -> tuple[bool, int]:
    """Run `policy` one step per `step_period` until `done(obs)` or `timeout` seconds; the wrist
    force is sampled into `forces` at the control rate, and `scene` (lights, a moving board)
    changes as its times come. Returns (done, steps taken)."""
    tick = cell.control_period
    n = max(1, int(round(cell.spec.execution.step_period / tick)))
    start, steps = cell.time, 0
    while cell.time - start < timeout:
        obs = cell.observe(images=policy.needs_images)
        if done(obs):
            return True, steps
        cell.command(policy.next_point(cell, obs))
        for _ in range(n):
            cell.advance(tick)
            forces.append(float(np.linalg.norm(cell.wrench().force)))
            if scene is not None:
                scene.update()
        steps += 1
        if recorder is not None:
            recorder.capture()
    return False, steps


def force_stats(cell: Cell, forces: list[float]) -> tuple[float, float, float]:
    """Peak |F|, mean |F| while in contact (0 if never), and time in contact (s)."""
    f = np.array(forces) if forces else np.zeros(1)
    contact = f > CONTACT_FORCE
    tick = cell.control_period
    return float(f.max()), float(f[contact].mean()) if contact.any() else 0.0, float(contact.sum() * tick)


def _grip_tuple(g: Grip) -> tuple[float, ...]:
    return tuple(float(v) for v in (*g.offset, *g.angle))


def _grip_from(t) -> Grip:
    return Grip(tuple(t[:3]), tuple(t[3:]))


def read_trials(path: Path) -> list[dict]:
    """Trials already in a JSONL file; a torn last line (killed mid-write) is ignored."""
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return rows


def resume_trials(path: Path) -> list[dict]:
    """The whole trials already in `path`, rewritten without a torn tail."""
    rows = read_trials(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(dumps_json(r) + "\n" for r in rows))
    return rows


def episode_path(out: Path, trial: int, success: bool) -> Path:
    return Path(out) / "episodes" / f"trial_{trial:03d}_{'ok' if success else 'fail'}.gif"


def append_trial(path: Path, row: dict) -> None:
    import os

    with open(path, "a", encoding="utf-8") as f:
        f.write(dumps_json(row) + "\n")
        f.flush()
        os.fsync(f.fileno())


def trial_grip(cell: Cell, seed: int, trial: int) -> Grip:
    """Trial `trial`'s own grasp draw (`fresh`); trial 0's is also `carry`'s first grasp."""
    grip = sample_grip(cell.spec, trial_rng(seed, 1_000_000 + trial))
    extra = cell.spec.evaluation.grasp_yaw
    if extra:  # its own stream, so the grasp noise and everything else of the trial stay as without it
        grip = grip.turned(trial_rng(seed, 2_000_000 + trial).uniform(-extra, extra))
    return grip


def run_trials(cell: Cell, policy, trials: int, seed: int, out: Path | None, regrasp_on_failure: bool = False,
               progress=None, record: int = 0, runner=None, grasp: str | None = None) -> list[dict]:
    """`trials` consecutive trials, appended to `out/trials.jsonl` as they finish; an existing
    file is resumed (under `carry` the grip continues from its last trial). `grasp`: `fresh`
    or `carry` (default: the spec's `evaluation.grasp`, see the module docstring). The first
    `record` trials are written as GIFs to `out/episodes/`. `runner` runs one trial (default:
    `run_trial`, one insertion); it returns an object with `success`, `grip` and `as_dict()`."""
    grasp = grasp or cell.spec.evaluation.grasp
    if grasp not in GRASP_MODES:
        raise ValueError(f"grasp: {grasp!r} is not fresh or carry")
    path = None if out is None else Path(out) / "trials.jsonl"
    rows = resume_trials(path) if path is not None else []
    grip = _grip_from(rows[-1]["grip"]) if rows else trial_grip(cell, seed, 0)
    for i in range(len(rows), trials):
        if grasp == "fresh":
            grip = trial_grip(cell, seed, i)
        recorder = None
        if i < record and out is not None and cell.has_cameras:
            from insertionctl.evaluate.recording import EpisodeRecorder

            recorder = EpisodeRecorder(cell)
        t = (runner or run_trial)(cell, policy, i, seed, grip, recorder)
        if recorder is not None:
            recorder.save(episode_path(out, i, t.success), cell.spec.execution.step_period)
        row = t.as_dict()
        rows.append(row)
        if path is not None:
            append_trial(path, row)
        grip = _grip_from(t.grip)
        if regrasp_on_failure and not t.success:
            grip = sample_grip(cell.spec, trial_rng(seed, 10_000 + i))
        if progress is not None:
            progress(t)
    return rows[:trials]
