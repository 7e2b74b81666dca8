"""The spiral search's descents: the learned policies' lowering law, floor included, so that
a plug that has found the hole settles on the bottom instead of striking it at full step."""

from types import SimpleNamespace

import numpy as np
import pytest

from insertionctl.policy.base import ResidualPolicy, floored_step
from insertionctl.policy.baselines import SpiralPolicy
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.spec import load_task, resolve_task

SPEC = load_task(resolve_task("square_peg"))
Z0 = 0.30  # the registered L_final's height (m)
FLOOR = Z0 - SPEC.execution.z_final
STEP = SPEC.execution.transition_radius / SPEC.execution.lowering_rate


def cell():
    return SimpleNamespace(spec=SPEC, final_pose=Pose(np.r_[0.45, 0.0, Z0], np.eye(3)))


def obs(z: float, force_n: float = 0.0) -> Observation:
    return Observation(None, None, Wrench(np.r_[0.0, 0.0, -force_n], np.zeros(3)), Pose(np.r_[0.45, 0.0, z], np.eye(3)), 0.0)


def test_a_plug_that_dropped_into_the_hole_settles_on_the_floor_and_never_passes_it():
    c, face = cell(), Z0 + SPEC.socket.insertion_depth
    spiral = SpiralPolicy(STEP)
    spiral.start(c, Pose(np.r_[0.45, 0.0, face + 0.01], np.eye(3)))
    spiral.next_point(c, obs(face, force_n=3.0))  # touches the face: the search starts there
    z, lowered = face - 2 * spiral.drop, []  # dropped into the hole
    for _ in range(40):
        nz = float(spiral.next_point(c, obs(z)).position[2])
        lowered.append(z - nz)
        assert nz >= FLOOR - 1e-12
        z = nz
    assert lowered[0] == pytest.approx(min(STEP, 0.6 * (face - 2 * spiral.drop - FLOOR)))
    assert lowered[-1] < 0.05 * lowered[0] and z - FLOOR < 1e-6  # it slows onto the floor


@pytest.mark.parametrize("above_floor_mm", [0.2, 1.0, 3.0, 20.0])
def test_the_spiral_and_the_residual_policy_lower_alike_from_the_same_height(above_floor_mm):
    c, z = cell(), FLOOR + above_floor_mm / 1000
    spiral, residual = SpiralPolicy(STEP), ResidualPolicy("none", lambda o: np.zeros(6), STEP, needs_images=False)
    start = Pose(np.r_[0.45, 0.0, z], np.eye(3))
    spiral.start(c, start)
    residual.start(c, start)
    spiral.contact_z, spiral.inserting = z + 0.01, True  # already in the hole
    s = z - float(spiral.next_point(c, obs(z)).position[2])
    r = z - float(residual.next_point(c, obs(z)).position[2])
    assert s == pytest.approx(r, abs=1e-12) == pytest.approx(floored_step(z, FLOOR, STEP), abs=1e-12)
    assert s <= STEP + 1e-12
