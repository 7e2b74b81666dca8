"""Baselines run through the same trial protocol: oracle, straight down, force-guided spiral."""

from __future__ import annotations

import math

import numpy as np

from insertionctl.correction import correction
from insertionctl.policy.base import ResidualPolicy, floored_step, z_floor
from insertionctl.policy.oracle import oracle_target
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation


def oracle_policy(cell, lowering_step: float) -> ResidualPolicy:
    """Algorithm 2 with the true correction: knows where the hole and the plug really are."""
    return ResidualPolicy("oracle", lambda obs: correction(oracle_target(cell), obs.pose), lowering_step,
                          needs_images=False, corrects_tilt=True)


def straight_policy(lowering_step: float) -> ResidualPolicy:
    """No correction: straight down at T."""
    return ResidualPolicy("straight", lambda obs: np.zeros(6), lowering_step, needs_images=False)


# What of the spiral's law its evaluations are keyed on (pipeline.plan): a change that changes
# its trials changes this, so that cached and recorded spiral rows go stale
SPIRAL_LAW = {"insert": "floored"}


class SpiralPolicy:
    """The classical industrial search: descend at T until the plug touches the board, then
    press lightly and move along an Archimedean spiral until the plug drops into the hole, then
    push straight down. It cannot correct a rotation about the tool axis. Its descents follow
    the learned policies' lowering law, floor included, so that its contact force is not a
    blow on the hole's bottom they never strike.
    """

    name = "spiral"
    needs_images = False

    def __init__(self, lowering_step: float, contact_force: float = 2.0, press_depth: float = 0.0015,
                 pitch: float = 0.0006, speed: float = 0.012, drop: float = 0.0012, period: float = 0.08):
        self.lowering_step = lowering_step
        self.contact_force = contact_force  # N along the tool axis that counts as touching
        self.press_depth = press_depth  # command this far below the contact height: K * d of force
        self.pitch = pitch  # m between spiral turns, about the clearance scale
        self.speed = speed  # m/s along the spiral
        self.drop = drop  # m below the contact height that means "in the hole"
        self.period = period

    def start(self, cell, target: Pose) -> None:
        self.target = target
        self.z_floor = z_floor(cell)
        self.contact_z = None
        self.s = 0.0  # arc length travelled on the spiral
        self.inserting = False

    def _spiral_offset(self) -> np.ndarray:
        # r = b * phi with b = pitch / 2 pi; arc length ~ b phi^2 / 2
        b = self.pitch / (2 * math.pi)
        phi = math.sqrt(2 * self.s / b) if self.s > 0 else 0.0
        return np.array([b * phi * math.cos(phi), b * phi * math.sin(phi), 0.0])

    def next_point(self, cell, obs: Observation) -> Pose:
        p = obs.pose.position
        if self.contact_z is None:
            if abs(obs.wrench.force[2]) > self.contact_force:
                self.contact_z = p[2]
            else:
                return Pose(np.r_[self.target.position[:2], p[2] - self._lowered(p[2])], self.target.rotation)
        if self.inserting or p[2] < self.contact_z - self.drop:
            self.inserting = True
            return Pose(np.r_[p[:2], p[2] - self._lowered(p[2])], self.target.rotation)
        self.s += self.speed * self.period
        xy = self.target.position[:2] + self._spiral_offset()[:2]
        return Pose(np.r_[xy, self.contact_z - self.press_depth], self.target.rotation)

    def _lowered(self, z: float) -> float:
        return floored_step(z, self.z_floor, self.lowering_step)
