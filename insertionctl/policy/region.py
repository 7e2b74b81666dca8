"""Where a residual policy may go: the region the task's localization error allows.

A trial starts above where the robot believes the socket is, and the socket lies within the
task's localization error of that belief (`evaluation.b_xy`, `b_theta`), plus the grasp's
scatter. A correction that would take the plug beyond that region cannot be right, whatever
the network says, and following such corrections is how a closed loop runs away. So the
commanded point is clipped into the region, and a trial whose plug is found outside it anyway
(pushed there) stops as a failure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec, rotvec_from_rotation
from insertionctl.robot.exceptions import RobotError

# beyond the localization error: the grasp's scatter about the plug's axis and what the
# wrist's compliance lets the pins lag behind a command
MARGIN_XY = 0.001  # m
MARGIN_YAW = np.radians(2.0)  # rad
# how far beyond the region the measured pose may be before the trial stops
SLACK_XY = 0.001  # m
SLACK_YAW = np.radians(2.0)  # rad


class LeftRegion(RobotError):
    """The plug is outside the region its localization allows: the trial stops as a failure,
    as a real cell's safety limits would stop it."""


@dataclass(frozen=True)
class Region:
    centre: Pose  # the trial's start: the believed socket pose, at the start height
    half_xy: float  # m, per axis
    half_yaw: float  # rad, about world z
    slack_xy: float = SLACK_XY  # how far past half_xy the measured pose may be before `check` stops the trial
    slack_yaw: float = SLACK_YAW
    name: str = "the localization region"  # what a trial stopped by `check` left, in its error

    @classmethod
    def for_trial(cls, start: Pose, b_xy: float, b_theta: float) -> Region:
        return cls(start, b_xy + MARGIN_XY, b_theta + MARGIN_YAW)

    @classmethod
    def runaway(cls, start: Pose, spec) -> Region | None:
        """The task's `execution.runaway_stop` about `start` (None when off): checked, never clipped to."""
        stop, ev = spec.execution.runaway_stop, spec.evaluation
        if stop is None:
            return None
        free = stop.beyond_yaw is None or spec.socket.turn_is_free()
        half_yaw = np.inf if free else ev.b_theta + (ev.grasp_yaw or 0.0) + stop.beyond_yaw
        return cls(start, ev.b_xy + stop.beyond_xy, half_yaw, 0.0, 0.0,
                   "the localization region and the runaway stop's margin")

    def _offsets(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        dp = pose.position - self.centre.position
        dtheta = rotvec_from_rotation(pose.rotation @ self.centre.rotation.T)
        return dp, dtheta

    def clip(self, pose: Pose) -> Pose:
        """`pose` with its x, y and yaw brought inside the region; height and tilt untouched."""
        dp, dtheta = self._offsets(pose)
        dp[:2] = np.clip(dp[:2], -self.half_xy, self.half_xy)
        dtheta[2] = np.clip(dtheta[2], -self.half_yaw, self.half_yaw)
        return Pose(self.centre.position + dp, rotation_from_rotvec(dtheta) @ self.centre.rotation)

    def check(self, pose: Pose) -> None:
        """Raise `LeftRegion` when `pose` is beyond the region by more than the slack."""
        dp, dtheta = self._offsets(pose)
        out_xy = float(np.max(np.abs(dp[:2]))) - self.half_xy
        out_yaw = abs(float(dtheta[2])) - self.half_yaw
        if out_xy > self.slack_xy or out_yaw > self.slack_yaw:
            raise LeftRegion(f"the plug left {self.name} by {max(out_xy, 0) * 1e3:.1f} mm "
                             f"and {np.degrees(max(out_yaw, 0)):.1f} deg")
