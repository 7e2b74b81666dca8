"""The runaway stop (`execution.runaway_stop`, on by default): a residual policy's trial stops as
a failure once its TCP is past the region the localization error allows, by the stop's margin;
it never clips a correction; its turn limit widens with the evaluation's grasp yaw and is left
out where a round plug turns freely; and in the simulator it ends a runaway early while the
oracle inserts as before."""

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from insertionctl.policy.base import ResidualPolicy
from insertionctl.policy.region import LeftRegion
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.spec import load_task, resolve_task
from insertionctl.spec.errors import SpecError
from insertionctl.spec.fingerprint import spec_dict, spec_hash
from insertionctl.spec.task import RunawayStop

SPEC = load_task(resolve_task("usb"))
START = Pose(np.r_[0.45, 0.0, 0.33], np.diag([1.0, -1.0, -1.0]))


def follow(asked: np.ndarray, spec=SPEC, steps: int = 60) -> tuple[list[Pose], Exception | None]:
    """Commanded points of a policy asking for `asked` (m, rad) at every step, each measured
    exactly where the last one was commanded, in free space above the board."""
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, 0.30], START.rotation))
    ex = spec.execution
    policy = ResidualPolicy("asked", lambda obs: asked, ex.transition_radius / ex.lowering_rate, needs_images=False)
    policy.start(cell, START)
    here, points = START, []
    try:
        for _ in range(steps):
            here = policy.next_point(cell, Observation(None, None, Wrench(np.zeros(3), np.zeros(3)), here, 0.0))
            here = Pose(np.r_[here.position[:2], START.position[2]], here.rotation)  # stay at the start height
            points.append(here)
    except LeftRegion as exc:
        return points, exc
    return points, None


def with_stop(spec, stop=dataclasses.MISSING, grasp_yaw=None):
    ex = spec.execution if stop is dataclasses.MISSING else dataclasses.replace(spec.execution, runaway_stop=stop)
    return dataclasses.replace(spec, execution=ex,
                               evaluation=dataclasses.replace(spec.evaluation, grasp_yaw=grasp_yaw))


def test_on_by_default_a_sideways_runaway_stops_past_the_margin_and_is_never_clipped():
    stop = SPEC.execution.runaway_stop
    assert stop is not None and stop.beyond_xy == pytest.approx(0.005) and stop.beyond_yaw == pytest.approx(math.radians(15))
    points, err = follow(np.r_[0.001, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert err is not None and "left the localization region and the runaway stop's margin" in str(err)
    offsets = [p.position[0] - START.position[0] for p in points]
    assert np.diff(offsets) == pytest.approx(0.001)  # every correction applied in full up to the stop
    limit = SPEC.evaluation.b_xy + stop.beyond_xy
    assert offsets[-1] > limit and offsets[-2] <= limit + 1e-9  # it stops at the first pose past it


def test_null_lets_a_runaway_run_and_a_turn_stops_past_b_theta_plus_the_grasp_yaw():
    _, err = follow(np.r_[0.001, 0.0, 0.0, 0.0, 0.0, 0.0], with_stop(SPEC, None))
    assert err is None
    turn = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, math.radians(3.0)]
    points, err = follow(turn)
    assert err is not None and len(points) == 7  # 20 deg of turn allowed (5 + 15): stopped measured at 21
    points, err = follow(turn, with_stop(SPEC, grasp_yaw=math.radians(45)))
    assert err is not None and len(points) == 22  # a turned grasp widens it by its 45 deg: 65, stopped at 66
    _, err = follow(turn, with_stop(SPEC, RunawayStop(beyond_xy=0.005, beyond_yaw=None)))
    assert err is None


@pytest.mark.parametrize("task, free", [("dc12v", True), ("aux", True), ("round_peg", True), ("usb", False),
                                        ("key", False), ("lock_3step", False)])
def test_the_turn_is_left_alone_only_where_a_round_plug_turns_freely(task, free):
    spec = load_task(resolve_task(task))
    assert spec.socket.turn_is_free() is free
    turn = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, math.radians(3.0)]
    _, err = follow(turn, spec, steps=30)
    assert (err is None) is free


def test_a_round_hole_with_a_post_off_its_axis_holds_the_turn():
    spec = load_task(resolve_task("dc12v"))
    hole = spec.socket.holes[0]
    moved = dataclasses.replace(hole, posts=(dataclasses.replace(hole.posts[0], offset=(0.001, 0.0)),))
    assert not dataclasses.replace(spec.socket, holes=(moved,)).turn_is_free()


def test_in_the_yaml_it_reads_in_mm_and_deg_and_null_is_off(tmp_path):
    from insertionctl.spec import load_task as load

    base = resolve_task("usb").read_text()
    (tmp_path / "usb.yaml").write_text(base + "\nexecution:\n  runaway_stop: {beyond_mm: 8, beyond_deg: 30}\n")
    stop = load(tmp_path / "usb.yaml").execution.runaway_stop
    assert (stop.beyond_xy, stop.beyond_yaw) == pytest.approx((0.008, math.radians(30)))
    (tmp_path / "usb.yaml").write_text(base + "\nexecution:\n  runaway_stop: null\n")
    off = load(tmp_path / "usb.yaml")
    assert off.execution.runaway_stop is None and spec_hash(off) != spec_hash(SPEC)
    assert spec_dict(SPEC)["execution"]["runaway_stop"] == {"beyond_xy": pytest.approx(0.005),
                                                            "beyond_yaw": pytest.approx(math.radians(15))}
    (tmp_path / "usb.yaml").write_text(base + "\nexecution:\n  runaway_stop: {beyond_mm: -1}\n")
    with pytest.raises(SpecError) as e:
        load(tmp_path / "usb.yaml")
    lines = str(e.value).splitlines()
    assert len(lines) == 1 and "usb.yaml" in lines[0] and "execution.runaway_stop.beyond_mm" in lines[0], lines


@pytest.mark.slow
def test_in_the_simulator_a_runaway_ends_early_as_left_region_and_the_oracle_still_inserts():
    from insertionctl.backend import SimConfig, open_cell
    from insertionctl.correction import correction
    from insertionctl.evaluate.trials import run_trials
    from insertionctl.policy.oracle import oracle_target

    spec = SPEC
    ex = spec.execution
    step = ex.transition_radius / ex.lowering_rate
    with open_cell(spec, SimConfig(), cameras=False) as cell:
        away = ResidualPolicy("away", lambda obs: np.r_[0.002, 0.0, 0.0, 0.0, 0.0, math.radians(3.0)], step,
                              needs_images=False, corrects_tilt=True)
        ran = run_trials(cell, away, 2, 0, None)
        oracle = ResidualPolicy("oracle", lambda obs: correction(oracle_target(cell), obs.pose), step,
                                needs_images=False, corrects_tilt=True)
        inserted = run_trials(cell, oracle, 2, 0, None)
    assert all(not r["success"] and r["error"].startswith("LeftRegion") for r in ran)
    assert all(r["time_s"] < 2.0 < spec.evaluation.timeout for r in ran)  # stopped, not timed out
    # where it stopped is recorded: the cell is intact after a stop for leaving the region
    assert all(r["lateral_error_mm"] > 5.0 and math.isfinite(r["yaw_error_deg"]) for r in ran)
    assert all(r["success"] and not r.get("error") for r in inserted)
