"""Holes that are not one convex shape: lobes (non-convex outlines) and posts (islands in the
hole, a bore in the pin), checked on the geometry alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from contact_probe import touches

from insertionctl.geometry.compound import bore_outlines, hole_pieces, pin_pieces, post_outlines
from insertionctl.geometry.outline import halfplanes, intersect_convex, point_in_convex, polygon_area, transform
from insertionctl.geometry.plug import plug_parts
from insertionctl.geometry.primitives import Box
from insertionctl.geometry.walls import wall_boxes
from insertionctl.spec import load_task
from insertionctl.spec.fingerprint import spec_dict
from insertionctl.spec.task import Lobe, Pin, Profile

MM = 1e-3
ROOT = Path(__file__).resolve().parents[1]


def _inside_any(p, polys, tol=0.0):
    """Whether each point (or the one point) lies inside the union of convex `polys`."""
    pts = np.atleast_2d(p)
    inside = np.zeros(len(pts), dtype=bool)
    for q in polys:
        n, h = halfplanes(q)
        inside |= np.all(pts @ n.T < h - tol, axis=1)
    return inside if np.ndim(p) > 1 else bool(inside[0])


def _distance_to_outside(p, polys, probes=48) -> float:
    """Distance (m) from `p` to the nearest point outside the union of `polys`, along rays."""
    a = np.linspace(0, 2 * np.pi, probes, endpoint=False)
    u = np.column_stack([np.cos(a), np.sin(a)])
    lo, hi = np.zeros(probes), np.full(probes, 0.02)
    for _ in range(30):
        mid = (lo + hi) / 2
        inside = _inside_any(p + mid[:, None] * u, polys)
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    return float(lo.min())


@pytest.mark.parametrize("task", ["rj45", "key"])  # polygonal: no facet error to allow for
def test_a_lobed_pin_is_the_hole_eroded_by_the_clearance(task):
    """Every point of the pin lies at least the clearance inside the hole, and every point more
    than the clearance inside the hole belongs to the pin: no groove where a lobe joins."""
    spec = load_task(f"tasks/{task}.yaml")
    (hole, pin), = [(h, p) for h, p in zip(spec.socket.holes, spec.plug.pins) if h.lobes]
    c = spec.plug.clearance
    holes, pins = hole_pieces(hole), pin_pieces(pin)
    lo, hi = np.vstack(holes).min(axis=0), np.vstack(holes).max(axis=0)
    rng = np.random.default_rng(0)
    checked_in = checked_out = 0
    for p in rng.uniform(lo, hi, size=(300, 2)):
        if not _inside_any(p, holes):
            assert not _inside_any(p, pins)
            continue
        depth = _distance_to_outside(p, holes)
        if _inside_any(p, pins):
            assert depth >= c - 2e-6, f"pin point {p} only {depth * 1e3:.3f} mm inside the hole"
            checked_in += 1
        elif depth > c + 0.05 * MM:
            pytest.fail(f"point {p} is {depth * 1e3:.3f} mm inside the hole but not in the pin")
        else:
            checked_out += 1
    assert checked_in > 50 and checked_out > 5


def test_wall_boxes_cover_the_surface_and_stay_out_of_the_bores():
    outer = np.array([[-6, -4], [6, -4], [6, 2], [3, 4], [-3, 4], [-6, 2]], dtype=float) * MM
    bores = [np.array([[-4.5, -2], [-2.5, -2], [-2.5, 1], [-4.5, 1]]) * MM,
             np.array([[1, -1], [4, -1], [4, 0.5], [1, 0.5]]) * MM]
    boxes = wall_boxes(outer, bores, 0.0, 0.01)
    feet = [b.footprint() for b in boxes]
    for f in feet:
        assert all(point_in_convex(v, outer, -1e-9) for v in f), "a box leaves the outline"
        for bore in bores:
            x = intersect_convex(f, bore)
            assert len(x) < 3 or polygon_area(x) < 1e-12, "a box enters a bore"
    # every face, outer and of each bore, is covered just beside it
    for poly, side in [(outer, -1.0)] + [(b, 1.0) for b in bores]:
        normals, _ = halfplanes(poly)
        for (a, b), n in zip(zip(poly, np.roll(poly, -1, axis=0)), normals):
            for t in np.linspace(0.02, 0.98, 15):
                p = a + t * (b - a) + side * 2e-6 * n
                assert _inside_any(p, feet), f"face point {p} is not covered"


def _crosses(p, q, poly, tol=1e-6) -> bool:
    """Whether segment p-q runs more than `tol` (m) through convex `poly` shrunk by `tol`."""
    n, h = halfplanes(poly)
    lo, hi = 0.0, 1.0
    for ni, hi_ in zip(n, h - tol):
        a, b = float(ni @ p) - hi_, float(ni @ (q - p))  # inside where a + t b < 0
        if abs(b) < 1e-15:
            if a >= 0:
                return False
        elif b > 0:
            hi = min(hi, -a / b)
        else:
            lo = max(lo, -a / b)
    return (hi - lo) * float(np.linalg.norm(q - p)) > tol


def test_a_flat_trapezoid_shell_has_no_blade_across_its_bore():
    # a Micro-B-like shell: its slanted sides meet the bottom at acute corners, and a box on a
    # slanted side pulled back by both corners reaches zero length before it leaves the outline
    outer = np.array([[-3.35, -0.825], [3.35, -0.825], [2.75, 0.825], [-2.75, 0.825]]) * MM
    bore = np.array([[-2.6, -0.2], [2.6, -0.2], [2.6, 0.6], [-2.6, 0.6]]) * MM
    boxes = wall_boxes(outer, [bore], 0.0, 0.005)
    for b in boxes:
        assert min(b.half_extents[:2]) > 1e-7, f"a degenerate box {b}"
        f = b.footprint()
        assert not any(_crosses(f[i], f[(i + 1) % 4], bore) for i in range(4)), f"a box crosses the bore: {b}"


def _task_files_with_posts() -> list[str]:
    from insertionctl.spec import list_tasks

    paths = [str(p) for p in list_tasks()] + sorted(str(p) for p in (ROOT / "bench" / "heldout").glob("*.yaml"))
    return [p for p in paths if any(h.posts for h in load_task(p).socket.holes)]


@pytest.mark.parametrize("path", _task_files_with_posts(), ids=lambda p: Path(p).stem)
def test_inserted_no_plug_part_stands_in_a_post(path):
    # the plug's bores are derived from the posts, so any overlap is the builder's own error; a
    # shipped or held-out connector whose oracle cannot insert is the symptom
    spec = load_task(path)
    posts = [transform(p, hole.offset, hole.yaw) for hole in spec.socket.holes for p in post_outlines(hole)]
    for part in plug_parts(spec.plug)[:-1]:  # the body stands above the socket
        f = part.footprint()
        for post in posts:
            x = intersect_convex(f, post)
            assert len(x) < 3 or polygon_area(x) < 1e-12, f"{part} overlaps a post"
            assert not any(_crosses(f[i], f[(i + 1) % len(f)], post) for i in range(len(f))), f"{part} crosses a post"


def test_a_post_stands_in_the_hole_and_its_bore_runs_through_the_pin():
    spec = load_task("tasks/power_cord.yaml")
    hole, pin = spec.socket.holes[0], spec.plug.pins[0]
    c = spec.plug.clearance
    for post, bore in zip(post_outlines(hole), bore_outlines(pin.bores, pin.inset)):
        n, h = halfplanes(bore)
        # each bore wall stands exactly the clearance off the post's nearest vertex
        assert np.min(h[:, None] - n @ post.T, axis=1) == pytest.approx(np.full(len(h), c), abs=1e-9)
    parts = plug_parts(spec.plug)[:-1]
    length = pin.length
    assert all(p.z_range == pytest.approx((0.0, length)) for p in parts)
    centre = np.array(hole.posts[2].offset)
    assert not any(point_in_convex(centre, p.footprint()) for p in parts), "the bore is filled"


def test_empty_lobes_and_posts_leave_the_fingerprint_as_it_was():
    plain = spec_dict(load_task("tasks/usb.yaml"))
    assert "lobes" not in plain["socket"]["holes"][0] and "bores" not in plain["plug"]["pins"][0]
    assert "segments" not in plain["socket"]["holes"][0] and "segments" not in plain["plug"]["pins"][0]
    lobed = spec_dict(load_task("tasks/rj45.yaml"))
    assert lobed["socket"]["holes"][0]["lobes"] and lobed["plug"]["pins"][0]["lobes"]
    coarse = spec_dict(load_task("tasks/dc12v.yaml"))
    assert coarse["socket"]["holes"][0]["segments"] == coarse["plug"]["pins"][0]["segments"] == 8


def test_a_lobe_along_a_whole_side_widens_the_pin_there():
    square = Profile("rectangle", 10 * MM, 4 * MM)
    lobe = Lobe(Profile("rectangle", 10 * MM, 2 * MM), (0.0, 3 * MM), 0.0)  # the hole becomes 10 x 6
    pins = pin_pieces(Pin(square, (0.0, 0.0), 0.0, 0.01, 0.5 * MM, (lobe,)))
    top = max(v[1] for p in pins for v in p)
    bottom = min(v[1] for p in pins for v in p)
    assert (top, bottom) == pytest.approx((3.5 * MM, -1.5 * MM))
    assert not _inside_any(np.array([0.0, 3.6 * MM]), pins)
    # the seam at y = 2 mm is solid
    assert all(_inside_any(np.array([x, 2 * MM]), pins) for x in np.linspace(-4.4, 4.4, 9) * MM)


def test_a_thin_wall_is_exact_on_the_base_and_too_many_thin_boxes_are_refused():
    import pybullet as pb

    from insertionctl.pose import Pose
    from insertionctl.sim.bodies import MAX_COMPOUND_CHILDREN, create_body
    from insertionctl.sim.exceptions import SceneError

    client = pb.connect(pb.DIRECT)
    try:
        # a 0.4 mm wall turned 45 deg, 0.3 mm from a wall: on a link Bullet's margin would round it
        wall = Box((0.0002, 0.0002, 0.005), (0.05, 0.0, 0.0), np.pi / 4, wall=True)
        body = create_body(client, [wall, Box((0.005, 0.005, 0.005), (0.0, 0.0, 0.0))], Pose.identity(), [1, 1, 1, 1],
                           mass=0.01, visual=False)
        reach = 0.0002 * np.sqrt(2)
        block = create_body(client, [Box((0.01, 0.01, 0.01), (0.05 + reach + 0.0003 + 0.01, 0.0, 0.0))], Pose.identity(),
                            [1, 1, 1, 1], visual=False)
        pb.performCollisionDetection(physicsClientId=client)
        gap = min(p[8] for p in pb.getClosestPoints(body, block, 0.005, physicsClientId=client))
        assert gap == pytest.approx(0.0003, abs=1e-9)
        thin = [Box((0.0002, 0.002, 0.005), (0.01 * i, 0.0, 0.0), 0.0, wall=True) for i in range(MAX_COMPOUND_CHILDREN + 1)]
        with pytest.raises(SceneError, match="thin wall"):
            create_body(client, thin, Pose.identity(), [1, 1, 1, 1], mass=0.01, visual=False)
        thick = thin[:MAX_COMPOUND_CHILDREN] + [Box((0.002, 0.002, 0.005), (0.5, 0.0, 0.0), 0.0, wall=True)]
        assert create_body(client, thick, Pose.identity(), [1, 1, 1, 1], mass=0.01, visual=False) >= 0
    finally:
        pb.disconnect(client)


KEYED = "bench/heldout/xlr3_keyed.yaml"  # a round shell with a key groove around three contacts


def test_a_bored_pin_keeps_its_lobe_as_a_rib_clear_of_the_bores():
    spec = load_task(KEYED)
    pin = spec.plug.pins[0]
    feet = [p.footprint() for p in plug_parts(spec.plug)[:-1]]
    c = spec.plug.clearance
    # the groove is 2.5 mm wide, from the bore out to y = 8.95 mm: the rib is it less the clearance
    assert _inside_any(np.array([0.0, 8.4 * MM]), feet) and _inside_any(np.array([0.9 * MM, 8.6 * MM]), feet)
    assert not _inside_any(np.array([0.0, 8.95 * MM - c + 0.01 * MM]), feet)
    assert not _inside_any(np.array([1.25 * MM - c + 0.01 * MM, 8.4 * MM]), feet)
    for bore in bore_outlines(pin.bores, pin.inset):
        assert not any(len(x := intersect_convex(f, bore)) >= 3 and polygon_area(x) > 1e-12 for f in feet)


def _first_contact_turn(cell) -> float:
    """How far (rad) the plug, 2 mm above full insertion, turns about its axis before it touches."""
    from insertionctl.pose import Pose, rotation_from_rotvec

    lifted = cell.inserted_plug @ Pose(np.array([0.0, 0.0, 0.002]), np.eye(3))
    cell.reset(cell.approach_pose(0.05))
    free, stuck = 0.0, np.radians(10.0)
    assert not touches(cell, lifted) and touches(cell, lifted @ Pose(np.zeros(3), rotation_from_rotvec([0, 0, stuck])))
    for _ in range(16):
        mid = 0.5 * (free + stuck)
        turned = lifted @ Pose(np.zeros(3), rotation_from_rotvec([0, 0, mid]))
        free, stuck = (free, mid) if touches(cell, turned) else (mid, stuck)
    return free


def test_the_key_rib_stops_a_turn_the_contacts_alone_would_allow():
    from insertionctl.sim.cell import SimCell

    turns = {}
    for path in (KEYED, "bench/heldout/xlr3.yaml"):
        with SimCell(load_task(path), cameras=False) as cell:
            turns[path] = np.degrees(_first_contact_turn(cell))
    # the rib's outer corner (0.95, 8.65) mm meets the groove's side at x = 1.25 mm
    corner = np.hypot(0.95, 8.65)
    expected = np.degrees(np.arcsin(1.25 / corner) - np.arctan2(0.95, 8.65))
    assert turns[KEYED] == pytest.approx(expected, abs=0.05)
    assert turns["bench/heldout/xlr3.yaml"] > 1.5 * turns[KEYED]  # there the contacts' bores stop it
