"""Lighting as a scene variation (the paper's illumination experiment): off by default with every
hash unchanged, drawn from its own seed stream so the trials and iterations it lights start
where the unlit ones do, switched within a trial, rendered without sticky renderer state, and
validated like every other field."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from fake_cell import FakeCell
from insertionctl.collect.targets import labeled_plan, unlabeled_plan
from insertionctl.evaluate.trials import run_trials
from insertionctl.evaluate.runner import build_policy
from insertionctl.spec import load_task, resolve_task
from insertionctl.spec.fingerprint import scene_hash, spec_dict, spec_hash
from insertionctl.spec.lighting import NOMINAL, NOMINAL_DIRECTION, Light, light_schedule, lighting_rng, sample_light
from insertionctl.spec.registry import available_tasks
from insertionctl.spec.task import Lighting

LIT = Lighting(direction_spread=math.radians(30), intensity=(0.4, 1.6), ambient=(0.5, 1.5), ambient_off_chance=0.3,
               color_spread=0.2, shadow_chance=0.5, changes=2)


def _with(spec, **sections):
    return dataclasses.replace(spec, **{k: dataclasses.replace(getattr(spec, k), lighting=v) for k, v in sections.items()})


def test_nominal_light_leaves_every_shipped_task_as_it_was():
    for path, _ in available_tasks():
        d = spec_dict(load_task(path))
        assert "lighting" not in d["collection"] and "lighting" not in d["evaluation"], path.stem


def test_evaluation_lighting_is_not_in_the_scene_and_collection_lighting_is():
    spec = load_task(resolve_task("square_peg"))
    at_eval, at_collect = _with(spec, evaluation=LIT), _with(spec, collection=LIT)
    assert scene_hash(at_eval) == scene_hash(spec) and spec_hash(at_eval) != spec_hash(spec)
    assert scene_hash(at_collect) != scene_hash(spec)


def test_stage_keys_retrain_only_for_collection_lighting(tmp_path):
    from insertionctl.learn.recipe import load_recipe
    from insertionctl.pipeline import plan

    path = tmp_path / "r.yaml"
    path.write_text("name: r\ntrain: {image_size: 32, steps: 2}\ncollect: {iterations: 2, unlabeled: 0}\n"
                    "eval: {policies: [delta], trials: 2}\n")
    recipe = load_recipe(path)
    spec = load_task(resolve_task("square_peg"))

    def keys(s):
        return {st.name: st.key for st in plan(s, recipe, tmp_path / "run")}

    plain, at_eval, at_collect = keys(spec), keys(_with(spec, evaluation=LIT)), keys(_with(spec, collection=LIT))
    assert [n for n in plain if plain[n] != at_eval[n]] == ["eval:delta"]
    assert all(plain[n] != at_collect[n] for n in plain)


def test_lights_are_drawn_within_their_bounds_and_from_their_own_seed():
    rng = lighting_rng(0, 7, 3)
    lights = [sample_light(LIT, rng) for _ in range(600)]
    axis = np.array(NOMINAL_DIRECTION) / np.linalg.norm(NOMINAL_DIRECTION)
    angles = [math.degrees(math.acos(np.clip(np.dot(axis, lt.direction), -1, 1))) for lt in lights]
    assert max(angles) <= 30.0 + 1e-6 and np.median(angles) > 12.0  # spread over the cap, not at its axis
    assert all(0.4 <= lt.diffuse <= 1.6 for lt in lights)
    lit = [lt.ambient for lt in lights if lt.ambient > 0]
    assert min(lit) >= 0.5 and max(lit) <= 1.5
    off = sum(lt.ambient == 0 for lt in lights) / len(lights)
    shadows = sum(lt.shadow for lt in lights) / len(lights)
    assert abs(off - 0.3) < 0.07 and abs(shadows - 0.5) < 0.07  # binomial, 600 draws: about 3.5 sd
    assert all(0.8 <= c <= 1.0 for lt in lights for c in lt.color)
    assert sample_light(LIT, lighting_rng(0, 7, 3)) == lights[0] != sample_light(LIT, lighting_rng(0, 7, 4))
    still = sample_light(dataclasses.replace(LIT, direction_spread=0.0), rng)
    assert np.allclose(still.direction, axis)
    schedule = light_schedule(LIT, lighting_rng(1, 7, 0), duration=10.0)
    times = [t for t, _ in schedule]
    assert len(schedule) == 3 and times[0] == 0.0 and times == sorted(times) and times[-1] < 10.0


def test_trials_start_where_the_unlit_ones_do_and_switch_the_light_within(tmp_path):
    spec = load_task(resolve_task("square_peg"))
    plain_cell = FakeCell(spec)
    plain = run_trials(plain_cell, build_policy("oracle", plain_cell), 3, 4, None)
    lit_spec = _with(spec, evaluation=dataclasses.replace(LIT, changes=2))
    cell = FakeCell(lit_spec)
    lit = run_trials(cell, build_policy("oracle", cell), 3, 4, None)
    assert [r["start_offset_mm"] for r in lit] == [r["start_offset_mm"] for r in plain]
    assert [r["start_grip"] for r in lit] == [r["start_grip"] for r in plain]
    assert plain_cell.lights == []
    # per trial: its first light at the start, then the changes that fall before it ends, then nominal again
    ends = [i for i, (_, light) in enumerate(cell.lights) if light is None]
    assert len(ends) == 3
    first = cell.lights[:ends[0]]
    assert len(first) >= 1 and all(isinstance(light, Light) for _, light in first)
    assert len({light for _, light in cell.lights if light is not None}) >= 3  # a new draw per trial


def test_collection_plans_keep_their_targets_and_add_lights():
    spec = load_task(resolve_task("square_peg"))
    lit = _with(spec, collection=LIT)
    final = FakeCell(spec).final_pose
    for make, moves in ((labeled_plan, 2), (unlabeled_plan, 1)):
        a, b = make(spec, final, 0, 5), make(lit, final, 0, 5)
        assert a.lights == () and len(b.lights) == 1 + LIT.changes
        assert [p.position.tolist() + p.rotation.ravel().tolist() for p in (a.start, *a.targets)] == \
            [p.position.tolist() + p.rotation.ravel().tolist() for p in (b.start, *b.targets)]
        assert (a.kinds, a.records, a.grip) == (b.kinds, b.records, b.grip)
        assert all(0.0 <= t < moves * spec.collection.t_max for t, _ in b.lights)


@pytest.fixture(scope="module")
def sim_cell():
    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell

    spec = load_task(resolve_task("square_peg"))
    cell = SimCell(spec, SimConfig(cameras=CameraConfig(size=32)))
    cell.reset(cell.approach_pose(0.02))
    yield cell
    cell.close()


def test_the_renderer_returns_to_the_nominal_light(sim_cell):
    before = sim_cell.render()
    sim_cell.set_lighting(Light())  # the nominal light spelled out renders as the default does
    assert all(np.array_equal(a, b) for a, b in zip(before, sim_cell.render()))
    dark = Light(direction=(0.0, 0.6, 0.8), diffuse=0.3, ambient=0.0, color=(1.0, 0.7, 0.7))
    sim_cell.set_lighting(dark)
    lit = sim_cell.render()
    assert lit[0].mean() < before[0].mean() - 20
    assert lit[0][..., 1].mean() < lit[0][..., 0].mean()  # the red-tinted light
    sim_cell.set_lighting(None)  # TinyRenderer keeps the last coefficients it was given; we must not
    assert all(np.array_equal(a, b) for a, b in zip(before, sim_cell.render()))
    assert NOMINAL == Light()


@pytest.mark.parametrize("field, value, message", [
    ("intensity", "[1.5, 0.5]", "evaluation.lighting.intensity: must be [low, high] with low <= high (got [1.5, 0.5])"),
    ("ambient_off_chance", "1.5", "evaluation.lighting.ambient_off_chance: must be <= 1 (got 1.5)"),
    ("direction_spread_deg", "85", "evaluation.lighting.direction_spread_deg: must be <= 80 (got 85)"),
    ("changes", "-1", "evaluation.lighting.changes: must be >= 0 (got -1)"),
])
def test_bad_lighting_is_one_line_naming_the_field(write_task, field, value, message):
    text = resolve_task("square_peg").read_text() + f"evaluation:\n  lighting:\n    {field}: {value}\n"
    path = write_task(text.replace("name: square_peg", "name: t"))
    r = subprocess.run([sys.executable, "-m", "insertionctl", "validate", str(path)], capture_output=True, text=True)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [line for line in (r.stdout + r.stderr).splitlines() if line.strip()]
    assert any(line.startswith(f"{path.name}:") and line.endswith(message) for line in lines), lines


def test_a_real_cell_refuses_a_task_that_varies_the_light_before_connecting():
    from insertionctl.backend import RealConfig, open_cell
    from insertionctl.files import BadInput
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.robot.ur_config import URConfig

    spec = _with(load_task(resolve_task("square_peg")), evaluation=LIT)
    # the address is never dialled: the refusal comes first (no driver is installed here either)
    with pytest.raises(BadInput, match="evaluation.lighting: a real cell.s light, board and grasp cannot be set"):
        open_cell(spec, RealConfig(URConfig(host="192.0.2.1"), CameraConfig()))


def test_reports_tell_varied_runs_from_plain_ones():
    from insertionctl.evaluate.report import policy_label
    from insertionctl.evaluate.runner import scene_conditions

    spec = load_task(resolve_task("square_peg"))
    assert scene_conditions(spec) == {}
    assert scene_conditions(_with(spec, evaluation=LIT)) == {"conditions": ["lighting"]}
    both = scene_conditions(_with(spec, evaluation=LIT, collection=LIT))
    assert policy_label({"policy": "delta", **both}) == "delta (lighting, data with lighting)"
    assert policy_label({"policy": "delta", "bounded": True}) == "delta (bounded)"
