"""Setpoint generation: how the commanded pose travels to a goal.

The impedance law tracks a setpoint, not the goal itself. The setpoint moves towards the goal
with bounded speed and acceleration (separately for translation and rotation) and slows down
so that it stops on the goal. Bounded acceleration matters: the arm's task-space inertia is
not diagonal, so an abrupt start in z pushes the TCP sideways by a millimetre, which is more
than an insertion clearance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from insertionctl.pose import Pose
from insertionctl.robot.impedance import pose_error


@dataclass(frozen=True)
class MotionLimits:
    speed: float = 0.05  # linear (m/s)
    acceleration: float = 0.5  # linear (m/s^2)
    angular_speed: float = 0.5  # (rad/s)
    angular_acceleration: float = 5.0  # (rad/s^2)


def _axis_velocity(distance_vec: np.ndarray, velocity: np.ndarray, vmax: float, amax: float, dt: float) -> np.ndarray:
    """New velocity vector: head for the goal at up to vmax, able to stop within the distance
    left, changing by at most amax * dt."""
    dist = math.sqrt(float(distance_vec @ distance_vec))
    if dist < 1e-12:
        desired = np.zeros(3)
    else:
        # the speed from which a constant deceleration amax stops exactly at the goal, and
        # never more than the goal in one step
        speed = min(vmax, math.sqrt(2.0 * amax * dist), dist / dt)
        desired = distance_vec * (speed / dist)
    change = desired - velocity
    n = math.sqrt(float(change @ change))
    if n > amax * dt:
        change *= amax * dt / n
    return velocity + change


class SetpointGenerator:
    """Advances a setpoint pose towards a goal, one physics step at a time."""

    def __init__(self, pose: Pose, limits: MotionLimits):
        self.limits = limits
        self.reset(pose)

    def reset(self, pose: Pose) -> None:
        self.pose = pose
        self.goal = pose
        self.twist = np.zeros(6)  # linear (m/s), angular (rad/s), world axes
        self.acceleration = np.zeros(6)  # of the last step (m/s^2, rad/s^2)

    def step(self, dt: float) -> Pose:
        if self.goal is self.pose:
            # parked on the goal: nothing to integrate (the common case, and the hot loop)
            self.acceleration[:] = 0.0
            return self.pose
        lim = self.limits
        e = pose_error(self.goal, self.pose)
        previous = self.twist.copy()
        self.twist[:3] = _axis_velocity(e[:3], self.twist[:3], lim.speed, lim.acceleration, dt)
        self.twist[3:] = _axis_velocity(e[3:], self.twist[3:], lim.angular_speed, lim.angular_acceleration, dt)
        self.acceleration = (self.twist - previous) / dt
        if not self.twist.any() and np.abs(e).max() < 1e-9:
            self.pose = self.goal
        else:
            self.pose = Pose(self.pose.position + self.twist[:3] * dt,
                             pin.exp3(self.twist[3:] * dt) @ self.pose.rotation)
        return self.pose

    @property
    def settled(self) -> bool:
        """True once the setpoint sits on the goal at rest."""
        return self.goal is self.pose
