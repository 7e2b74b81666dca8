"""A board that moves during the trial (the paper's moving-board experiment): off by default and
out of every hash, one move per trial from its own stream within its bounds, eased and undone
after the trial, refused with a lock; in the simulator the socket, its judge, its picture and
the obstacles on the board move while L_final stays, and the oracle, which sees the socket,
still inserts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fake_cell import FakeCell
from insertionctl.evaluate.runner import build_policy, scene_conditions
from insertionctl.evaluate.trials import run_trials
from insertionctl.pose import Pose
from insertionctl.spec import SpecError, load_task, resolve_task
from insertionctl.spec.board_motion import BoardMove, board_offset
from insertionctl.spec.fingerprint import scene_hash, spec_dict, spec_hash
from insertionctl.spec.registry import list_tasks
from insertionctl.spec.task import BoardMotion

MOTION = BoardMotion(shift=0.003, turn=math.radians(3), start=(0.1, 0.4), duration=0.3)


def _moving(spec, motion=MOTION):
    return dataclasses.replace(spec, evaluation=dataclasses.replace(spec.evaluation, board_motion=motion))


@pytest.fixture(scope="module")
def spec():
    return load_task(resolve_task("square_peg"))


def test_off_by_default_and_evaluation_only(spec):
    for path in list_tasks():
        assert "board_motion" not in spec_dict(load_task(path))["evaluation"], path.stem
    assert scene_hash(_moving(spec)) == scene_hash(spec) and spec_hash(_moving(spec)) != spec_hash(spec)
    assert scene_conditions(_moving(spec)) == {"conditions": ["board_motion"]}


def test_the_offset_turns_about_the_socket_and_eases_in_and_out():
    move = BoardMove(start=0.5, duration=1.0, shift=(0.002, -0.001), turn=math.radians(4))
    pivot = np.array([0.45, 0.02, 0.05])
    assert move.fraction(0.4) == 0.0 and move.fraction(1.0) == pytest.approx(0.5) and move.fraction(2.0) == 1.0
    # smoothstep: slow at both ends, so the board does not jump into a plug in contact
    assert move.fraction(0.55) < 0.05 * 2 and 1 - move.fraction(1.45) < 0.05 * 2
    full = board_offset(move, pivot, 1.0)
    socket = Pose(pivot, np.eye(3))
    moved = full @ socket
    assert np.allclose(moved.position, pivot + [0.002, -0.001, 0.0], atol=1e-12)
    assert math.degrees(math.atan2(moved.rotation[1, 0], moved.rotation[0, 0])) == pytest.approx(4.0)
    assert np.allclose(board_offset(move, pivot, 0.0).position, 0.0, atol=1e-15)


def test_each_trial_moves_its_board_once_within_bounds_and_puts_it_back(spec):
    plain_cell, cell = FakeCell(spec), FakeCell(_moving(spec))
    plain = run_trials(plain_cell, build_policy("oracle", plain_cell), 10, 2, None)
    moved = run_trials(cell, build_policy("oracle", cell), 10, 2, None)
    assert np.allclose([r["start_offset_mm"] for r in moved], [r["start_offset_mm"] for r in plain], atol=1e-9)
    assert plain_cell.board_moves == [] and all("board_move" not in r for r in plain)
    rows = np.array([r["board_move"] for r in moved])
    assert np.abs(rows[:, :2]).max() <= 3.0 and np.abs(rows[:, 2]).max() <= 3.0
    assert np.ptp(rows[:, 0]) > 3.0 and np.ptp(rows[:, 2]) > 3.0  # spread over the range both ways
    assert np.all((rows[:, 3] >= 0.1) & (rows[:, 3] <= 0.4))
    assert cell.board_moves[-1][1] is None and cell.inserted_plug.position.tolist() == \
        plain_cell.inserted_plug.position.tolist()
    assert sum(offset is None for _, offset in cell.board_moves) == 10  # put back after every trial
    assert all(r["success"] for r in moved)  # the oracle reads where the socket went


def test_a_board_with_a_lock_cannot_move(write_task):
    text = resolve_task("lock_3step").read_text() + "\nevaluation:\n  board_motion: {shift_mm: 2}\n"
    if "\nevaluation:" in resolve_task("lock_3step").read_text():
        pytest.skip("lock_3step has an evaluation section")
    with pytest.raises(SpecError) as e:
        load_task(write_task(text, "lock_3step"))
    assert "evaluation.board_motion: cannot move a board with a lock" in str(e.value)


@pytest.mark.parametrize("value, message", [
    ("{start_s: [1.0, 0.5]}", "evaluation.board_motion.start_s: must be [low, high] with low <= high (got [1, 0.5])"),
    ("{shift_mm: 25}", "evaluation.board_motion.shift_mm: must be <= 20 (got 25)"),
    ("{duration_s: 0}", "evaluation.board_motion.duration_s: must be > 0 (got 0)"),
])
def test_bad_board_motion_is_one_line_naming_the_field(write_task, value, message):
    text = resolve_task("square_peg").read_text() + f"evaluation:\n  board_motion: {value}\n"
    with pytest.raises(SpecError) as e:
        load_task(write_task(text, "square_peg"))
    lines = str(e.value).splitlines()
    assert len(lines) == 1 and message in lines[0], lines


def test_in_the_simulator_the_socket_and_its_picture_move_but_l_final_does_not(spec):
    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell

    with SimCell(_moving(spec), SimConfig(cameras=CameraConfig(size=48))) as cell:
        cell.reset(cell.approach_pose(0.02))
        final, home = cell.final_pose, cell.inserted_plug
        before = cell.render()[0].astype(int)
        offset = board_offset(BoardMove(0.0, 1.0, (0.004, 0.0), 0.0), home.position, 1.0)
        cell.move_board(offset)
        assert np.allclose(cell.inserted_plug.position, home.position + [0.004, 0, 0], atol=1e-9)
        assert cell.final_pose is final and cell.lateral_error() > 0  # the plug did not come along
        shifted = cell.render()[0].astype(int)
        cell.move_board(None)
        back = cell.render()[0].astype(int)
        assert np.abs(shifted - before).mean() > 1.0 and np.array_equal(back, before)
        rows = run_trials(cell, build_policy("oracle", cell), 2, 0, None)
    assert all(r["success"] for r in rows), [r.get("error") for r in rows]
    assert all(abs(r["board_move"][0]) > 0 for r in rows)


def test_obstacles_on_the_board_ride_with_it(spec):
    import pybullet as pb

    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell
    from insertionctl.spec.obstacles import Obstacle

    def centres(cell):
        return [np.add(*pb.getAABB(body, physicsClientId=client)) / 2 for client, body, _ in cell._obstacle_bodies]

    box = Obstacle((0.025, 0.0), 0.3, (0.012, 0.010, 0.020), (1.0, 0.0, 0.0, 1.0))
    with SimCell(spec, SimConfig(cameras=CameraConfig(size=48))) as cell:
        cell.set_obstacles([box])
        home = centres(cell)
        assert len(home) == 2  # one in the physics, one in the camera client
        shift = board_offset(BoardMove(0.0, 1.0, (0.004, -0.002), 0.0), cell.inserted_plug.position, 1.0)
        cell.move_board(shift)
        for before, after in zip(home, centres(cell)):
            assert after - before == pytest.approx([0.004, -0.002, 0.0], abs=1e-4)
        cell.set_obstacles([box])  # a box put down on the moved board lands where the others went
        for before, after in zip(home, centres(cell)):
            assert after - before == pytest.approx([0.004, -0.002, 0.0], abs=1e-4)
        cell.move_board(None)
        for before, after in zip(home, centres(cell)):
            assert after == pytest.approx(before, abs=1e-6)
