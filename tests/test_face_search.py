"""The face search (`execution.face_search_mm`): a press that stops lowering walks a spiral that
covers its disc, a drop is held, the spiral's end hands back to the network; and in the
simulator it finds a keyway that a loop aiming 0.3 mm along it never enters."""

import dataclasses
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from insertionctl.policy.base import ResidualPolicy
from insertionctl.policy.face_search import DROP, STALL_STEPS, FaceSearch
from insertionctl.pose import Pose
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.spec import load_task, resolve_task
from insertionctl.spec.fingerprint import spec_dict, spec_hash

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bench/, for the aimed-beside corrector

FACE_Z = 0.32
CENTRE = np.r_[0.45, 0.01]


def at(xy, z=FACE_Z) -> Pose:
    return Pose(np.r_[xy, z], np.eye(3))


def walk(search: FaceSearch, steps: int, z=FACE_Z, pressed=True) -> list:
    """`steps` calls from the plug where the search last put it (CENTRE before that)."""
    out, here = [], CENTRE
    for _ in range(steps):
        p = search.step(at(here, z), pressed)
        out.append(p)
        here = here if p is None else p.xy
    return out


def test_a_press_that_keeps_lowering_is_left_to_the_network():
    s = FaceSearch(0.0006, 0.00015)
    assert all(s.step(at(CENTRE, FACE_Z - k * 2 * DROP), True) is None for k in range(3 * STALL_STEPS))


def test_a_stalled_press_walks_a_spiral_whose_turns_cover_the_disc():
    radius, clearance = 0.0006, 0.00015
    s = FaceSearch(radius, clearance)
    points = walk(s, 200)
    # the first press sets its height; STALL_STEPS more without a drop make the stall
    assert points[:STALL_STEPS] == [None] * STALL_STEPS
    first = points[STALL_STEPS:]
    path = [p.xy - CENTRE for p in first[:first.index(None)]]  # the first search, to where it hands back
    r = np.linalg.norm(path, axis=1)
    assert len(path) > 5 and r.max() <= radius + 1e-12 and np.all(np.diff(r) >= -1e-12)
    # every point of the disc lies within a clearance of the path: a plug off by that much is over the hole
    rng = np.random.default_rng(0)
    probes = rng.uniform(-radius, radius, (400, 2))
    probes = probes[np.linalg.norm(probes, axis=1) <= radius]
    a, b = np.array([np.zeros(2)] + path[:-1]), np.array(path)
    for q in probes:
        t = np.clip(np.einsum("ij,ij->i", q - a, b - a) / np.maximum(np.einsum("ij,ij->i", b - a, b - a), 1e-18), 0, 1)
        assert np.min(np.linalg.norm(a + t[:, None] * (b - a) - q, axis=1)) <= clearance * 1.05
    # each step is about one pitch long: the contact step (0.6 mm by default) never cuts it
    assert np.max(np.linalg.norm(np.diff(np.array(path), axis=0), axis=1)) <= 1.1 * 2 * clearance


def test_the_spiral_ends_and_the_network_steps_again():
    s = FaceSearch(0.0003, 0.0002)
    points = walk(s, 60)
    searching = [p is not None for p in points]
    first_end = searching.index(False, STALL_STEPS)
    assert any(searching[:first_end]) and not searching[first_end]
    assert s.searches >= 2  # stalled again from where the network left it: a second search


def test_a_drop_while_searching_is_held_there():
    s = FaceSearch(0.0006, 0.00015)
    points = walk(s, STALL_STEPS + 3)
    found = points[-1].xy
    held = s.step(at(found, FACE_Z - 2 * DROP), True)  # it fell in here
    assert held is not None and held.xy == pytest.approx(found)
    later = s.step(at(found + 1e-5, FACE_Z - 2 * DROP), True)  # pushed aside: brought back
    assert later.xy == pytest.approx(found)


def test_an_unload_step_does_not_end_the_press_but_two_do():
    s = FaceSearch(0.0006, 0.00015)
    for k in range(STALL_STEPS):  # every other step below contact_force, as unload_every 2 gives
        assert s.step(at(CENTRE), pressed=k % 2 == 0) is None
    assert s.step(at(CENTRE), True) is not None
    s.reset()
    for k in range(3 * STALL_STEPS):  # a plug that keeps leaving contact never searches
        assert s.step(at(CENTRE), pressed=k % 3 == 0) is None


def _policy_steps(face_search, steps: int):
    spec = load_task(resolve_task("key"))
    ex = dataclasses.replace(spec.execution, face_search=face_search)
    spec = dataclasses.replace(spec, execution=ex)
    z0 = FACE_Z - spec.socket.insertion_depth
    cell = SimpleNamespace(spec=spec, final_pose=Pose(np.r_[0.45, 0.0, z0], np.eye(3)))
    turned = Pose(np.r_[0.45, 0.0, FACE_Z], np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ np.diag([1.0, -1, -1]))
    asked = np.r_[1e-5, 0.0, 0.0, 0.0, 0.0, 0.001]  # a small steady correction: the network's fixed point
    policy = ResidualPolicy("asked", lambda obs: asked, ex.transition_radius / ex.lowering_rate, needs_images=False)
    policy.start(cell, turned)
    obs = Observation(None, None, Wrench(np.r_[0.0, 0.0, -5.0], np.zeros(3)), turned, 0.0)
    return turned, [policy.next_point(cell, obs) for _ in range(steps)]


def test_the_policy_hands_its_lateral_step_to_the_search_and_keeps_the_networks_turn():
    start, off = _policy_steps(None, STALL_STEPS + 4)
    assert all(p.position[:2] - start.position[:2] == pytest.approx([1e-5, 0.0], abs=1e-9) for p in off)
    _, on = _policy_steps(0.0006, STALL_STEPS + 4)
    assert on[0].position[:2] - start.position[:2] == pytest.approx([1e-5, 0.0], abs=1e-9)
    searching = on[STALL_STEPS:]
    assert len({tuple(np.round(p.position[:2], 9)) for p in searching}) == len(searching)  # it moves every step
    assert all(np.linalg.norm(p.position[:2] - start.position[:2]) <= 0.0006 + 1e-9 for p in searching)
    # the yaw the network asks for is still applied: the search is sideways only
    assert all(p.rotation == pytest.approx(q.rotation, abs=1e-12) for p, q in zip(searching, off[STALL_STEPS:]))
    assert not np.allclose(searching[0].rotation, start.rotation)


def test_on_by_default_and_off_hashes_as_a_spec_from_before_the_field():
    spec = load_task(resolve_task("key"))
    assert spec.execution.face_search == pytest.approx(0.0006)
    off = dataclasses.replace(spec, execution=dataclasses.replace(spec.execution, face_search=None))
    assert spec_hash(off) != spec_hash(spec)
    # left out of the hashed spec while off, as a spec written before the field
    assert "face_search" in spec_dict(spec)["execution"] and "face_search" not in spec_dict(off)["execution"]


def test_null_in_yaml_turns_it_off(tmp_path):
    text = resolve_task("key").read_text() + "\nexecution:\n  face_search_mm: null\n"
    (tmp_path / "key.yaml").write_text(text)
    assert load_task(tmp_path / "key.yaml").execution.face_search is None


@pytest.mark.slow
def test_in_the_simulator_the_search_finds_the_keyway_a_biased_loop_misses():
    from bench.aimed_beside import aimed_beside
    from insertionctl.backend import SimConfig, open_cell
    from insertionctl.evaluate.trials import run_trials

    base = load_task(resolve_task("key"))
    results = {}
    for face_search in (None, 0.0006):
        spec = dataclasses.replace(base, execution=dataclasses.replace(base.execution, face_search=face_search))
        ex = spec.execution
        with open_cell(spec, SimConfig(), cameras=False) as cell:
            # the true correction, 0.3 mm off along the keyway
            policy = ResidualPolicy("aimed_beside", aimed_beside(cell, np.r_[0.0, 0.0003, 0.0], 0.0),
                                    ex.transition_radius / ex.lowering_rate, needs_images=False, corrects_tilt=True)
            results[face_search] = run_trials(cell, policy, 2, 0, None)
    assert [r["success"] for r in results[None]] == [False, False]
    assert all(r["lateral_error_mm"] > 0.25 for r in results[None])  # it stayed where it aimed
    assert [r["success"] for r in results[0.0006]] == [True, True]
