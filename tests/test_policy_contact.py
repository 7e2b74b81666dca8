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



def tilted_step(limit: float | None, asked_yaw: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One step from a measured pose tilted 2 deg about x and turned 1 deg, after a start at the
    untilted pose, with `execution.tilt_limit` = `limit`; returns the commanded rotation's
    offset from the start (rotvec, rad) and the measured pose's."""
    from insertionctl.pose import rotation_from_rotvec, rotvec_from_rotation

    ex = dataclasses.replace(SPEC.execution, tilt_limit=limit)
    spec = dataclasses.replace(SPEC, execution=ex)
    start = Pose(np.r_[0.45, 0.0, ABOVE_FACE], rotation_from_rotvec([np.pi, 0.0, 0.0]))
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], start.rotation))
    policy = ResidualPolicy("asked", lambda obs: np.r_[0.0, 0.0, 0.0, 0.0, 0.0, asked_yaw],
                            ex.transition_radius / ex.lowering_rate, needs_images=False)
    policy.start(cell, start)
    measured = Pose(start.position, rotation_from_rotvec([np.radians(2.0), 0.0, np.radians(1.0)]) @ start.rotation)
    obs = Observation(None, None, Wrench(np.r_[0.0, 0.0, -4.0], np.zeros(3)), measured, 0.0)
    point = policy.next_point(cell, obs)
    return rotvec_from_rotation(point.rotation @ start.rotation.T), rotvec_from_rotation(measured.rotation @ start.rotation.T)


def test_tilt_limit_zero_commands_the_starts_tilt_with_the_measured_yaw_plus_the_correction():
    commanded, _ = tilted_step(0.0, asked_yaw=np.radians(0.5))
    assert commanded[:2] == pytest.approx([0.0, 0.0], abs=1e-12)  # the 2 deg the wrist yielded are taken back
    assert commanded[2] == pytest.approx(np.radians(1.5), abs=np.radians(0.01))


def test_a_tilt_limit_cuts_the_measured_tilt_to_the_limit_and_keeps_its_direction():
    commanded, _ = tilted_step(np.radians(0.5))
    assert commanded[0] == pytest.approx(np.radians(0.5), abs=np.radians(0.02))
    assert commanded[1] == pytest.approx(0.0, abs=np.radians(0.02))
    assert commanded[2] == pytest.approx(np.radians(1.0), abs=np.radians(0.02))


def test_without_a_tilt_limit_a_step_keeps_the_measured_tilt():
    commanded, measured = tilted_step(None)
    assert commanded == pytest.approx(measured, abs=1e-9)  # Algorithm 2: Current + Delta, Delta's tilt 0


def test_a_tilt_limit_leaves_the_oracles_own_tilt_correction_alone():
    from insertionctl.pose import rotation_from_rotvec

    ex = dataclasses.replace(SPEC.execution, tilt_limit=0.0)
    spec = dataclasses.replace(SPEC, execution=ex)
    start = Pose(np.r_[0.45, 0.0, ABOVE_FACE], rotation_from_rotvec([np.pi, 0.0, 0.0]))
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], start.rotation))
    tilt = np.r_[0.0, 0.0, 0.0, 0.01, 0.0, 0.0]  # the plug really sits tilted: the oracle measures it
    policy = ResidualPolicy("oracle", lambda obs: tilt, 0.002, needs_images=False, corrects_tilt=True)
    policy.start(cell, start)
    obs = Observation(None, None, Wrench(np.zeros(3), np.zeros(3)), start, 0.0)
    assert policy.next_point(cell, obs).rotation == pytest.approx(rotation_from_rotvec(tilt[3:]) @ start.rotation)


def pressed_tilt(limit: float | None) -> float:
    """How far (rad) the tool has tilted after 3 s of a corrector that asks for nothing, started
    1 mm beside usb_c's opening: the plug presses on the face's edge the whole time."""
    from insertionctl.backend import SimConfig, open_cell
    from insertionctl.evaluate.trials import drive
    from insertionctl.pose import rotvec_from_rotation
    from insertionctl.spec.grip import nominal_grip

    spec = load_task(resolve_task("usb_c"))
    # pressed at every step, as Algorithm 2 presses: unloading steps let the wrist relax, which hides the ratchet
    spec = dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, tilt_limit=limit, unload_every=None))
    with open_cell(spec, SimConfig(), cameras=False) as cell:
        final = cell.final_pose
        start = Pose(final.position + np.r_[-0.001, 0.0, spec.socket.insertion_depth + 0.002], final.rotation)
        cell.reset(start, nominal_grip(spec))
        policy = ResidualPolicy("nothing", lambda obs: np.zeros(6), 0.002, needs_images=False)
        policy.start(cell, start)
        forces: list[float] = []
        drive(cell, policy, 3.0, lambda obs: False, forces)
        assert max(forces) > 5.0  # it did press
        assert cell.insertion_error() > spec.socket.insertion_depth - 0.001  # on the face, not in
        return float(np.linalg.norm(rotvec_from_rotation(cell.pose().rotation @ final.rotation.T)[:2]))


def test_pressed_on_the_face_the_measured_tilt_ratchets_and_a_tilt_limit_of_0_holds_it():
    followed, held = pressed_tilt(None), pressed_tilt(0.0)
    assert followed > np.radians(0.2)  # each step keeps what the wrist yielded to the contact torque
    assert held < np.radians(0.05) and held < followed / 5


def lowered(force_n: float, unload_every: int | None, steps: int = 6, height: float = ABOVE_FACE) -> list[bool]:
    """Whether each of `steps` steps lowers, pressed (or not) at `height` with a small correction."""
    ex = dataclasses.replace(SPEC.execution, unload_every=unload_every)
    spec = dataclasses.replace(SPEC, execution=ex)
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], np.eye(3)))
    policy = ResidualPolicy("asked", lambda obs: np.r_[0.0001, 0.0, 0.0, 0.0, 0.0, 0.0],
                            ex.transition_radius / ex.lowering_rate, needs_images=False)
    here = Pose(np.r_[0.45, 0.0, height], np.eye(3))
    policy.start(cell, here)
    obs = Observation(None, None, Wrench(np.r_[0.0, 0.0, -force_n], np.zeros(3)), here, 0.0)
    return [bool(policy.next_point(cell, obs).position[2] < height - 1e-9) for _ in range(steps)]


def test_pressed_on_the_socket_every_other_step_does_not_lower():
    assert lowered(4.0, 2) == [True, False, True, False, True, False]
    assert lowered(4.0, 3) == [True, True, False, True, True, False]


def test_unloading_leaves_free_space_the_engaged_pins_and_a_null_setting_as_they_were():
    assert lowered(1.0, 2) == [True] * 6  # below contact_force
    assert lowered(4.0, None) == [True] * 6
    engaged = Z0 + SPEC.socket.insertion_depth - SPEC.socket.post_top_depth - SPEC.execution.engaged_depth - 0.0005
    # the walls hold the pins
    assert lowered(4.0, 2, height=engaged) == [True] * 6


def engaged_step(depth: float, engaged_from: str) -> np.ndarray:
    """One free-space step asked for 0.1 mm in x with the pin tips `depth` below hdmi's face."""
    ex = dataclasses.replace(SPEC.execution, engaged_from=engaged_from)
    spec = dataclasses.replace(SPEC, execution=ex)
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], np.eye(3)))
    policy = ResidualPolicy("asked", lambda obs: np.r_[0.0001, 0, 0, 0, 0, 0], ex.transition_radius / ex.lowering_rate,
                            needs_images=False)
    here = Pose(np.r_[0.45, 0.0, Z0 + SPEC.socket.insertion_depth - depth], np.eye(3))
    policy.start(cell, here)
    obs = Observation(None, None, Wrench(np.zeros(3), np.zeros(3)), here, 0.0)
    return policy.next_point(cell, obs).position - here.position


def test_a_post_below_the_face_keeps_the_corrections_on_until_the_bore_is_past_its_top():
    """hdmi's tongue stands 1.5 mm below the face: the shell is between the walls before its
    bore meets the tongue, so the engaged depth counts from the tongue's top."""
    top = SPEC.socket.post_top_depth
    assert top == pytest.approx(0.0015)
    between = SPEC.execution.engaged_depth + top / 2  # past the face's engaged depth, not the post's
    assert engaged_step(between, "posts")[0] == pytest.approx(0.0001)
    assert engaged_step(between, "face")[0] == pytest.approx(0.0)
    deeper = SPEC.execution.engaged_depth + top + 0.0005
    assert engaged_step(deeper, "posts")[0] == pytest.approx(0.0) == engaged_step(deeper, "face")[0]


def test_engaged_from_keeps_the_hash_of_a_socket_without_posts():
    """Without a post below the face both settings act alike, so keys made before it hold."""
    from insertionctl.spec.fingerprint import spec_dict

    square = load_task(resolve_task("square_peg"))
    assert square.socket.post_top_depth == 0.0 and "engaged_from" not in spec_dict(square)["execution"]
    assert spec_dict(SPEC)["execution"]["engaged_from"] == "posts"
    face = dataclasses.replace(SPEC, execution=dataclasses.replace(SPEC.execution, engaged_from="face"))
    assert spec_dict(face)["execution"]["engaged_from"] == "face"
