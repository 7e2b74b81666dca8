"""The contact step: pressed on the socket, a residual step slides the plug at most
`execution.contact_step` and does not lower while the correction asked for is larger."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from insertionctl.policy.base import ResidualPolicy
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.spec import load_task, resolve_task

SPEC = load_task(resolve_task("hdmi"))
Z0 = 0.30  # the registered L_final's height (m)
ABOVE_FACE = Z0 + SPEC.socket.insertion_depth + 0.0004  # the plug resting on the face's chamfer


def step(asked: np.ndarray, force_n: float, contact_step: float | None = 0.0003) -> np.ndarray:
    """Where one step moves the TCP from (0.45, 0, ABOVE_FACE), asked for `asked` (m, rad)."""
    ex = dataclasses.replace(SPEC.execution, contact_step=contact_step)
    spec = dataclasses.replace(SPEC, execution=ex)
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], np.eye(3)))
    policy = ResidualPolicy("asked", lambda obs: asked, ex.transition_radius / ex.lowering_rate, needs_images=False)
    here = Pose(np.r_[0.45, 0.0, ABOVE_FACE], np.eye(3))
    policy.start(cell, here)
    obs = Observation(None, None, Wrench(np.r_[0.0, 0.0, -force_n], np.zeros(3)), here, 0.0)
    return policy.next_point(cell, obs).position - here.position


def test_pressed_on_the_face_a_large_correction_slides_a_little_and_does_not_lower():
    moved = step(np.r_[0.0012, -0.0009, 0.0, 0.0, 0.0, 0.0], force_n=4.0)
    assert np.hypot(moved[0], moved[1]) == pytest.approx(0.0003, abs=1e-9)
    assert moved[0] / moved[1] == pytest.approx(0.0012 / -0.0009)  # the direction asked for
    assert moved[2] == pytest.approx(0.0, abs=1e-12)


def test_a_small_correction_in_contact_and_any_in_free_space_are_applied_as_asked():
    small = step(np.r_[0.0002, 0.0001, 0.0, 0.0, 0.0, 0.0], force_n=4.0)
    assert small[:2] == pytest.approx([0.0002, 0.0001], abs=1e-9) and small[2] < -1e-4  # and it lowers
    free = step(np.r_[0.0012, -0.0009, 0.0, 0.0, 0.0, 0.0], force_n=1.0)  # below contact_force
    assert free[:2] == pytest.approx([0.0012, -0.0009], abs=1e-9) and free[2] < -1e-4


def test_null_contact_step_is_algorithm_2_as_written():
    moved = step(np.r_[0.0012, -0.0009, 0.0, 0.0, 0.0, 0.0], force_n=4.0, contact_step=None)
    assert moved[:2] == pytest.approx([0.0012, -0.0009], abs=1e-9) and moved[2] < -1e-4
