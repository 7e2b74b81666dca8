"""A small spiral search on the socket's face, around where the residual loop stalled
(`execution.face_search_mm`, decisions/0031).

A network whose error sits just above the fit's clearance converges to a fixed point on the
face: pressed, its plug goes no lower, and the correction it asks for is about zero, since it
cannot tell that offset from none. The search takes that fixed point as its centre and walks an
Archimedean spiral out to `radius`, pressed as before (the network still turns the plug), its turns at most twice the clearance
apart, so every point within `radius` passes within a clearance of the plug's axis. Where the
plug drops, it is held there (the network, whose fixed point is beside the hole, would pull it
back out); where the spiral ends without a drop, the network takes over again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insertionctl.pose import Pose

# a press this many steps long that lowers the plug by less than DROP is a stall: long enough
# that a network which is still sliding the plug in finishes on its own
STALL_STEPS = 12
# steps in a row without contact that end a press: unload_every lets a pressed plug's force
# fall below contact_force for one step at a time
RELEASED_STEPS = 2
# the fall that ends a stall: the lowering a pressed plug makes only once it is over the opening
# (a compliant wrist yields less than this to the press itself)
DROP = 0.00025  # m
PITCH_BOUNDS = (0.0001, 0.001)  # m: a clearance below 0.05 mm, or above 0.5 mm, searches at the bound


@dataclass(frozen=True)
class SearchPoint:
    """Where a searching step puts the plug sideways; its rotation is the network's to set."""

    xy: np.ndarray


class FaceSearch:
    """The search's state over one trial: `step` once per residual step above the engaged depth."""

    def __init__(self, radius: float, clearance: float):
        self.radius = float(radius)
        self.pitch = float(np.clip(2.0 * clearance, *PITCH_BOUNDS))
        self.reset()

    def reset(self) -> None:
        self.best_z = math.inf  # the lowest z of the current press
        self.stalled = 0  # pressed steps since it last fell by DROP
        self.centre: Pose | None = None  # set while searching
        self.angle = 0.0  # along the spiral (rad)
        self.held: Pose | None = None  # where a search found a drop
        self.unpressed = RELEASED_STEPS
        self.searches = 0

    def step(self, pose: Pose, pressed: bool) -> SearchPoint | None:
        """Where this step should put the plug, or None for the network's own step."""
        z = float(pose.position[2])
        self.unpressed = 0 if pressed else self.unpressed + 1
        if self.unpressed >= RELEASED_STEPS:  # lifted off, or not yet down: the stall count starts again
            self.best_z, self.stalled, self.centre = z, 0, None
            return self._hold()
        if z < self.best_z - DROP:  # it went lower: whatever this step does is working
            self.best_z, self.stalled = z, 0
            if self.centre is not None:
                self.held, self.centre = pose, None
            return self._hold()
        if self.centre is None:
            self.stalled += 1
            if self.stalled < STALL_STEPS:
                return self._hold()
            self.centre, self.angle, self.searches = self.held or pose, 0.0, self.searches + 1
        return self._next_on_spiral()

    def _hold(self) -> SearchPoint | None:
        return None if self.held is None else SearchPoint(self.held.position[:2].copy())

    def _next_on_spiral(self) -> SearchPoint | None:
        # r = pitch * angle / 2 pi, then one whole turn at the radius, so the rim is swept as
        # closely as the inside; each step advances about one pitch along the path
        r = self.pitch * self.angle / (2.0 * math.pi)
        if self.angle > 2.0 * math.pi * (self.radius / self.pitch + 1.0):  # the whole disc: back to the network
            self.centre, self.held, self.stalled = None, None, 0
            return None
        self.angle += self.pitch / max(r, self.pitch)
        r = min(self.radius, self.pitch * self.angle / (2.0 * math.pi))
        offset = r * np.array([math.cos(self.angle), math.sin(self.angle)])
        return SearchPoint(self.centre.position[:2] + offset)
