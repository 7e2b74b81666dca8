"""Grasp angle as a scene variation (the paper's grasp experiment): collection at listed grasp
yaws, each iteration spread about L_final for its own grasp; evaluation at an extra uniform
grasp yaw drawn from its own stream; off by default with every hash unchanged; and the
simulated oracle inserts a plug held 40 deg round."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fake_cell import FakeCell
from insertionctl.collect.episode import run_iteration
from insertionctl.collect.targets import labeled_plan
from insertionctl.correction import correction
from insertionctl.evaluate.runner import build_policy, scene_conditions
from insertionctl.evaluate.trials import run_trials
from insertionctl.spec import SpecError, load_task, resolve_task
from insertionctl.spec.fingerprint import scene_hash, spec_dict, spec_hash
from insertionctl.spec.grip import final_pose_for, nominal_grip
from insertionctl.spec.registry import list_tasks

YAWS = tuple(math.radians(a) for a in (0.0, 15.0, -15.0))


def _with(spec, collection=None, evaluation=None, centre="grasp"):
    c = spec.collection if collection is None else dataclasses.replace(spec.collection, grasp_yaws=collection,
                                                                       grasp_yaws_centre=centre)
    v = spec.evaluation if evaluation is None else dataclasses.replace(spec.evaluation, grasp_yaw=evaluation)
    return dataclasses.replace(spec, collection=c, evaluation=v)


@pytest.fixture(scope="module")
def spec():
    return load_task(resolve_task("square_peg"))


@pytest.mark.parametrize("path", list_tasks(), ids=lambda p: p.stem)
def test_off_by_default_and_out_of_every_shipped_task_hash(path):
    d = spec_dict(load_task(path))
    assert "grasp_yaws" not in d["collection"] and "grasp_yaw" not in d["evaluation"]
    assert "grasp_yaws_centre" not in d["collection"]


def test_only_the_collection_yaws_are_part_of_the_scene(spec):
    assert scene_hash(_with(spec, evaluation=math.radians(45))) == scene_hash(spec)
    assert spec_hash(_with(spec, evaluation=math.radians(45))) != spec_hash(spec)
    assert scene_hash(_with(spec, collection=YAWS)) != scene_hash(spec)
    assert scene_conditions(_with(spec, YAWS, math.radians(45))) == {"conditions": ["grasp_yaw"],
                                                                     "data_conditions": ["grasp_yaws"]}


def test_each_iteration_turns_its_grasp_and_centres_its_draws_on_its_own_l_final(spec):
    final = FakeCell(spec).final_pose
    turned = _with(spec, collection=YAWS)
    for index in range(6):
        plain, plan = labeled_plan(spec, final, 3, index), labeled_plan(turned, final, 3, index)
        yaw = YAWS[index % 3]
        if yaw == 0.0:
            assert plan.grip is None and np.array_equal(plan.targets[0].position, plain.targets[0].position)
            continue
        assert plan.grip.angle[2] == pytest.approx(nominal_grip(spec).angle[2] + yaw)
        own = final_pose_for(spec, final, plan.grip)
        # the same draws, taken about this grasp's L_final instead of the nominal one
        for a, b in zip((plain.start, *plain.targets), (plan.start, *plan.targets)):
            assert np.allclose(correction(final, a), correction(own, b), atol=1e-9)
    assert plain.grip is None  # the plain task never turns its grasp


def test_centred_on_the_nominal_grasp_the_draws_stay_where_a_trial_starts(spec):
    """`grasp_yaws_centre: nominal`: the turned iteration moves through the plain iteration's
    very poses, so its plug arrives turned by the grasp yaw, as in a trial with that grasp."""
    final = FakeCell(spec).final_pose
    turned = _with(spec, collection=YAWS, centre="nominal")
    assert spec_hash(turned) != spec_hash(_with(spec, collection=YAWS))
    for index in (1, 2):
        plain, plan = labeled_plan(spec, final, 3, index), labeled_plan(turned, final, 3, index)
        assert plan.grip.angle[2] == pytest.approx(nominal_grip(spec).angle[2] + YAWS[index])
        for a, b in zip((plain.start, *plain.targets), (plan.start, *plan.targets)):
            assert np.allclose(a.position, b.position) and np.allclose(a.rotation, b.rotation)


def test_centred_on_the_nominal_grasp_the_labels_turn_the_grasp_back(spec):
    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell

    turned = _with(spec, collection=(math.radians(15),), centre="nominal")
    rz = []
    for task in (spec, turned):
        with SimCell(task, SimConfig(cameras=CameraConfig(size=16))) as cell:
            record = run_iteration(cell, labeled_plan(task, cell.final_pose, 0, 0))
        assert not record.unstable and len(record.columns["label"]) > 5
        rz.append(np.median(np.degrees(record.columns["label"][:, 5])))
    # the same poses, labelled about a grasp turned 15 deg: every label turns 15 deg further back
    assert rz[1] - rz[0] == pytest.approx(-15.0, abs=1.0), rz


def test_grasp_yaw_data_centre_on_the_nominal_grasp_unless_told_and_old_keys_hold(write_task):
    base = resolve_task("square_peg").read_text() + "collection:\n  grasp_yaws_deg: [0, 15, -15]\n"
    default = load_task(write_task(base, "square_peg"))
    nominal = load_task(write_task(base + "  grasp_yaws_centre: nominal\n", "square_peg"))
    own = load_task(write_task(base + "  grasp_yaws_centre: grasp\n", "square_peg"))
    assert default.collection.grasp_yaws_centre == "nominal"
    assert spec_hash(default) == spec_hash(nominal) != spec_hash(own)
    # "grasp" was the only behaviour before the field: data collected then keep their key
    assert "grasp_yaws_centre" not in spec_dict(own)["collection"]
    assert spec_dict(nominal)["collection"]["grasp_yaws_centre"] == "nominal"


def test_trials_draw_an_extra_yaw_within_the_bound_from_their_own_stream(spec):
    bound = math.radians(45)
    plain_cell, cell = FakeCell(spec), FakeCell(_with(spec, evaluation=bound))
    plain = run_trials(plain_cell, build_policy("oracle", plain_cell), 12, 4, None)
    turned = run_trials(cell, build_policy("oracle", cell), 12, 4, None)
    assert np.allclose([r["start_offset_mm"] for r in turned], [r["start_offset_mm"] for r in plain], atol=1e-9)
    extra = np.array([t["start_grip"][5] - p["start_grip"][5] for t, p in zip(turned, plain)])
    assert np.allclose([t["start_grip"][:5] for t in turned], [p["start_grip"][:5] for p in plain])
    assert np.abs(extra).max() <= bound and np.ptp(extra) > bound  # spread over the range, both ways


def test_a_collected_iteration_at_15_deg_is_labelled_about_its_own_grasp(spec):
    from insertionctl.backend import SimConfig
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.sim.cell import SimCell

    turned = _with(spec, collection=(math.radians(15),))
    with SimCell(turned, SimConfig(cameras=CameraConfig(size=16))) as cell:
        record = run_iteration(cell, labeled_plan(turned, cell.final_pose, 0, 0))
    rz = np.degrees(record.columns["label"][:, 5])
    assert not record.unstable and len(rz) > 5
    # about its own L_final the labels spread as at yaw 0 (std theta0 = 5 deg); about the
    # nominal one they would all sit near -15 deg
    assert np.abs(rz).max() < 15.0 and abs(np.median(rz)) < 8.0


def test_the_simulated_oracle_inserts_a_plug_held_40_deg_round(spec):
    from insertionctl.sim.cell import SimCell

    turned = _with(spec, evaluation=math.radians(40))
    with SimCell(turned, cameras=False) as cell:
        rows = run_trials(cell, build_policy("oracle", cell), 3, 1, None)
    assert all(r["success"] for r in rows), [r.get("error") for r in rows]
    assert max(abs(r["start_grip"][5]) for r in rows) > math.radians(10)


@pytest.mark.parametrize("section, field, value, message", [
    ("collection", "grasp_yaws_deg", "[0, 95]", "collection.grasp_yaws_deg[1]: must be <= 90 (got 95)"),
    ("collection", "grasp_yaws_deg", "[]", "collection.grasp_yaws_deg: "),
    ("evaluation", "grasp_yaw_deg", "0", "evaluation.grasp_yaw_deg: must be > 0 (got 0)"),
    ("collection", "grasp_yaws_centre", "nominal", "collection.grasp_yaws_centre: needs collection.grasp_yaws_deg"),
    ("collection", "grasp_yaws_centre", "grasp", "collection.grasp_yaws_centre: needs collection.grasp_yaws_deg"),
    ("collection", "grasp_yaws_centre", "hole", "collection.grasp_yaws_centre: "),
])
def test_bad_grasp_yaws_are_one_line_naming_the_field(write_task, section, field, value, message):
    text = resolve_task("square_peg").read_text() + f"{section}:\n  {field}: {value}\n"
    with pytest.raises(SpecError) as e:
        load_task(write_task(text, "square_peg"))
    lines = str(e.value).splitlines()
    assert len(lines) == 1 and message in lines[0], lines
