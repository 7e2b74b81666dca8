"""The seam between the pipeline and a cell: what collection, evaluation and every policy may
use. The simulated cell (`insertionctl.sim.cell.SimCell`) and a real UR5e implement it; nothing
above it imports a simulator.

- `Robot`: a compliant arm taking Cartesian pose targets, with its wrist sensors.
- `GroundTruth`: the judge. The simulator knows where the plug really is; a real cell knows
  only what its registration and sensors tell it, and answers NaN ("unknown") for the rest.
- `Registration`: L_final, taught for the nominal grasp and for any other grasp.
- `Cell`: all three plus what an episode needs (a reset to a start pose with a given grasp).

The paper's observation is O = (Img, F, M): a stereo pair from the two wrist cameras, and the
wrist force and moment. Poses are the TCP's in the world (robot base) frame, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Protocol, runtime_checkable

import numpy as np

from insertionctl.pose import Pose

if TYPE_CHECKING:
    from insertionctl.spec.grip import Grip
    from insertionctl.spec.task import TaskSpec

UNKNOWN = float("nan")  # what a judge answers for a quantity its cell cannot measure


@dataclass(frozen=True)
class Wrench:
    """Contact force (N) and moment (N m) at the wrist, in the TCP frame, tared."""

    force: np.ndarray
    moment: np.ndarray


@dataclass(frozen=True)
class Observation:
    left: np.ndarray | None  # H x W x 3 uint8, camera on the TCP's +x side (None: cameras off)
    right: np.ndarray | None  # H x W x 3 uint8, camera on the TCP's -x side
    wrench: Wrench
    pose: Pose  # TCP in the world frame
    time: float  # seconds since the episode began


@runtime_checkable
class Robot(Protocol):
    """A compliant arm taking Cartesian pose targets, as in "move robot to T using an impedance
    controller"."""

    @property
    def control_period(self) -> float:
        """Seconds between two setpoint updates of the controller (the finest `advance`)."""

    @property
    def time(self) -> float:
        """Seconds of robot time since the episode began."""

    def observe(self, images: bool = True) -> Observation:
        """Latest sensor readings; images only when asked (rendering costs time)."""

    def command(self, target: Pose) -> None:
        """Set the Cartesian goal; the controller moves towards it at bounded speed."""

    def advance(self, duration: float) -> None:
        """Let `duration` seconds of robot time pass under the current command."""

    def pose(self) -> Pose:
        """Current TCP pose (world frame)."""

    def wrench(self) -> Wrench:
        """Latest tared wrench."""

    def move_to(self, target: Pose, timeout: float = 5.0, tolerance: float = 2e-4, angle_tolerance: float = 2e-3,
                stop: Callable[[Robot], bool] | None = None) -> bool:
        """Blocking free-space move: command `target` and advance until the TCP is within
        tolerance (m, rad), `stop(robot)` says so, or `timeout` s pass. Returns whether it arrived."""

    def close(self) -> None:
        """Release the arm (and its simulator or connection)."""

    def __enter__(self) -> Robot: ...

    def __exit__(self, *exc) -> None: ...


@runtime_checkable
class GroundTruth(Protocol):
    """How far an insertion really got. Each answer is UNKNOWN (NaN) where the cell cannot tell."""

    def insertion_error(self) -> float:
        """Pin tips above their fully inserted height (m, socket z)."""

    def lateral_error(self) -> float:
        """Plug axis from the hole axis in the socket plane (m)."""

    def yaw_error(self) -> float:
        """Plug about the hole axis from its inserted orientation (rad)."""

    def lock_angle(self) -> float:
        """The lock cylinder's angle (rad); ValueError on a task without a lock."""

    def grip_drift(self) -> float:
        """How far the plug has moved in the fingers since it was grasped (m)."""

    def held_plug_in_tcp(self) -> Pose:
        """The plug pose in the TCP frame that the grasp holds (changes only on a slip)."""

    def plug_pose(self) -> Pose:
        """The plug in the world frame, measured (RobotError where it cannot be: the oracle
        policy needs it, so it runs in simulation only)."""

    @property
    def inserted_plug(self) -> Pose:
        """The plug's world pose when fully inserted."""


@runtime_checkable
class Registration(Protocol):
    """L_final: the TCP pose of the finished insertion, taught once for the nominal grasp."""

    @property
    def final_pose(self) -> Pose:
        """L_final under the nominal grasp."""

    def final_pose_for(self, grip: Grip) -> Pose:
        """L_final for a plug held per `grip` (puts the plug where the nominal L_final puts it)."""


@runtime_checkable
class Cell(Robot, GroundTruth, Registration, Protocol):
    """A work cell for one task: what `collect`, `evaluate` and the policies take."""

    @property
    def spec(self) -> TaskSpec:
        """The task this cell is set up for."""

    @property
    def has_cameras(self) -> bool:
        """Whether `observe` can return images."""

    @property
    def has_lock(self) -> bool:
        """Whether the socket has a lock cylinder (multi-step tasks)."""

    def reset(self, tcp: Pose, grip: Grip | None = None, lock_angle: float = 0.0) -> None:
        """Start an episode at `tcp` (free space) with the plug held per `grip` (default: the
        nominal grasp) and the lock at `lock_angle`. A simulator places everything; a real
        cell moves there and takes the grasp and lock as they are."""

    def approach_pose(self, height: float = 0.03) -> Pose:
        """L_final raised by `height` (m) along world z."""

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """The stereo pair now (ValueError where the cell has no cameras)."""

    def set_obstacles(self, obstacles) -> None:
        """Put these distractor boxes (`spec.obstacles.Obstacle`) on the board, replacing any
        before; empty: none. A cell that cannot place them raises RobotError for any."""

    def move_board(self, offset: Pose | None) -> None:
        """Displace the board with its socket by `offset` (a world-frame `Pose`) from its
        nominal place; None: back there. A cell whose board cannot be moved raises RobotError
        for anything but None."""

    def set_lighting(self, light) -> None:
        """Light the scene with `light` (a `spec.lighting.Light`) from now on; None: the
        nominal light. A cell whose light cannot be set raises RobotError for anything else."""

    def overview(self, size: tuple[int, int]) -> np.ndarray | None:
        """A picture of the whole cell (width, height px) for episode GIFs; None where there is none."""
