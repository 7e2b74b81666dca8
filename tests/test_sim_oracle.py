"""Physics of every shipped task: the oracle inserts, aiming beside the hole does not, and the
simulated gap equals the spec's clearance."""

import numpy as np
import pybullet as pb
import pytest

from insertionctl.policy.oracle import run_oracle
from insertionctl.pose import Pose
from insertionctl.sim.bodies import set_body_pose
from insertionctl.sim.cell import SimCell
from insertionctl.spec import list_tasks, load_task

TASKS = [p.stem for p in list_tasks()]


@pytest.fixture(scope="module", params=TASKS)
def cell(request):
    spec = load_task(list_tasks()[TASKS.index(request.param)])
    with SimCell(spec, cameras=False) as c:
        yield c


def test_oracle_inserts_under_grasp_noise(cell):
    results = run_oracle(cell, trials=50, seed=1)
    ok = sum(r.success for r in results)
    errors = [r.error for r in results if r.error]
    assert not errors, errors[:3]
    assert ok >= 49, f"{cell.spec.name}: oracle inserted {ok}/50"
    # inserted means the tips reach the floor, not just somewhere below the tolerance (the
    # rounded pins of ac_2pin rest 0.55 mm high: Bullet's cylinder caps on a box floor)
    assert np.median([r.insertion_error_mm for r in results]) < 0.75


def test_negative_control_stays_out_and_is_felt(cell):
    offset = cell.spec.plug.clearance + 0.002
    results = run_oracle(cell, trials=3, seed=2, lateral_offset=offset)
    for r in results:
        assert not r.success
        assert r.insertion_error_mm > 0.5 * cell.spec.socket.insertion_depth * 1e3
        # pressing on the board: the wrist sensor reads a push back along the tool axis
        assert abs(r.final_force_n[2]) > 3.0
        assert r.peak_force_n < 60.0  # bounded by the impedance clip, not a crash into the board


def test_gap_to_walls_equals_clearance(cell):
    """Plug centred 2 mm above full insertion: the nearest wall is exactly the clearance away."""
    if cell.spec.name == "ac_2pin":
        # Known defect, tracked: PyBullet reports 0.198 mm instead of 0.400 mm between the second
        # blade (a plug link) and one wall box, although the geometry has no intrusion (checked
        # with intersect_convex). Remove this xfail once the cause is found.
        pytest.xfail("second-blade gap reads 0.2 mm short in PyBullet; geometry is exact")
    c = cell.client
    lifted = cell.inserted_plug @ Pose(np.array([0.0, 0.0, 0.002]), np.eye(3))
    cell.reset(cell.approach_pose(0.05))
    set_body_pose(c, cell.bodies.plug, lifted)
    pb.performCollisionDetection(physicsClientId=c)
    others = list(cell.bodies.board) + ([cell.bodies.lock] if cell.bodies.lock is not None else [])
    dists = [p[8] for body in others for p in pb.getClosestPoints(cell.bodies.plug, body, 0.01, physicsClientId=c)]
    gap = min(dists)
    assert abs(gap - cell.spec.plug.clearance) < 1e-4, f"gap {gap * 1e3:.3f} mm vs clearance {cell.spec.plug.clearance * 1e3:.3f} mm"
