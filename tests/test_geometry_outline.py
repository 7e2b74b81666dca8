"""Hole and pin outlines against the true profile shapes, and the polygon tools (metres)."""

import numpy as np
import pytest

from insertionctl.geometry.outline import (
    clip_halfplane,
    gap_per_side,
    halfplanes,
    hole_outline,
    intersect_convex,
    is_convex_ccw,
    min_gap,
    pin_outline,
    polygon_area,
    transform,
)
from insertionctl.geometry.plug import pin_parts
from insertionctl.spec.task import Pin, Profile

MM = 1e-3
EPS = 1e-9  # m
CLEARANCES = [0.1 * MM, 0.3 * MM, 0.5 * MM, 1.0 * MM]

PROFILES = {
    "rectangle": Profile("rectangle", 10 * MM, 6 * MM),
    # corner radius between the clearances, so both the arc and the sharp-corner inset are used
    "rounded_rectangle": Profile("rounded_rectangle", 12 * MM, 8 * MM, corner_radius=0.8 * MM),
    "stadium": Profile("stadium", 14 * MM, 6 * MM),
    "circle": Profile("circle", 8 * MM, 8 * MM),
    "half_circle": Profile("half_circle", 10 * MM, 5 * MM),
    "trapezoid": Profile("trapezoid", 10 * MM, 6 * MM, top_width=6 * MM),
    "polygon": Profile("polygon", 10 * MM, 8 * MM, vertices=(
        (-5 * MM, -4 * MM), (3 * MM, -4 * MM), (5 * MM, 0.0), (1 * MM, 4 * MM), (-4 * MM, 2 * MM))),
}

# Outward normals of each profile's true flat sides.
FLAT_NORMALS = {
    "rectangle": [(1, 0), (0, 1), (-1, 0), (0, -1)],
    "rounded_rectangle": [(1, 0), (0, 1), (-1, 0), (0, -1)],
    "stadium": [(0, 1), (0, -1)],
    "circle": [],
    "half_circle": [(0, -1)],
    "trapezoid": "all",
    "polygon": "all",
}


def true_core(profile: Profile) -> tuple[np.ndarray, float]:
    """(core points, radius) of a rounded-polygon profile: true shape = core (+) disc(radius)."""
    w, h = profile.width, profile.height
    if profile.kind == "circle":
        return np.zeros((1, 2)), w / 2
    if profile.kind == "stadium":
        r = min(w, h) / 2
        e = np.array([w / 2 - r, h / 2 - r])
        return np.array([-e, e]), r
    if profile.kind in ("rectangle", "rounded_rectangle"):
        r = profile.corner_radius if profile.kind == "rounded_rectangle" else 0.0
        x, y = w / 2 - r, h / 2 - r
        return np.array([[-x, -y], [x, -y], [x, y], [-x, y]]), r
    if profile.kind == "trapezoid":
        t = profile.top_width / 2
        return np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [t, h / 2], [-t, h / 2]]), 0.0
    return np.array(profile.vertices), 0.0


def true_depth(profile: Profile, x: np.ndarray) -> np.ndarray:
    """Exact distance (m) from points inside the true shape to its boundary (negative outside)."""
    x = np.asarray(x, dtype=float)
    if profile.kind == "half_circle":
        centre = np.array([0.0, -profile.height / 2])
        return np.minimum(profile.width / 2 - np.linalg.norm(x - centre, axis=1), x[:, 1] + profile.height / 2)
    core, r = true_core(profile)
    a, b = core, np.roll(core, -1, axis=0)
    d = b - a
    dd = np.maximum(np.einsum("sk,sk->s", d, d), 1e-300)
    t = np.clip(np.einsum("psk,sk->ps", x[:, None] - a, d) / dd, 0, 1)
    dist = np.min(np.linalg.norm(x[:, None] - (a + t[..., None] * d), axis=2), axis=1)
    if len(core) >= 3:
        n, off = halfplanes(core)
        inside = np.min(off[:, None] - n @ x.T, axis=0)
        dist = np.where(inside >= 0, -inside, dist)
    return r - dist


def true_support(profile: Profile, normals: np.ndarray) -> np.ndarray:
    """Exact support function h(n) = max over the true shape of n . x."""
    if profile.kind == "half_circle":
        w, h = profile.width, profile.height
        centre = np.array([0.0, -h / 2])
        corners = np.array([[-w / 2, -h / 2], [w / 2, -h / 2]])
        return np.where(normals[:, 1] >= 0, normals @ centre + w / 2, np.max(normals @ corners.T, axis=1))
    core, r = true_core(profile)
    return np.max(normals @ core.T, axis=1) + r


def flat_edges(profile: Profile, outline: np.ndarray) -> np.ndarray:
    n, _ = halfplanes(outline)
    spec = FLAT_NORMALS[profile.kind]
    if spec == "all":
        return np.ones(len(n), dtype=bool)
    want = np.array(spec, dtype=float).reshape(-1, 2)
    return np.any(np.abs(n @ want.T - 1.0) < 1e-12, axis=1)


@pytest.mark.parametrize("kind", PROFILES)
def test_hole_outline_circumscribes_true_shape(kind):
    profile = PROFILES[kind]
    hole = hole_outline(profile)
    assert is_convex_ccw(hole)
    n, off = halfplanes(hole)
    # Every wall line touches the true shape (tangent or flat) and none cuts into it.
    np.testing.assert_allclose(off, true_support(profile, n), atol=1e-15)
    assert np.all(true_depth(profile, hole) <= 1e-15)


@pytest.mark.parametrize("kind", PROFILES)
def test_flat_sides_match_profile(kind):
    profile = PROFILES[kind]
    hole = hole_outline(profile)
    flat = flat_edges(profile, hole)
    expected = len(hole) if FLAT_NORMALS[kind] == "all" else len(FLAT_NORMALS[kind])
    assert flat.sum() == expected


@pytest.mark.parametrize("clearance", CLEARANCES)
@pytest.mark.parametrize("kind", PROFILES)
def test_pin_gap_is_the_clearance(kind, clearance):
    profile = PROFILES[kind]
    hole, pin = hole_outline(profile), pin_outline(profile, clearance)
    assert is_convex_ccw(pin)
    gaps = gap_per_side(pin, hole)
    flat = flat_edges(profile, hole)
    np.testing.assert_allclose(gaps[flat], clearance, atol=EPS)
    assert np.all(gaps >= clearance - EPS)
    assert min_gap(pin, hole) >= clearance - EPS
    # Inscribed in the exact inset: every vertex is exactly `clearance` inside the true shape.
    np.testing.assert_allclose(true_depth(profile, pin), clearance, atol=EPS)


@pytest.mark.parametrize("clearance", CLEARANCES)
@pytest.mark.parametrize("kind", ["rectangle", "rounded_rectangle", "stadium", "circle"])
def test_exact_pin_primitives_keep_the_clearance(kind, clearance):
    """Box / Cylinder pins measured analytically against every wall of the hole outline."""
    profile = PROFILES[kind]
    pin = Pin(profile, (2 * MM, -1 * MM), 0.4, 20 * MM)
    hole = transform(hole_outline(profile), pin.offset, pin.yaw)
    n, off = halfplanes(hole)
    gaps = []
    for part in pin_parts(pin, clearance, 0.0, pin.length):
        if hasattr(part, "radius"):
            gaps.append(off - n @ np.asarray(part.position[:2]) - part.radius)
        else:
            gaps.append(np.min(off[:, None] - n @ part.footprint().T, axis=1))
    gaps = np.min(gaps, axis=0)
    np.testing.assert_allclose(gaps[flat_edges(profile, hole_outline(profile))], clearance, atol=EPS)
    assert np.all(gaps >= clearance - EPS)
    if kind != "rounded_rectangle" or clearance < profile.corner_radius:
        # Exact arcs touch every tangent wall at exactly the clearance.
        np.testing.assert_allclose(gaps, clearance, atol=EPS)


@pytest.mark.parametrize("clearance", CLEARANCES)
def test_circle_pin_prism_against_16_gon_wall(clearance):
    """The round pin's prism has its vertices on the inset circle, each facing a wall facet
    that is tangent to the hole circle: the gap is the clearance at every facet."""
    profile = PROFILES["circle"]
    (prism,) = pin_parts(Pin(profile, (0.0, 0.0), 0.0, 10 * MM), clearance, 0.0, 10 * MM)
    radii = np.linalg.norm(np.asarray(prism.vertices), axis=1)
    np.testing.assert_allclose(radii, profile.width / 2 - clearance, atol=EPS)
    hole = hole_outline(profile)
    assert len(hole) == 16
    _, apothem = halfplanes(hole)
    np.testing.assert_allclose(apothem - radii.max(), clearance, atol=EPS)
    np.testing.assert_allclose(gap_per_side(np.asarray(prism.vertices), hole), clearance, atol=EPS)


def test_segments_configurable():
    assert len(hole_outline(PROFILES["circle"], segments=32)) == 32
    assert len(pin_outline(PROFILES["circle"], 0.1 * MM, segments=32)) == 32
    # each quarter arc of a rounded rectangle gets 8 lines, the last being the next flat side
    assert len(hole_outline(PROFILES["rounded_rectangle"], segments=32)) == 4 * 8


def test_too_large_clearance_is_rejected():
    with pytest.raises(ValueError):
        pin_outline(PROFILES["rectangle"], 3 * MM)
    with pytest.raises(ValueError):
        pin_outline(PROFILES["half_circle"], 2.5 * MM)


def test_polygon_tools():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polygon_area(square) == pytest.approx(1.0)
    assert polygon_area(square[::-1]) == pytest.approx(-1.0)
    assert is_convex_ccw(square) and not is_convex_ccw(square[::-1])
    assert not is_convex_ccw(np.array([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]], dtype=float))
    tri = clip_halfplane(square, (1.0, 1.0), 1.0)  # x + y <= 1
    assert polygon_area(tri) == pytest.approx(0.5) and len(tri) == 3
    assert len(clip_halfplane(square, (1.0, 0.0), -0.5)) == 0
    np.testing.assert_allclose(transform([[1.0, 0.0]], (1.0, 2.0), np.pi / 2), [[1.0, 3.0]], atol=1e-15)
    inner = square * 0.5 + 0.25
    assert min_gap(inner, square) == pytest.approx(0.25)
    np.testing.assert_allclose(gap_per_side(inner, square), 0.25)
    assert min_gap(inner + 0.5, square) == pytest.approx(-0.25)
    assert polygon_area(intersect_convex(square, square + 0.5)) == pytest.approx(0.25)
    assert polygon_area(intersect_convex(square, square + 1.0)) == pytest.approx(0.0, abs=1e-15)
