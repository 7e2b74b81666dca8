"""Entry chamfers: the bevel's shape, that it guides a pin in from past the clearance (and a
sharp edge does not), and the spec field's checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import BASE, line_of
from contact_probe import touches

from insertionctl.geometry.chamfer import REACH, grown
from insertionctl.geometry.outline import polygon_area
from insertionctl.geometry.primitives import BevelledPrism, Wedge
from insertionctl.geometry.socket import socket_parts
from insertionctl.policy.oracle import run_oracle
from insertionctl.pose import Pose
from insertionctl.sim.cell import SimCell
from insertionctl.spec import SpecError, load_task, resolve_task
from insertionctl.spec.fingerprint import spec_dict, spec_hash

MM = 1e-3


def with_chamfer(spec, c: float):
    return dataclasses.replace(spec, socket=dataclasses.replace(spec.socket, chamfer=c))


def test_grown_moves_every_edge_out_by_the_chamfer():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert np.allclose(grown(square, 0.1), [[-0.1, -0.1], [1.1, -0.1], [1.1, 1.1], [-0.1, 1.1]])
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2]])
    g = grown(tri, 0.05)
    # each grown edge lies 0.05 outside its edge's line
    for i in range(3):
        a, b = tri[i], tri[(i + 1) % 3]
        n = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)
        assert n @ (g[i] - a) == pytest.approx(0.05) and n @ (g[(i + 1) % 3] - a) == pytest.approx(0.05)


def test_wedges_fill_exactly_the_board_round_a_square_hole_less_its_bevel():
    """A 10 mm square hole, c = 0.5 mm: the wedges are the board over their footprints, floor
    to top, less the bevel's void, which integrating the grown square's area over its depth
    gives; each reaches past the bevel by the full `REACH`, as nothing else is near."""
    spec = load_task(resolve_task("square_peg"))
    hole = dataclasses.replace(spec.socket.holes[0], profile=dataclasses.replace(
        spec.socket.holes[0].profile, kind="rectangle", width=0.010, height=0.010, corner_radius=0.0))
    c = 0.5 * MM
    socket = dataclasses.replace(spec.socket, holes=(hole,), chamfer=c)
    wedges = [p for p in socket_parts(spec.board, socket) if isinstance(p, Wedge)]
    assert len(wedges) == 4
    s, height = 0.010, wedges[0].z_range[1] - wedges[0].z_low
    void = ((s + 2 * c) ** 3 - s**3) / 6.0 - c * s**2
    feet = sum(polygon_area(w.footprint()) for w in wedges)
    assert feet == pytest.approx((s + 2 * (c + REACH)) ** 2 - s**2, rel=1e-9)
    assert sum(w.volume for w in wedges) == pytest.approx(feet * height - void, rel=1e-9)


def test_a_post_gets_a_bevelled_top_within_its_size():
    """hdmi's tongue (a post 1.5 mm thick) takes a smaller bevel than c, and every edge of its
    top keeps its direction; without a chamfer it is a plain box."""
    spec = load_task(resolve_task("hdmi"))
    posts = [p for p in socket_parts(spec.board, spec.socket) if isinstance(p, BevelledPrism)]
    assert len(posts) == 1
    post = posts[0]
    outline, top = np.asarray(post.outline), np.asarray(post.top)
    bevel = post.z_range[1] - post.z_bevel
    assert 0.0 < bevel <= spec.socket.chamfer
    assert np.allclose(grown(outline, -bevel), top)
    assert polygon_area(top) > 0 and post.volume > 0
    sharp = socket_parts(spec.board, with_chamfer(spec, 0.0).socket)
    assert not any(isinstance(p, BevelledPrism) for p in sharp)


def test_no_chamfer_builds_the_sharp_board():
    spec = load_task(resolve_task("square_peg"))
    parts = socket_parts(spec.board, with_chamfer(spec, 0.0).socket)
    assert not any(isinstance(p, Wedge) for p in parts)
    assert max(p.z_range[1] for p in parts) == 0.0


def _stop_depth(cell, offset: float) -> float:
    """How far below the board's top face (m) the pin tips can be lowered at `offset` (m)
    along the socket's x before they touch; bisection to well under a micrometre."""
    depth = cell.spec.socket.insertion_depth
    low, high = depth - 0.003, depth + 0.003  # lift above the inserted pose: touching, free
    if not touches(cell, cell.inserted_plug @ Pose(np.array([offset, 0.0, low]), np.eye(3))):
        return 0.003
    for _ in range(25):
        mid = 0.5 * (low + high)
        if touches(cell, cell.inserted_plug @ Pose(np.array([offset, 0.0, mid]), np.eye(3))):
            low = mid
        else:
            high = mid
    return depth - high


@pytest.mark.parametrize("c_mm", [0.0, 0.5])
def test_the_pin_meets_a_45_degree_bevel_from_the_clearance_to_the_chamfer(c_mm):
    """square_peg: a square pin, 0.5 mm per side. Offset by d past the clearance, its tips stop
    c - d below the top face (a 45 degree slope); without a chamfer, on the face."""
    spec = with_chamfer(load_task(resolve_task("square_peg")), c_mm * MM)
    clearance, c = spec.plug.clearance, c_mm * MM
    with SimCell(spec, cameras=False) as cell:
        cell.reset(cell.approach_pose(0.05))
        assert _stop_depth(cell, clearance - 0.05 * MM) == 0.003  # within the clearance: free
        for past in (0.1 * MM, 0.25 * MM, 0.4 * MM):
            assert _stop_depth(cell, clearance + past) == pytest.approx(max(0.0, c - past), abs=2e-6)


@pytest.mark.parametrize("task", ["square_peg", "hdmi", "aux"])
def test_a_chamfer_guides_the_oracle_in_from_past_the_clearance(task):
    """Aimed 0.1, 0.2 and 0.3 mm further out than the clearance allows, two trials each: a
    sharp edge holds every pin on the face; a 0.5 mm bevel slides most of them in, through
    the wrist's compliance. Not all: where the slope meets the bore, Bullet's contact between
    the pin's edge and the crease sometimes holds it (docs/decisions/0005-entry-chamfers.md).
    hdmi's shell also has to pass over the receptacle's tongue, whose top is bevelled too."""
    spec = load_task(resolve_task(task))
    inserted = {}
    for c in (0.0, 0.5 * MM):
        with SimCell(with_chamfer(spec, c), cameras=False) as cell:
            results = [r for past in (0.1, 0.2, 0.3)
                       for r in run_oracle(cell, trials=2, seed=5, lateral_offset=spec.plug.clearance + past * MM)]
        assert not any(r.error for r in results)
        inserted[c] = sum(r.success for r in results)
    assert inserted[0.0] == 0 and inserted[0.5 * MM] >= 4, inserted


def test_chamfer_default_and_hash(write_task):
    spec = load_task(write_task(BASE))
    assert spec.socket.chamfer == pytest.approx(0.5 * MM)
    sharp = load_task(write_task(BASE.replace("socket:\n", "socket:\n  chamfer_mm: 0\n").replace("name: t", "name: sharp"),
                                 stem="sharp"))
    # a sharp spec hashes as specs made before the field (no 'chamfer' key), a bevelled one not
    assert "chamfer" not in spec_dict(sharp)["socket"] and spec_dict(spec)["socket"]["chamfer"] == pytest.approx(5e-4)
    assert spec_hash(sharp) != spec_hash(spec)


@pytest.mark.parametrize("value, message", [
    ("1.5", "must be < every hole depth; socket.holes[0] is 1.5 mm deep (got 1.5)"),
    ("-0.1", "must be >= 0 (got -0.1)"),
    ("2.5", "must be <= 2 (got 2.5)"),
])
def test_bad_chamfer_is_one_line_naming_the_field(write_task, value, message):
    text = BASE.replace("socket:\n", f"socket:\n  chamfer_mm: {value}\n").replace("depth_mm: 12", "depth_mm: 1.5")
    with pytest.raises(SpecError) as info:
        load_task(write_task(text))
    (problem,) = info.value.problems
    assert str(problem) == f"t.yaml:{line_of(text, 'chamfer_mm')}: socket.chamfer_mm: {message}"
