"""Physics of every shipped task: the oracle inserts, aiming beside the hole does not, and the
simulated gap equals the spec's clearance."""

import numpy as np
import pytest
from contact_probe import touches

from insertionctl.geometry.compound import hole_pieces, post_outlines
from insertionctl.geometry.outline import halfplanes, transform
from insertionctl.policy.oracle import run_oracle
from insertionctl.pose import Pose
from insertionctl.sim.cell import SimCell
from insertionctl.spec import list_tasks, load_task

TASKS = [p.stem for p in list_tasks()]
XDIST_SPREAD_BY = "cell"  # one task per worker at a time (conftest): this module is the suite's largest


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


def _travel_to_wall(spec, u) -> float:
    """How far (m) the pins move along `u` (plug frame) before a wall stops them: every wall
    stands the clearance off, so the wall facing `u` most squarely is met first, after
    clearance / cos(angle between its normal and u); a post's walls face the other way."""
    facing = []
    for hole in spec.socket.holes:
        v = transform([u], (0.0, 0.0), -hole.yaw)[0]  # the direction in the hole frame
        for outline in hole_pieces(hole):
            facing.append(np.max(halfplanes(outline)[0] @ v))
        for outline in post_outlines(hole):
            facing.append(np.max(-halfplanes(outline)[0] @ v))
    return spec.plug.clearance / max(facing)


def test_gap_to_walls_equals_clearance(cell):
    """Plug 2 mm above full insertion: it moves exactly the clearance each way (+-x, +-y)
    before the walls touch it (more where the nearest wall is slanted, see `_travel_to_wall`).

    Measured as travel to first contact rather than as `getClosestPoints` at a positive
    threshold. That query read 0.198 mm instead of 0.400 mm between ac_2pin's second blade
    and one wall box, with a tilted normal, and -0.10 mm at 0.3 mm of travel, where contact
    generation (threshold 0) finds no point at all. Contact generation touches at 0.40 mm
    exactly, as the geometry says."""
    lifted = cell.inserted_plug @ Pose(np.array([0.0, 0.0, 0.002]), np.eye(3))
    cell.reset(cell.approach_pose(0.05))
    assert not touches(cell, lifted)
    for direction in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]):
        u = np.array(direction, dtype=float)
        clearance = _travel_to_wall(cell.spec, u[:2])
        free, stuck = 0.0, 3.0 * clearance
        assert touches(cell, lifted @ Pose(stuck * u, np.eye(3))), f"no wall within {stuck * 1e3:.2f} mm along {direction}"
        for _ in range(20):  # bisection to about 1 um
            mid = 0.5 * (free + stuck)
            if touches(cell, lifted @ Pose(mid * u, np.eye(3))):
                stuck = mid
            else:
                free = mid
        assert abs(free - clearance) < 2e-5, \
            f"travel {free * 1e3:.3f} mm along {direction} vs clearance {clearance * 1e3:.3f} mm"
