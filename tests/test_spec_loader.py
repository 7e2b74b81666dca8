"""Loading valid task files: SI conversion, derived values, registry resolution."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE

from insertionctl.pose import rotation_from_quaternion
from insertionctl.spec import SpecError, list_tasks, load_task, load_task_document, resolve_task
from insertionctl.spec.schema import TaskDocument
from insertionctl.spec.task import Collection, Evaluation, Execution

SHIPPED = [p.stem for p in list_tasks()]
# the paper's 16 tasks (its Fig. 5); round_peg, half_circle and square_peg are also the circle,
# half-circle and cube threads of the pulley family
PAPER_SET = {"ac_2pin", "ac_3pin", "aux", "dc12v", "half_circle", "hdmi", "key", "lock_3step", "power_cord",
             "pulley_triangle", "rj45", "round_peg", "square_peg", "usb", "usb_c", "vga"}


def test_the_paper_task_set_ships():
    assert set(SHIPPED) == PAPER_SET


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_task_loads_in_si(name):
    spec = load_task(resolve_task(name))
    assert spec.name == name
    assert 0.0001 - 1e-12 <= spec.plug.clearance <= 0.001 + 1e-12
    top = spec.board.position[2]
    assert top == pytest.approx(0.025)
    assert spec.board.size[2] > max(h.depth for h in spec.socket.holes)
    # Nominal grasp (no offset, no tilt): the TCP sits straight above the inserted pin tips.
    z = spec.final_pose.position[2]
    assert abs(z - (top - spec.socket.insertion_depth + spec.grasp.height)) < 1e-9
    # Tool pointing down.
    assert rotation_from_quaternion(spec.final_pose.quaternion)[:, 2] == pytest.approx([0, 0, -1])
    for pin, hole in zip(spec.plug.pins, spec.socket.holes, strict=True):
        assert pin.profile == hole.profile
        assert pin.inset == spec.plug.clearance
        assert pin.offset == hole.offset
        assert (pin.lobes, pin.bores) == (hole.lobes, hole.posts)
    assert spec.grasp.finger_gap == spec.plug.body_size[1]
    for text in (spec.description, spec.randomization, spec.success):
        assert len(text) > 20


def test_usb_values():
    spec = load_task(resolve_task("usb"))
    assert spec.plug.clearance == 0.0003
    (hole,) = spec.socket.holes
    assert (hole.profile.kind, hole.profile.width, hole.profile.height) == ("rectangle", 0.0125, 0.0046)
    assert hole.depth == pytest.approx(0.012)
    assert spec.socket.insertion_depth == pytest.approx(0.012)
    assert spec.plug.pins[0].length == pytest.approx(0.017)  # deepest hole + 5 mm
    assert spec.grasp.height == pytest.approx(0.017 + 0.025 / 2)
    assert spec.grasp.noise_angle == pytest.approx((0, 0, math.radians(1)))
    assert spec.grasp.slip and spec.grasp.slip_force == 40.0
    assert spec.final_pose.position[:2] == pytest.approx((0.45, 0.0))
    assert Path(spec.source).resolve() == resolve_task("usb").resolve()


def test_profile_kinds_in_si():
    by_name = {p.stem: load_task(p) for p in list_tasks()}
    circle = by_name["round_peg"].socket.holes[0].profile
    assert (circle.width, circle.height) == pytest.approx((0.013, 0.013))
    half = by_name["half_circle"].socket.holes[0].profile
    assert (half.width, half.height) == pytest.approx((0.016, 0.008))
    blade = by_name["ac_2pin"].socket.holes[0].profile
    assert (blade.kind, blade.width, blade.height) == ("rectangle", pytest.approx(0.0024), pytest.approx(0.0072))
    assert [h.offset[0] for h in by_name["ac_2pin"].socket.holes] == pytest.approx([-0.00635, 0.00635])
    rounded = by_name["square_peg"].socket.holes[0].profile
    assert rounded.corner_radius == pytest.approx(0.001)


def test_lock_task():
    spec = load_task(resolve_task("lock_3step"))
    lock = spec.socket.lock
    assert lock is not None
    assert (lock.radius, lock.friction) == pytest.approx((0.009, 0.05))
    assert (lock.lower, lock.upper) == pytest.approx((math.radians(-5), math.radians(95)))
    assert [s.kind for s in spec.steps] == ["insert", "rotate", "rotate"]
    assert [s.angle for s in spec.steps] == pytest.approx([0, math.pi / 2, -math.pi / 2])
    assert spec.steps[1].tolerance == pytest.approx(math.radians(5))


def test_algorithm_defaults_match_task_dataclasses(write_task):
    spec = load_task(write_task(BASE))
    assert spec.collection == Collection()
    assert spec.execution == Execution()
    assert spec.evaluation == Evaluation()
    assert [s.kind for s in spec.steps] == ["insert"]


def test_defaults_derived(write_task):
    spec = load_task(write_task(BASE))
    assert spec.socket.insertion_depth == pytest.approx(0.012)
    assert spec.plug.pins[0].length == pytest.approx(0.017)
    # Pin 9 x 5 mm, plus 4 mm per side, 15 mm high.
    assert spec.plug.body_size == pytest.approx((0.017, 0.013, 0.015))
    assert spec.grasp.height == pytest.approx(0.017 + 0.0075)
    assert spec.grasp.finger_gap == pytest.approx(0.013)
    assert spec.plug.mass == 0.02 and spec.plug.friction == 0.5


def test_exponent_floats_and_explicit_overrides(write_task):
    text = BASE.replace("clearance_mm: 0.5", "clearance_mm: 5e-1\n  pins:\n    - profile: {kind: rectangle, width_mm: 8, height_mm: 4}")
    text += "final_pose:\n  position_mm: [400, 10, 60]\n  rpy_deg: [180, 0, 90]\n"
    spec = load_task(write_task(text))
    assert spec.plug.clearance == 0.0005
    pin = spec.plug.pins[0]
    assert (pin.profile.width, pin.profile.height, pin.inset) == pytest.approx((0.008, 0.004, 0.0))
    assert spec.final_pose.position == pytest.approx((0.4, 0.01, 0.06))
    r = rotation_from_quaternion(spec.final_pose.quaternion)
    assert r[:, 2] == pytest.approx([0, 0, -1], abs=1e-12)
    assert r[:, 0] == pytest.approx([0, 1, 0], abs=1e-12)


def test_polygon_stored_ccw_with_bbox(write_task):
    clockwise = "[[-4, -3], [-4, 3], [4, 3], [4, -3]]"
    text = BASE.replace("{kind: rectangle, width_mm: 10, height_mm: 6}", f"{{kind: polygon, vertices_mm: {clockwise}}}")
    profile = load_task(write_task(text)).socket.holes[0].profile
    v = np.array(profile.vertices)
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    assert area > 0
    assert (profile.width, profile.height) == pytest.approx((0.008, 0.006))


def test_load_task_document_keeps_yaml_units(write_task):
    doc = load_task_document(write_task(BASE))
    assert isinstance(doc, TaskDocument)
    assert doc.plug.clearance_mm == 0.5
    assert doc.plug.pin_length_mm is None


def test_resolve_task_by_path_cwd_and_shipped(write_task, tmp_path):
    path = write_task(BASE)
    assert resolve_task(str(path)) == path
    assert resolve_task("usb").parent.name == "tasks"
    (tmp_path / "tasks").mkdir()
    local = tmp_path / "tasks" / "usb.yaml"
    local.write_text(BASE.replace("name: t", "name: usb"))
    assert resolve_task("usb").resolve() == local.resolve()  # the cwd's tasks/ wins


def test_resolve_task_unknown_name_lists_shipped():
    with pytest.raises(SpecError) as info:
        resolve_task("no_such_task")
    (problem,) = info.value.problems
    assert "no_such_task" in str(problem)
    for name in SHIPPED:
        assert name in problem.message


def test_resolve_task_missing_path():
    with pytest.raises(SpecError, match="file not found"):
        resolve_task("somewhere/missing.yaml")


def test_defaults_are_the_papers_values(write_task):
    """A task that says nothing about collection, evaluation or timing gets the paper's protocol
    (its Algorithm 1 inputs, its test procedure, the UR5e's 125 Hz commands and 500 Hz F/T), in
    SI. These are pinned to the paper's numbers, not to another copy in the code."""
    from insertionctl.backend import SimConfig

    spec = load_task(write_task(BASE))
    ev, co = spec.evaluation, spec.collection
    # test procedure: T uniform in B_xy x B_theta x B_z; success z - z0 < 1 mm; fail after 10 s; 200 trials
    assert (ev.b_xy, ev.b_z, ev.success_tolerance, ev.timeout, ev.trials) == pytest.approx((0.005, 0.010, 0.001, 10.0, 200))
    assert math.degrees(ev.b_theta) == pytest.approx(5.0)
    # Algorithm 1: N = 150 iterations, 150 unlabeled images, z_max = 50 mm; the paper's
    # r0 = 10 mm and theta0 = 10 deg are its maxima of a normal draw, read as 2 std
    assert (co.iterations, co.unlabeled, co.z_max) == pytest.approx((150, 150, 0.050))
    assert co.r0 == pytest.approx(0.010 / 2) and math.degrees(co.theta0) == pytest.approx(10.0 / 2)
    sim = SimConfig()
    assert 1 / (sim.dt * sim.control_period) == pytest.approx(125.0)
    assert 1 / (sim.dt * sim.ft_period) == pytest.approx(500.0)


@pytest.mark.parametrize(("section", "limit"), [("", 0.0), ("collection: {tilt0_deg: 1}\n", None),
                                                 ("execution: {tilt_limit_deg: 0.5}\n", 0.5),
                                                 ("execution: {tilt_limit_deg: null}\n", None),
                                                 ("collection: {tilt0_deg: 1}\nexecution: {tilt_limit_deg: null}\n", None)])
def test_tilt_limit_holds_the_tilt_unless_the_data_teach_tilt(write_task, section, limit):
    spec = load_task(write_task(BASE + section))
    assert spec.execution.tilt_limit == (None if limit is None else pytest.approx(math.radians(limit)))
