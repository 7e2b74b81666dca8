"""The slow approach (`execution.approach`): near the socket's face a step lowers at most the
approach speed times the step period, for the residual policies and the spiral's descent alike;
off by default without touching a stage key; and in the simulator a plug that lands beside the
hole strikes the face with less force."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from insertionctl.spec.errors import SpecError
from insertionctl.policy.base import ApproachBand, ResidualPolicy
from insertionctl.policy.baselines import SpiralPolicy
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.spec import load_task, resolve_task
from insertionctl.spec.fingerprint import spec_dict, spec_hash
from insertionctl.spec.task import Approach

SPEC = load_task(resolve_task("key"))
Z0 = 0.30  # the registered L_final's height (m)
FACE = Z0 + SPEC.socket.insertion_depth  # the TCP's height with the pin tips on the top face
SLOW = Approach(height=0.001, depth=0.001, speed=0.006)


def with_approach(approach, spec=SPEC):
    return dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, approach=approach))


def descent(policy, spec, start_z: float, steps: int) -> list[float]:
    """TCP heights over `steps` steps, each from where the last one was commanded, in free space."""
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, Z0], np.eye(3)))
    here = Pose(np.r_[0.45, 0.0, start_z], np.eye(3))
    policy.start(cell, here)
    heights = [start_z]
    for _ in range(steps):
        obs = Observation(None, None, Wrench(np.zeros(3), np.zeros(3)), here, 0.0)
        here = policy.next_point(cell, obs)
        heights.append(float(here.position[2]))
    return heights


def residual(spec):
    ex = spec.execution
    return ResidualPolicy("straight", lambda obs: np.zeros(6), ex.transition_radius / ex.lowering_rate,
                          needs_images=False)


def test_the_band_slows_only_between_its_height_above_the_face_and_its_depth_below():
    band = ApproachBand(top=FACE + 0.001, bottom=FACE - 0.001, step=0.0005)
    assert band.limit(FACE + 0.010, -0.002) == -0.002  # well above: full step
    # a step from just above may end at most one slow step inside the band, above the face
    assert FACE + 0.0015 + band.limit(FACE + 0.0015, -0.002) == pytest.approx(FACE + 0.0005)
    assert band.limit(FACE + 0.0002, -0.002) == pytest.approx(-0.0005)  # in the band
    assert band.limit(FACE - 0.0012, -0.002) == -0.002  # past it, in the hole
    assert band.limit(FACE, 0.001) == 0.001  # a step that does not lower is left alone


def test_the_residual_policy_crosses_the_face_at_the_approach_speed_and_full_speed_elsewhere():
    spec = with_approach(SLOW)
    ex = spec.execution
    slow_step = SLOW.speed * ex.step_period
    heights = np.array(descent(residual(spec), spec, FACE + 0.010, 12))
    steps = -np.diff(heights)
    in_band = (heights[:-1] <= FACE + SLOW.height + 1e-12) & (heights[:-1] > FACE - SLOW.depth)
    assert in_band.sum() >= 4  # 2 mm of band at 0.48 mm per step
    assert steps[in_band] == pytest.approx(slow_step)
    assert steps[0] == pytest.approx(ex.transition_radius / ex.lowering_rate)  # above it: R / Delta_Z
    # off: R / Delta_Z through the face
    off = -np.diff(descent(residual(SPEC), SPEC, FACE + 0.010, 6))
    assert off == pytest.approx(ex.transition_radius / ex.lowering_rate)


def test_the_spiral_descends_to_its_first_touch_through_the_same_band():
    spec = with_approach(SLOW)
    ex = spec.execution
    spiral = SpiralPolicy(ex.transition_radius / ex.lowering_rate, period=ex.step_period)
    heights = np.array(descent(spiral, spec, FACE + 0.006, 8))
    near = (heights[:-1] <= FACE + SLOW.height + 1e-12) & (heights[:-1] > FACE - SLOW.depth)
    assert near.any() and -np.diff(heights)[near] == pytest.approx(SLOW.speed * ex.step_period)
    plain = SpiralPolicy(ex.transition_radius / ex.lowering_rate, period=ex.step_period)
    assert -np.diff(descent(plain, SPEC, FACE + 0.006, 4)) == pytest.approx(ex.transition_radius / ex.lowering_rate)


def test_off_by_default_keeps_every_stage_key_and_the_yaml_reads_in_mm(tmp_path):
    from insertionctl.spec import load_task as load

    assert SPEC.execution.approach is None
    assert "approach" not in spec_dict(SPEC)["execution"]
    on = with_approach(SLOW)
    assert spec_hash(on) != spec_hash(SPEC)
    text = resolve_task("key").read_text() + "\nexecution:\n  approach: {height_mm: 1.5, speed_mm_s: 8}\n"
    (tmp_path / "key.yaml").write_text(text)
    ap = load(tmp_path / "key.yaml").execution.approach
    assert (ap.height, ap.depth, ap.speed) == pytest.approx((0.0015, 0.001, 0.008))


def test_a_zero_speed_is_refused_naming_the_file_and_the_field(tmp_path):
    from insertionctl.spec import load_task as load

    bad = tmp_path / "key.yaml"
    bad.write_text(resolve_task("key").read_text() + "\nexecution:\n  approach: {speed_mm_s: 0}\n")
    with pytest.raises(SpecError) as err:
        load(bad)
    msg = str(err.value)
    assert "key.yaml" in msg and "execution.approach.speed_mm_s" in msg and "\n" not in msg


@pytest.mark.slow
def test_in_the_simulator_a_plug_landing_beside_the_keyway_strikes_the_face_with_less_force():
    """Aimed 0.5 mm beside the keyway (0.15 mm clearance, no chamfer) the blade lands on the face;
    the peak wrist force of that landing falls when the last millimetre is lowered slowly."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bench/, for the aimed-beside corrector
    from bench.aimed_beside import aimed_beside
    from insertionctl.backend import SimConfig, open_cell
    from insertionctl.evaluate.trials import run_trials

    base = dataclasses.replace(SPEC, evaluation=dataclasses.replace(SPEC.evaluation, timeout=1.5))
    peaks = {}
    for name, approach in (("off", None), ("slow", SLOW)):
        spec = with_approach(approach, base)
        ex = spec.execution
        with open_cell(spec, SimConfig(), cameras=False) as cell:
            policy = ResidualPolicy("aimed_beside", aimed_beside(cell, np.r_[0.0005, 0.0, 0.0], 0.0),
                                    ex.transition_radius / ex.lowering_rate, needs_images=False, corrects_tilt=True)
            rows = run_trials(cell, policy, 3, 0, None)
        assert not any(r["success"] for r in rows)  # it stays on the face either way
        peaks[name] = np.array([r["peak_force_n"] for r in rows])
    assert np.all(peaks["slow"] < 0.6 * peaks["off"]), peaks
