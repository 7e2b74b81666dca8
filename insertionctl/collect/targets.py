"""The random targets of Algorithm 1, drawn per iteration from their own seed.

With L_final = (X0, z0, Theta0), iteration i draws
    p_X^0, p_X^1 ~ N(X0, r0)  (each of x, y)        p_Theta^0, p_Theta^1 ~ N(Theta0, theta0)
    z1 ~ U[z0, z0 + z_max]
    T_high = (p_X^0, z1, p_Theta^0)                  T_low = (p_X^1, z0, p_Theta^1)
Angles are perturbations of the final orientation in the tool frame: about the tool axis with
std theta0, about the tool x and y axes with std tilt0 (the paper uses theta0 for all three;
tilt defaults to zero because the evaluation's start error turns about the tool axis only).

With `collection.regrasp` each labeled iteration also draws its own grasp from
`grasp.noise`, after the draws above, so the targets of a seed do not depend on it. Its
labels are taken against L_final for that grasp (`Registration.final_pose_for`). With one grasp
for every sample, the fingers say as much about the correction as the plug does, and a
network reading them is wrong by exactly the grasp error at test time. One grasp stays the
default (docs/decisions/0010-one-grasp-per-collection.md). `collection.grasp_yaws` turns
the grasp of iteration i by the (i mod n)-th yaw and, by default (`grasp_yaws_centre:
nominal`), keeps its draws about the nominal grasp's L_final, where a trial with a turned
grasp starts; `grasp` centres them on L_final for the turned grasp instead
(docs/decisions/0020-grasp-yaw-data-about-the-nominal-pose.md).

One deviation, so that each iteration depends on its seed only (resumable, and identical for
any number of workers): the robot does not arrive from the previous iteration's T_low but is
reset at a start pose drawn like one, lifted just clear of the board. Statistically that is
where the previous iteration left it
(docs/decisions/0016-collection-from-reset-and-wrist-cameras.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.spec.grip import Grip, final_pose_for, nominal_grip, sample_grip
from insertionctl.spec.lighting import Light, lights_for
from insertionctl.spec.obstacles import Obstacle, obstacles_for
from insertionctl.spec.task import TaskSpec

KINDS = ("high", "low", "unlabeled", "goal")
LABELED, UNLABELED, GOAL = 0, 1, 2  # iteration families, each with its own seed stream
START_CLEARANCE = 0.003  # a start pose's pin tips are this far above the board (m)


@dataclass(frozen=True)
class IterationPlan:
    """One iteration: reset at `start`, then move through `targets`, recording with `kinds`."""

    family: int
    index: int
    start: Pose
    targets: tuple[Pose, ...]
    kinds: tuple[str, ...]
    records: tuple[int, ...]  # samples per move; 0 = every period until reached or t_max
    grip: Grip | None = None  # how the plug is held; None: the nominal grasp
    lights: tuple[tuple[float, Light], ...] = ()  # (time from the start (s), light); empty: nominal light
    obstacles: tuple[Obstacle, ...] = ()  # distractor boxes on the board; empty: none


def iteration_rng(seed: int, family: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(family, index)))


def _variations(spec: TaskSpec, seed: int, family: int, index: int, moves: int) -> dict:
    """The iteration's lights and boxes, from their own streams, so the targets do not depend
    on them."""
    c = spec.collection
    return {"lights": lights_for(c.lighting, seed, family, index, moves * c.t_max),
            "obstacles": obstacles_for(c.obstacles, spec.board, spec.socket, seed, family, index)}


def _orientation(spec: TaskSpec, final: Pose, rng: np.random.Generator) -> np.ndarray:
    c = spec.collection
    tilt = rng.normal(0.0, 1.0, 2) * c.tilt0
    yaw = rng.normal(0.0, c.theta0)
    return final.rotation @ rotation_from_rotvec([tilt[0], tilt[1], yaw])


def _xy(spec: TaskSpec, final: Pose, rng: np.random.Generator) -> np.ndarray:
    return final.position[:2] + rng.normal(0.0, spec.collection.r0, 2)


def free_height(spec: TaskSpec) -> float:
    """Height above z0 at which the pin tips are START_CLEARANCE above the board."""
    return spec.socket.insertion_depth + START_CLEARANCE


def grasp_yaw_of(spec: TaskSpec, index: int) -> float:
    """The extra grasp yaw of labeled iteration `index` (`collection.grasp_yaws`), 0 without."""
    yaws = spec.collection.grasp_yaws
    return yaws[index % len(yaws)] if yaws else 0.0


def labeled_plan(spec: TaskSpec, final: Pose, seed: int, index: int) -> IterationPlan:
    rng = iteration_rng(seed, LABELED, index)
    yaw = grasp_yaw_of(spec, index)
    if yaw and spec.collection.grasp_yaws_centre == "grasp":
        # the targets spread about L_final for this grasp, so the plug explores the hole as at yaw 0;
        # "nominal" keeps them about the nominal grasp's, where a trial with this grasp starts
        final = final_pose_for(spec, final, nominal_grip(spec).turned(yaw))
    z0 = final.position[2]
    # draw order fixed: p_X^0, p_X^1, p_Theta^0, p_Theta^1, z1, then the start pose
    x_high, x_low = _xy(spec, final, rng), _xy(spec, final, rng)
    r_high, r_low = _orientation(spec, final, rng), _orientation(spec, final, rng)
    z1 = rng.uniform(z0, z0 + spec.collection.z_max)
    start = Pose(np.r_[_xy(spec, final, rng), z0 + free_height(spec)], _orientation(spec, final, rng))
    grip = sample_grip(spec, rng) if spec.collection.regrasp else None
    if yaw:
        grip = (grip or nominal_grip(spec)).turned(yaw)
    high = Pose(np.r_[x_high, z1], r_high)
    low = Pose(np.r_[x_low, z0], r_low)
    return IterationPlan(LABELED, index, start, (high, low), ("high", "low"), (0, 0), grip,
                         **_variations(spec, seed, LABELED, index, 2))


def unlabeled_plan(spec: TaskSpec, final: Pose, seed: int, index: int) -> IterationPlan:
    """A free move between two random poses around and above the hole (the paper's pad jog),
    recording exactly P_rc samples, none of them labeled."""
    rng = iteration_rng(seed, UNLABELED, index)
    z0 = final.position[2]
    lo, hi = z0 + free_height(spec), z0 + spec.collection.z_max

    def pose() -> Pose:
        xy = _xy(spec, final, rng)
        return Pose(np.r_[xy, rng.uniform(lo, max(lo, hi))], _orientation(spec, final, rng))

    start, goal = pose(), pose()
    return IterationPlan(UNLABELED, index, start, (goal,), ("unlabeled",), (spec.collection.points_per_move,),
                         **_variations(spec, seed, UNLABELED, index, 1))


def unlabeled_iterations(spec: TaskSpec, samples: int) -> int:
    """How many unlabeled moves give `samples` samples (the last one is cut short)."""
    per = spec.collection.points_per_move
    return -(-samples // per)


def goal_plan(spec: TaskSpec, final: Pose, seed: int, index: int = 0) -> IterationPlan:
    """The final state itself: plug inserted, one record. Its image pair is what the Relation
    policy is given as the goal (the paper pre-saves one image per camera)."""
    return IterationPlan(GOAL, index, final, (final,), ("goal",), (1,))
