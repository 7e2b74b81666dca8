"""What a policy is to the trial runner: given the observation, the next point to move to.

`ResidualPolicy` is Algorithm 2's residual step for any corrector (a function from the
observation to a 6-D correction Delta): NextPoint = Current + Delta + delta_z, where the z of
Delta is dropped (z is lowered independently by R / Delta_Z per step).

One addition to Algorithm 2: once the pin tips are `engaged_depth` inside the hole, the step
only lowers. The hole's walls then hold x, y and yaw, and every residual correction the
network still predicts becomes a force or a torque on them through the wrist's stiffness:
a yaw correction asked for while the pins enter wedges them half-way in
(docs/decisions/0007-engaged-depth-rule.md). Where a post stands in the hole, the depth counts
from the post's top (`execution.engaged_from`): the walls hold a shell before its bore meets
the post, and a bore left where it was then lands on the post's edge
(docs/decisions/0028-engaged-depth-below-the-posts.md).

A second: while the wrist feels contact, the step moves at most `contact_step` sideways and
does not lower while the correction asked for is larger. A plug pressed on the face and
pulled sideways by a correction larger than the fit tilts in the fingers, and a tilted plug
is a view the network never saw (docs/decisions/0022-contact-step.md).

A third, with `execution.tilt_limit`: the step commands a tilt at most that far from the
start's, whatever the measured tilt. Pressed on the socket, a compliant wrist yields to the
contact torque, and a step taken from the measured pose keeps what it yielded; a network that
never saw a tilted tool never asks for it back, so the tilt would ratchet step by step
(docs/decisions/0025-tilt-limit.md).

A fourth, with `execution.unload_every` N: pressed above the engaged depth, every Nth step
does not lower. Pressed down, a plug resting just beyond the opening's edge is held by
friction against the weak pull of a small correction through the wrist's spring; unloaded for
one step, it slides (docs/decisions/0026-unload-every-other-step.md).

A fifth, with `execution.face_search_mm`: a press on the face that stops lowering hands the
lateral step to a small spiral search around that point (policy.face_search,
docs/decisions/0031-face-search.md).

And with `execution.runaway_stop` (on by default): a trial whose TCP goes that far beyond the
region the localization error allows stops as a failure, `LeftRegion`; unlike `bounded`, no
correction is clipped (docs/decisions/0033-runaway-stop.md).
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from insertionctl.correction import apply_correction
from insertionctl.policy.face_search import FaceSearch
from insertionctl.policy.region import Region
from insertionctl.pose import Pose, rotation_from_rotvec, rotvec_from_rotation
from insertionctl.robot.interface import Observation

Corrector = Callable[[Observation], np.ndarray]


class Policy(Protocol):
    name: str
    needs_images: bool

    def start(self, cell, target: Pose) -> None:
        """A new trial begins at `target` (T)."""

    def next_point(self, cell, obs: Observation) -> Pose:
        """Where to move next, from the current observation."""


class ResidualPolicy:
    """Algorithm 2 around a corrector: Delta with its z dropped, then lowered by R / Delta_Z."""

    def __init__(self, name: str, corrector: Corrector, lowering_step: float, needs_images: bool = True,
                 bounded: bool = False, corrects_tilt: bool = False):
        self.name = name
        self.corrector = corrector
        self.lowering_step = lowering_step  # m per step
        self.needs_images = needs_images
        self.bounded = bounded  # keep to the localization region (policy.region)
        self.corrects_tilt = corrects_tilt  # its Delta's tilt is measured (the oracle's), so tilt_limit leaves it be
        self.region: Region | None = None

    def start(self, cell, target: Pose) -> None:
        ex = cell.spec.execution
        z0 = cell.final_pose.position[2]
        self.z_floor = z_floor(cell)
        # z0 (the same prior as the floor) plus the depth is the socket's top face; a post's
        # top below it is where the plug's bore still has to find its way
        below = cell.spec.socket.post_top_depth if ex.engaged_from == "posts" else 0.0
        self.z_engaged = -np.inf if ex.engaged_depth is None else \
            z0 + cell.spec.socket.insertion_depth - below - ex.engaged_depth
        ev = cell.spec.evaluation
        self.region = Region.for_trial(target, ev.b_xy, ev.b_theta) if self.bounded else None
        self.runaway = Region.runaway(target, cell.spec)
        held = ex.tilt_limit is not None and not self.corrects_tilt
        self.tilt_reference = target.rotation if held else None
        self.pressed_steps = 0
        self.search = None if ex.face_search is None else FaceSearch(ex.face_search, cell.spec.plug.clearance)

    def next_point(self, cell, obs: Observation) -> Pose:
        if self.runaway is not None:
            self.runaway.check(obs.pose)
        if obs.pose.position[2] < self.z_engaged:
            delta = np.zeros(6)
        else:
            delta = np.array(self.corrector(obs), dtype=float)
        # z is controlled independently of the network: lowered by R / Delta_Z per step
        delta[2] = -floored_step(obs.pose.position[2], self.z_floor, self.lowering_step)
        ex = cell.spec.execution
        pressed = float(np.linalg.norm(obs.wrench.force)) > ex.contact_force
        searching = None
        if self.search is not None and obs.pose.position[2] >= self.z_engaged:
            searching = self.search.step(obs.pose, pressed)
        if searching is not None:  # sideways only: the network still sets the turn
            delta[:2] = searching.xy - obs.pose.position[:2]
        if ex.contact_step is not None and pressed:
            sideways = float(np.hypot(delta[0], delta[1]))
            if sideways > ex.contact_step:
                delta[:2] *= ex.contact_step / sideways
                delta[2] = 0.0  # slide first, with the plug unloaded; lower once the correction is small
        if ex.unload_every is not None and pressed and obs.pose.position[2] >= self.z_engaged:
            self.pressed_steps += 1
            if self.pressed_steps % ex.unload_every == 0:
                delta[2] = 0.0  # no press this step: friction lets go, and the correction can slide the plug
        point = apply_correction(obs.pose, delta)
        if self.tilt_reference is not None:
            point = Pose(point.position, tilt_limited(point.rotation, self.tilt_reference, ex.tilt_limit))
        if self.region is not None:
            self.region.check(obs.pose)
            point = self.region.clip(point)
        return point


def z_floor(cell) -> float:
    """The lowest TCP height a step may command: z_final below z0. The table height is prior
    knowledge, so the last step presses with K * z_final instead of driving the pins into the
    hole's bottom."""
    return float(cell.final_pose.position[2] - cell.spec.execution.z_final)


def floored_step(z: float, floor: float, step: float) -> float:
    """How far a step lowers from height `z`: `step`, and at most 60% of what is left above
    `floor`, so the pins settle on the hole's bottom instead of striking it at full speed,
    whose blow would swamp the contact-force comparison."""
    return min(step, max(0.0, 0.6 * (z - floor)))


def tilt_limited(rotation: np.ndarray, reference: np.ndarray, limit: float) -> np.ndarray:
    """`rotation` with its tilt from `reference` (the part that is not a turn about world z)
    cut to at most `limit` (rad); its yaw kept."""
    rel = rotation @ reference.T
    yaw = float(np.arctan2(rel[1, 0] - rel[0, 1], rel[0, 0] + rel[1, 1]))
    twist = rotation_from_rotvec([0.0, 0.0, yaw])
    swing = rotvec_from_rotation(rel @ twist.T)
    n = float(np.linalg.norm(swing))
    if n > limit:
        swing = swing * (limit / n)
    return rotation_from_rotvec(swing) @ twist @ reference
