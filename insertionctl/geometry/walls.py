"""Thin walls and thin solids as boxes: a shell around a bore, a sleeve, a 2 mm pin.

A convex mesh on a link cannot be thinner than twice Bullet's collision margin (see
`sim.bodies.CONVEX_MARGIN`), and a sleeve's wall is thinner than that; a box has no such limit.
So such a region is covered by boxes laid on its surface: one per edge of the outer polygon,
reaching inwards, and one per edge of each bore, reaching outwards, each as deep as it can go
without leaving the outer polygon or entering a bore. Their union has every face of the true
surface exactly. Where two boxes meet at a vertex they leave a V-shaped notch that opens away
from the surface, and at an acute corner the box ends short of the vertex by depth x cot(angle),
which only blunts the corner. Inside, what no box reaches stays hollow; contacts happen on the
surface.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from insertionctl.geometry.outline import halfplanes, inradius, intersect_convex, polygon_area
from insertionctl.geometry.primitives import Box, Part, extrude

# Convex meshes with a smaller inradius than this are built from boxes: Bullet's 1 mm margin on
# a link, plus room for the shrunk mesh to keep its shape.
THIN_MESH = 0.0012  # m
_AREA = 1e-14  # m^2; overlaps smaller than this are rounding
_STEPS = 30  # bisection steps on a box's depth


def _inside(points, poly, tol: float = 1e-10) -> bool:
    n, h = halfplanes(poly)
    return bool(np.all(np.asarray(points) @ n.T <= h + tol))


def _rect(a, b, normal, depth: float, start: float, end: float) -> np.ndarray:
    """CCW rectangle on segment a->b between fractions of its length, `depth` along `normal`."""
    u = (b - a) / np.linalg.norm(b - a)
    p0, p1 = a + start * u, a + end * u
    q0, q1 = p0 + depth * normal, p1 + depth * normal
    quad = np.array([p0, p1, q1, q0])
    return quad if polygon_area(quad) > 0 else quad[::-1]


def _deepest(make, fits, limit: float) -> float:
    lo, hi = 0.0, limit
    if fits(make(hi)):
        return hi
    for _ in range(_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(make(mid)) else (lo, mid)
    return lo


def _clear_of(rect, bores) -> bool:
    return all(len(x := intersect_convex(rect, q)) < 3 or polygon_area(x) < _AREA for q in bores)


def _box(rect: np.ndarray, z_low: float, z_high: float) -> Box:
    e0, e1 = rect[1] - rect[0], rect[2] - rect[1]
    centre = rect.mean(axis=0)
    return Box((float(np.linalg.norm(e0)) / 2.0, float(np.linalg.norm(e1)) / 2.0, (z_high - z_low) / 2.0),
               (float(centre[0]), float(centre[1]), (z_high + z_low) / 2.0), float(np.arctan2(e0[1], e0[0])), wall=True)


def wall_boxes(outer: np.ndarray, bores: list[np.ndarray], z_low: float, z_high: float,
               min_depth: float = 1e-5) -> list[Box]:
    """Boxes over [z_low, z_high] covering the surface of convex `outer` minus the convex
    `bores` inside it (m); with no bores, of the solid `outer`."""
    outer = np.asarray(outer, dtype=float)
    limit = float(np.ptp(outer, axis=0).max())
    n_out, _ = halfplanes(outer)
    boxes = []
    for i, (a, b) in enumerate(zip(outer, np.roll(outer, -1, axis=0))):
        inward = -n_out[i]
        length = float(np.linalg.norm(b - a))
        # an acute corner pulls the box's end back along the edge, so it stays inside
        cot = []
        for prev, nxt in ((n_out[i - 1], n_out[i]), (n_out[(i + 1) % len(outer)], n_out[i])):
            cos_interior = -float(prev @ nxt)  # interior angle between the two edges' lines
            sin_interior = float(np.sqrt(max(0.0, 1.0 - cos_interior**2)))
            cot.append(max(0.0, cos_interior / max(sin_interior, 1e-12)))

        def make(d, a=a, b=b, inward=inward, length=length, cot=cot):
            return _rect(a, b, inward, d, cot[0] * d, length - cot[1] * d)

        def fits(r):
            # a box pulled back to nothing along its edge has no area, so it is clear of every
            # bore however deep it reaches: it would stand as a zero-width blade across them
            return polygon_area(r) > _AREA and _inside(r, outer) and _clear_of(r, bores)

        d = _deepest(make, fits, min(limit, length / max(sum(cot), 1e-12)))
        if d > min_depth:
            boxes.append(_box(make(d), z_low, z_high))
    for k, bore in enumerate(bores):
        bore = np.asarray(bore, dtype=float)
        others = bores[:k] + bores[k + 1:]
        n_b, _ = halfplanes(bore)
        for i, (a, b) in enumerate(zip(bore, np.roll(bore, -1, axis=0))):
            length = float(np.linalg.norm(b - a))

            def make(d, a=a, b=b, n=n_b[i], length=length):
                return _rect(a, b, n, d, 0.0, length)

            def fits(r, others=others):
                return _inside(r, outer) and _clear_of(r, others)

            d = _deepest(make, fits, limit)
            if d <= min_depth:
                continue
            # past the bore's corners the wall goes on: a longer box is a truer one, since Bullet
            # rounds a box's corners by its margin once a side is shorter than twice that
            for end in (0, 1):
                def longer(x, d=d, a=a, b=b, n=n_b[i], length=length, end=end):
                    return _rect(a, b, n, d, -x if end == 0 else 0.0, length + (x if end == 1 else 0.0))
                x = _deepest(longer, fits, limit)
                a, b = (a - x * (b - a) / length, b) if end == 0 else (a, b + x * (b - a) / length)
                length = float(np.linalg.norm(b - a))
            boxes.append(_box(make(d, a, b, n_b[i], length), z_low, z_high))
    return boxes


def solid_parts(outline: np.ndarray, z_low: float, z_high: float) -> list[Part]:
    """A convex solid over [z_low, z_high] (a post, a key rib): one Box, marked a wall where it
    is thinner than the margin; one convex mesh; or, too thin for a mesh, boxes on its surface."""
    part = extrude(outline, z_low, z_high)
    if isinstance(part, Box):
        return [replace(part, wall=min(part.half_extents[:2]) < THIN_MESH)]
    if inradius(outline) >= THIN_MESH:
        return [part]
    return wall_boxes(outline, [], z_low, z_high)
