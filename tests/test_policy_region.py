"""The localization region bounds what a residual policy may command."""

from __future__ import annotations

import numpy as np
import pytest

from insertionctl.policy.region import MARGIN_XY, MARGIN_YAW, SLACK_XY, LeftRegion, Region
from insertionctl.pose import Pose, rotation_from_rotvec, rotvec_from_rotation

DOWN = np.diag([1.0, -1.0, -1.0])  # tool pointing down
START = Pose(np.array([0.45, 0.01, 0.08]), rotation_from_rotvec([0.0, 0.0, 0.3]) @ DOWN)
B_XY, B_THETA = 0.005, np.radians(5.0)


def _turned(pose: Pose, dx, dy, dz, yaw, tilt=0.0) -> Pose:
    return Pose(pose.position + [dx, dy, dz], rotation_from_rotvec([tilt, 0.0, yaw]) @ pose.rotation)


def test_a_command_inside_the_region_is_left_alone():
    region = Region.for_trial(START, B_XY, B_THETA)
    inside = _turned(START, 0.004, -0.003, -0.02, np.radians(4.0), tilt=0.01)
    out = region.clip(inside)
    assert np.allclose(out.position, inside.position) and np.allclose(out.rotation, inside.rotation)
    region.check(inside)


def test_a_runaway_command_is_clipped_to_the_region_edge():
    region = Region.for_trial(START, B_XY, B_THETA)
    wild = _turned(START, 0.026, -0.012, -0.01, np.radians(100.0), tilt=0.02)
    out = region.clip(wild)
    dp = out.position - START.position
    assert dp[:2] == pytest.approx([B_XY + MARGIN_XY, -(B_XY + MARGIN_XY)])
    assert dp[2] == pytest.approx(-0.01)  # height is the lowering law's, not the region's
    dtheta = rotvec_from_rotation(out.rotation @ START.rotation.T)
    assert dtheta[2] == pytest.approx(B_THETA + MARGIN_YAW)
    assert dtheta[0] == pytest.approx(0.02, abs=1e-3)  # the tilt is kept


def test_a_plug_found_outside_stops_the_trial():
    region = Region.for_trial(START, B_XY, B_THETA)
    region.check(_turned(START, B_XY + MARGIN_XY + 0.5 * SLACK_XY, 0.0, 0.0, 0.0))
    with pytest.raises(LeftRegion, match="left the localization region"):
        region.check(_turned(START, 0.0, B_XY + MARGIN_XY + 2 * SLACK_XY, 0.0, 0.0))
    with pytest.raises(LeftRegion):
        region.check(_turned(START, 0.0, 0.0, 0.0, -np.radians(60.0)))


@pytest.mark.parametrize("bounded, stop", [(False, False), (False, True), (True, True)])
def test_a_runaway_corrector_is_held_to_the_region_in_closed_loop(bounded, stop):
    """A corrector that keeps asking for 2 mm and 6 deg more every step, as the runaway networks
    did: with neither bound nor stop it turns the peg far past any localization error; the
    runaway stop (the default) ends the trial just past its margin; bounded holds the commands
    to the region, and the trial ends with the peg inside it."""
    import dataclasses
    import math

    from insertionctl.evaluate.trials import run_trial
    from insertionctl.policy.base import ResidualPolicy
    from insertionctl.sim.cell import SimCell
    from insertionctl.spec.grip import sample_grip
    from insertionctl.spec import load_task, resolve_task

    spec = load_task(resolve_task("square_peg"))
    spec = dataclasses.replace(spec, evaluation=dataclasses.replace(spec.evaluation, timeout=2.0))
    if not stop:
        spec = dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, runaway_stop=None))
    ex, ev = spec.execution, spec.evaluation
    runaway = np.r_[0.002, 0.0, 0.0, 0.0, 0.0, math.radians(6.0)]
    with SimCell(spec, cameras=False) as cell:
        policy = ResidualPolicy("runaway", lambda obs: runaway, ex.transition_radius / ex.lowering_rate,
                                needs_images=False, bounded=bounded)
        trial = run_trial(cell, policy, 0, 0, sample_grip(spec, np.random.default_rng(0)))
        end = cell.observe(images=False).pose
    assert not trial.success
    turned = abs(float(rotvec_from_rotation(end.rotation @ policy_start(spec, trial).rotation.T)[2]))
    if bounded:
        assert trial.error == ""  # clipped at the edge, never pushed out of the region
        assert turned <= ev.b_theta + MARGIN_YAW + math.radians(1.0)
        moved = abs(end.position[0] - policy_start(spec, trial).position[0])
        assert moved <= ev.b_xy + MARGIN_XY + SLACK_XY
    elif stop:
        assert trial.error.startswith("LeftRegion") and "runaway stop" in trial.error
        # it stops at the first step measured past the margin (here sideways), long before 45 deg
        moved = abs(end.position[0] - policy_start(spec, trial).position[0])
        assert ev.b_xy + ex.runaway_stop.beyond_xy < moved <= ev.b_xy + ex.runaway_stop.beyond_xy + 0.0025
        assert turned < math.radians(45.0)
    else:
        assert turned > math.radians(45.0)


def policy_start(spec, trial) -> Pose:
    """The start pose of a trial from what it recorded: L_final shifted by its start offset."""
    from insertionctl.pose import rotation_from_quaternion

    final = Pose(np.array(spec.final_pose.position), rotation_from_quaternion(spec.final_pose.quaternion))
    offset = np.array(trial.start_offset_mm) * 1e-3
    yaw = np.radians(trial.start_yaw_deg)
    return Pose(final.position + offset, rotation_from_rotvec([0.0, 0.0, yaw]) @ final.rotation)


def test_bounded_trials_do_not_resume_into_a_folder_of_unbounded_ones(tmp_path):
    import json

    from insertionctl.evaluate.runner import EvalConfig, prepare_evaluation
    from insertionctl.files import BadInput
    from insertionctl.spec import load_task, resolve_task

    spec = load_task(resolve_task("square_peg"))
    out = tmp_path / "e"
    out.mkdir()
    (out / "trials.jsonl").write_text(json.dumps({"trial": 0, "success": True}) + "\n")
    # an eval folder from before the option: no "bounded" key, so it was unbounded
    (out / "eval.json").write_text(json.dumps({"task": "square_peg", "policy": "straight", "seed": 0, "grasp": "fresh"}))
    prepare_evaluation(EvalConfig(spec, "straight", 2, 0, out, grasp="fresh"))  # the same protocol: resumes
    (out / "eval.json").write_text(json.dumps({"task": "square_peg", "policy": "delta", "seed": 0, "grasp": "fresh",
                                               "checkpoint": None, "regrasp_on_failure": False,
                                               "sequence": ["insert"]}))
    meta = {"task": "square_peg", "policy": "delta", "seed": 0, "grasp": "fresh", "checkpoint": None,
            "regrasp_on_failure": False, "sequence": ["insert"], "bounded": True}
    from insertionctl.evaluate.runner import _check_resume

    with pytest.raises(BadInput, match="bounded False, not True"):
        _check_resume(out, meta)
