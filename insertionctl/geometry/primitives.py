"""Collision primitives that PyBullet handles exactly: boxes, z-axis cylinders, convex prisms.

Every part is extruded along z and turned only about z. Lengths in metres, angles in radians;
`position` is the part's centre in its parent frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

from insertionctl.geometry.outline import polygon_area, transform

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

CYLINDER_FOOTPRINT_SEGMENTS = 128  # footprint polygon of a cylinder, inscribed in its circle


@dataclass(frozen=True)
class Box:
    half_extents: Vec3  # (m)
    position: Vec3  # (m)
    yaw: float = 0.0  # about z (rad)
    # part of a thin wall: built where Bullet's collision margin can be zeroed (sim.bodies)
    wall: bool = False

    @property
    def volume(self) -> float:
        """(m^3)"""
        hx, hy, hz = self.half_extents
        return 8.0 * hx * hy * hz

    @property
    def z_range(self) -> tuple[float, float]:
        return self.position[2] - self.half_extents[2], self.position[2] + self.half_extents[2]

    def footprint(self) -> np.ndarray:
        """(4, 2) CCW rectangle in the parent frame (m)."""
        hx, hy = self.half_extents[0], self.half_extents[1]
        return transform([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]], self.position[:2], self.yaw)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder with its axis along z."""

    radius: float  # (m)
    half_length: float  # (m)
    position: Vec3  # (m)

    @property
    def volume(self) -> float:
        """(m^3), of the true cylinder."""
        return 2.0 * np.pi * self.radius**2 * self.half_length

    @property
    def z_range(self) -> tuple[float, float]:
        return self.position[2] - self.half_length, self.position[2] + self.half_length

    def footprint(self, segments: int = CYLINDER_FOOTPRINT_SEGMENTS) -> np.ndarray:
        """(segments, 2) CCW polygon inscribed in the cross-section, parent frame (m)."""
        a = np.arange(segments) * 2.0 * np.pi / segments
        return np.column_stack([np.cos(a), np.sin(a)]) * self.radius + np.asarray(self.position[:2])


@dataclass(frozen=True)
class Prism:
    """A convex polygon extruded along z; no rotation of its own (vertices carry it)."""

    vertices: tuple[Vec2, ...]  # convex, CCW, relative to position's (x, y) (m)
    half_height: float  # (m)
    position: Vec3  # (m)

    @property
    def volume(self) -> float:
        """(m^3)"""
        return polygon_area(self.vertices) * 2.0 * self.half_height

    @property
    def z_range(self) -> tuple[float, float]:
        return self.position[2] - self.half_height, self.position[2] + self.half_height

    def footprint(self) -> np.ndarray:
        """(N, 2) CCW polygon in the parent frame (m)."""
        return np.asarray(self.vertices, dtype=float) + np.asarray(self.position[:2])


class _ConvexMesh:
    """A convex solid given by `vertices()` and outward `triangles()`."""

    @property
    def position(self) -> Vec3:
        """Centroid of the vertices (m): where the part is, for grouping by place."""
        return tuple(float(x) for x in self.vertices().mean(axis=0))

    @property
    def volume(self) -> float:
        """(m^3), by the divergence theorem over the outward triangles."""
        v = self.vertices()
        return float(sum(np.dot(v[i], np.cross(v[j], v[k])) for i, j, k in self.triangles()) / 6.0)


@dataclass(frozen=True)
class Wedge(_ConvexMesh):
    """One edge's share of a hole with an entry chamfer: the board between a hole edge `inner`
    and its offset `outer`, from `z_low` (the hole floor) up to the bevel. The bevel's profile
    is `knots`, (fraction of the way from `inner` to `outer`, height) from the foot (0, z) to
    the top (1, z), convex. So the hole's wall below the bevel and the bevel are one convex
    part, with no seam or ledge where they meet. Its end faces lie on the corner bisectors,
    which it shares with the neighbouring edges' wedges."""

    inner: tuple[Vec2, Vec2]  # the hole edge a -> b (parent frame, m)
    outer: tuple[Vec2, Vec2]  # the same edge moved outwards by the chamfer (m)
    z_low: float  # (m)
    knots: tuple[tuple[float, float], ...]  # (fraction, z (m)), from the foot to the top

    @property
    def z_bevel(self) -> float:
        """Where the bevel meets the hole wall (m)."""
        return self.knots[0][1]

    def vertices(self) -> np.ndarray:
        """(2k + 4, 3): inner a, b at z_low; a, b at each knot; outer a, b at z_low (m)."""
        (a, b), (oa, ob) = (np.asarray(x, dtype=float) for x in self.inner), (np.asarray(x, dtype=float) for x in self.outer)
        rows = [[*a, self.z_low], [*b, self.z_low]]
        for f, z in self.knots:
            rows += [[*(a + f * (oa - a)), z], [*(b + f * (ob - b)), z]]
        rows += [[*oa, self.z_low], [*ob, self.z_low]]
        return np.array(rows)

    def triangles(self) -> list[tuple[int, int, int]]:
        """The faces as triangles, each wound counter-clockwise seen from outside."""
        k = len(self.knots)
        top, lo_a, lo_b = 2 * k, 2 * k + 2, 2 * k + 3  # index of the last knot's a; outer bottom a, b
        loops = [(0, 1, lo_b, lo_a), (0, 1, 3, 2), (lo_a, lo_b, top + 1, top)]  # bottom, hole wall, outer wall
        loops += [(2 * m + 2, 2 * m + 3, 2 * m + 5, 2 * m + 4) for m in range(k - 1)]  # the bevel's faces
        loops += [(0, *range(2, 2 * k + 2, 2), lo_a), (1, *range(3, 2 * k + 2, 2), lo_b)]  # the ends
        return _outward_fans(self.vertices(), loops)

    @property
    def z_range(self) -> tuple[float, float]:
        return self.z_low, self.knots[-1][1]

    def footprint(self) -> np.ndarray:
        """(4, 2) CCW trapezoid between the hole edge and its offset (parent frame, m)."""
        (a, b), (oa, ob) = self.inner, self.outer
        quad = np.array([a, oa, ob, b], dtype=float)
        return quad if polygon_area(quad) > 0 else quad[::-1]


@dataclass(frozen=True)
class BevelledPrism(_ConvexMesh):
    """A post with a chamfered top: the convex polygon `outline` from `z_low` up to `z_bevel`,
    then a 45-degree slant in to `top` (the outline moved inwards, vertex for vertex) at `z_high`."""

    outline: tuple[Vec2, ...]  # convex, CCW (parent frame, m)
    top: tuple[Vec2, ...]  # the same vertices moved inwards (m)
    z_low: float  # (m)
    z_bevel: float  # (m)
    z_high: float  # (m)

    def vertices(self) -> np.ndarray:
        """(3n, 3): the outline at z_low, the outline at z_bevel, the top at z_high (m)."""
        o, t = np.asarray(self.outline, dtype=float), np.asarray(self.top, dtype=float)
        col = lambda z, n: np.full((n, 1), z)  # noqa: E731
        return np.vstack([np.hstack([o, col(self.z_low, len(o))]), np.hstack([o, col(self.z_bevel, len(o))]),
                          np.hstack([t, col(self.z_high, len(t))])])

    def triangles(self) -> list[tuple[int, int, int]]:
        n = len(self.outline)
        loops = [tuple(range(n)), tuple(range(2 * n, 3 * n))]  # bottom and top
        for i in range(n):
            j = (i + 1) % n
            loops += [(i, j, n + j, n + i), (n + i, n + j, 2 * n + j, 2 * n + i)]  # side, slant
        return _outward_fans(self.vertices(), loops)

    @property
    def z_range(self) -> tuple[float, float]:
        return self.z_low, self.z_high

    def footprint(self) -> np.ndarray:
        return np.asarray(self.outline, dtype=float)


def _outward_fans(v: np.ndarray, loops) -> list[tuple[int, int, int]]:
    """Fan triangles of the planar convex faces `loops` (vertex indices in order round each
    face) of a convex solid, each wound counter-clockwise seen from outside."""
    centre = v.mean(axis=0)
    out = []
    for loop in loops:
        for m in range(1, len(loop) - 1):
            i, j, k = loop[0], loop[m], loop[m + 1]
            normal = np.cross(v[j] - v[i], v[k] - v[i])
            out.append((i, j, k) if normal @ (v[i] - centre) > 0 else (i, k, j))
    return out


Part = Union[Box, Cylinder, Prism, Wedge, BevelledPrism]


def extrude(poly, z_low: float, z_high: float) -> Part:
    """The convex polygon `poly` (parent frame, m) extruded over [z_low, z_high]: a Box when it
    is a rectangle (PyBullet's box is cheaper than a convex mesh), else a Prism."""
    p = np.asarray(poly, dtype=float)
    zc, hz = (z_low + z_high) / 2.0, (z_high - z_low) / 2.0
    centre = p.mean(axis=0)
    if len(p) == 4:
        e = np.roll(p, -1, axis=0) - p
        lengths = np.linalg.norm(e, axis=1)
        cos_turn = np.einsum("ij,ij->i", e, np.roll(e, -1, axis=0)) / (lengths * np.roll(lengths, -1))
        if np.all(np.abs(cos_turn) < 1e-9):
            yaw = float(np.arctan2(e[0, 1], e[0, 0]))
            return Box((lengths[0] / 2.0, lengths[1] / 2.0, hz), (centre[0], centre[1], zc), yaw)
    verts = tuple((float(x), float(y)) for x, y in p - centre)
    return Prism(verts, hz, (float(centre[0]), float(centre[1]), zc))
