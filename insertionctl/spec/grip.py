"""How the plug sits in the fingers (a grasp), and L_final for a grasp other than the nominal one.

Pure geometry on the spec: the simulator, a real cell and the collection planner share it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insertionctl.pose import Pose
from insertionctl.spec.frames import plug_in_tcp
from insertionctl.spec.task import TaskSpec


@dataclass(frozen=True)
class Grip:
    """The plug in the fingers for one trial: where it actually is relative to the TCP."""

    offset: tuple[float, float, float]  # TCP in the plug frame (m), lateral x, y and height z
    angle: tuple[float, float, float]  # plug roll, pitch, yaw in the fingers (rad)

    def plug_in_tcp(self) -> Pose:
        return plug_in_tcp(self.offset[2], self.offset[:2], self.angle)

    def turned(self, yaw: float) -> "Grip":
        """The same grip with the plug turned `yaw` (rad) further about its axis in the fingers."""
        return Grip(self.offset, (self.angle[0], self.angle[1], self.angle[2] + yaw))


def nominal_grip(spec: TaskSpec) -> Grip:
    g = spec.grasp
    return Grip((g.offset[0], g.offset[1], g.height), g.angle)


def sample_grip(spec: TaskSpec, rng: np.random.Generator) -> Grip:
    """The nominal grasp plus the spec's per-trial uniform noise."""
    g = spec.grasp
    dp = rng.uniform(-1.0, 1.0, 3) * np.asarray(g.noise_position)
    da = rng.uniform(-1.0, 1.0, 3) * np.asarray(g.noise_angle)
    return Grip((g.offset[0] + dp[0], g.offset[1] + dp[1], g.height + dp[2]), tuple(np.asarray(g.angle) + da))


def final_pose_for(spec: TaskSpec, final_pose: Pose, grip: Grip) -> Pose:
    """L_final registered with the plug held per `grip`: the TCP pose that puts the plug where
    `final_pose` (L_final under the nominal grasp) puts it, so an overridden L_final holds."""
    plug = final_pose @ nominal_grip(spec).plug_in_tcp()
    return plug @ grip.plug_in_tcp().inverse()
