"""Obstacles as a scene variation (the paper's distractors): off by default with every hash
unchanged, boxes placed clear of the socket, of each other and on the board, from their own
seed stream, built in the physics and the camera client and taken away again."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pybullet as pb
import pytest

from fake_cell import FakeCell
from insertionctl.collect.targets import labeled_plan
from insertionctl.evaluate.runner import build_policy
from insertionctl.evaluate.trials import run_trials
from insertionctl.spec import load_task, resolve_task
from insertionctl.spec.fingerprint import scene_hash, spec_dict, spec_hash
from insertionctl.spec.obstacles import Obstacle, obstacle_rng, sample_obstacles
from insertionctl.spec.registry import available_tasks
from insertionctl.spec.task import Obstacles

MANY = Obstacles(count=(2, 6), size=(0.008, 0.020), height=(0.005, 0.030), keep_out=0.025, reach=0.070,
                 colors=((1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0)))


def _with(spec, **sections):
    return dataclasses.replace(spec, **{k: dataclasses.replace(getattr(spec, k), obstacles=v) for k, v in sections.items()})


def test_no_obstacles_leaves_every_shipped_task_as_it_was():
    for path, _ in available_tasks():
        d = spec_dict(load_task(path))
        assert "obstacles" not in d["collection"] and "obstacles" not in d["evaluation"], path.stem


def test_evaluation_obstacles_are_not_in_the_scene_and_collection_obstacles_are():
    spec = load_task(resolve_task("square_peg"))
    assert scene_hash(_with(spec, evaluation=MANY)) == scene_hash(spec) != scene_hash(_with(spec, collection=MANY))
    assert spec_hash(_with(spec, evaluation=MANY)) != spec_hash(spec)


def test_boxes_stand_clear_of_the_socket_each_other_and_the_board_edge():
    spec = load_task(resolve_task("usb"))
    origin = np.asarray(spec.socket.position)
    counts = []
    for i in range(200):
        boxes = sample_obstacles(MANY, spec.board, spec.socket, obstacle_rng(3, 7, i))
        counts.append(len(boxes))
        for k, o in enumerate(boxes):
            d = float(np.hypot(*(np.asarray(o.center) - origin)))
            assert d - o.radius >= MANY.keep_out - 1e-12 and d <= MANY.reach + 1e-12
            assert abs(o.center[0]) + o.radius <= spec.board.size[0] / 2
            assert abs(o.center[1]) + o.radius <= spec.board.size[1] / 2
            assert 0.008 <= o.size[0] <= 0.020 and 0.005 <= o.size[2] <= 0.030 and o.rgba in MANY.colors
            for other in boxes[:k]:
                assert np.hypot(*(np.asarray(o.center) - np.asarray(other.center))) >= o.radius + other.radius
    assert min(counts) >= 2 and max(counts) == 6 and len(set(counts)) >= 4
    assert sample_obstacles(MANY, spec.board, spec.socket, obstacle_rng(3, 7, 0)) == \
        sample_obstacles(MANY, spec.board, spec.socket, obstacle_rng(3, 7, 0))


def test_trials_with_obstacles_start_where_the_bare_ones_do():
    spec = load_task(resolve_task("square_peg"))
    bare_cell = FakeCell(spec)
    bare = run_trials(bare_cell, build_policy("oracle", bare_cell), 3, 2, None)
    cell = FakeCell(_with(spec, evaluation=MANY))
    busy = run_trials(cell, build_policy("oracle", cell), 3, 2, None)
    assert [r["start_offset_mm"] for r in busy] == [r["start_offset_mm"] for r in bare]
    # per trial: its own boxes, then a bare board again
    placed, cleared = cell.obstacles[0::2], cell.obstacles[1::2]
    assert len(placed) == 3 and all(len(p) >= 2 for p in placed) and cleared == [()] * 3
    assert len(set(placed)) == 3 and bare_cell.obstacles == []


def test_collection_plans_carry_their_boxes():
    spec = load_task(resolve_task("square_peg"))
    final = FakeCell(spec).final_pose
    assert labeled_plan(spec, final, 0, 1).obstacles == ()
    plan = labeled_plan(_with(spec, collection=MANY), final, 0, 1)
    assert len(plan.obstacles) >= 2
    assert np.allclose(plan.start.position, labeled_plan(spec, final, 0, 1).start.position)


def test_the_cell_builds_the_boxes_where_they_were_drawn_and_takes_them_away():
    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell

    spec = load_task(resolve_task("square_peg"))
    cell = SimCell(spec, SimConfig(cameras=CameraConfig(size=48)))
    try:
        cell.reset(cell.approach_pose(0.02))
        before = cell.render()
        n_physics = pb.getNumBodies(physicsClientId=cell.client)
        box = Obstacle((0.025, 0.0), 0.3, (0.012, 0.010, 0.020), (1.0, 0.0, 0.0, 1.0))
        cell.set_obstacles([box])
        assert pb.getNumBodies(physicsClientId=cell.client) == n_physics + 1
        body = cell._obstacle_bodies[0][1]
        lo, hi = pb.getAABB(body, physicsClientId=cell.client)
        top = spec.board.position[2]
        assert hi[2] == pytest.approx(top + 0.020, abs=1e-4) and lo[2] == pytest.approx(top, abs=1e-4)
        assert (lo[0] + hi[0]) / 2 == pytest.approx(spec.board.position[0] + 0.025, abs=1e-4)
        seen = cell.render()
        assert any(not np.array_equal(a, b) for a, b in zip(before, seen))  # the cameras see it
        red = [(img[..., 0].astype(int) - img[..., 1]).max() for img in seen]
        assert max(red) > 150
        cell.set_obstacles(())
        assert pb.getNumBodies(physicsClientId=cell.client) == n_physics
        assert all(np.array_equal(a, b) for a, b in zip(before, cell.render()))
    finally:
        cell.close()


@pytest.mark.parametrize("body, message", [
    ("count: [4, 2]", "evaluation.obstacles.count: must be [low, high] with low <= high (got [4, 2])"),
    ("reach_mm: 20", "evaluation.obstacles.reach_mm: must be > keep_out_mm 25 (got 20)"),
    ("keep_out_mm: 10\n    reach_mm: 60", "evaluation.obstacles.keep_out_mm: must be >= 21.213, the plug body's half "
                                           "diagonal plus the start's reach b_xy (got 10)"),
    ("colors: [plaid]", "evaluation.obstacles.colors[0]: unknown colour 'plaid'"),
])
def test_bad_obstacles_are_one_line_naming_the_field(write_task, body, message):
    text = resolve_task("square_peg").read_text() + f"evaluation:\n  obstacles:\n    {body}\n"
    path = write_task(text.replace("name: square_peg", "name: t"))
    r = subprocess.run([sys.executable, "-m", "insertionctl", "validate", str(path)], capture_output=True, text=True)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [line for line in (r.stdout + r.stderr).splitlines() if line.strip()]
    assert any(line.startswith(f"{path.name}:") and message in line for line in lines), lines
