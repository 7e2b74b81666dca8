"""The plug as collision parts: pins inset from their hole profiles by the clearance, and a body.

Plug frame (metres, radians): origin at the pin tips on the plug axis, z up along the pins.
The longest pin's tip is at z = 0 and every pin ends at its root z = L (L = longest pin
length), where the body box starts; with equal pin lengths every pin spans [0, L].
"""

from __future__ import annotations

import numpy as np

from insertionctl.geometry.outline import pin_outline, transform
from insertionctl.geometry.primitives import Box, Cylinder, Part, Prism
from insertionctl.spec.task import Pin, Plug

# Profiles whose inset is exactly a union of boxes and cylinders (a rounded rectangle inset
# by c is the core rectangle (+) disc(r - c), or a sharp rectangle once c >= r).
_ROUND_RECT_RADIUS = {
    "rectangle": lambda p: 0.0,
    "rounded_rectangle": lambda p: p.corner_radius,
    "stadium": lambda p: min(p.width, p.height) / 2.0,
    "circle": lambda p: p.width / 2.0,
}
_MIN_SIZE = 1e-12  # m; a box thinner than this is a degenerate strip and is left out


def _root(plug: Plug) -> float:
    return max(pin.length for pin in plug.pins)


def _round_rect_pin(pin: Pin, clearance: float, z_low: float, z_high: float) -> list[Part]:
    """Exact inset of a rectangle-family pin: a cross of up to two boxes plus corner cylinders.

    The parts overlap (their union is the pin), so their volumes do not add to the pin's.
    """
    w, h = pin.profile.width, pin.profile.height
    r = _ROUND_RECT_RADIUS[pin.profile.kind](pin.profile)
    c = clearance
    if min(w, h) / 2.0 - c <= _MIN_SIZE:
        raise ValueError(f"clearance {c} m leaves nothing of a {w} x {h} m pin")
    hz, zc = (z_high - z_low) / 2.0, (z_high + z_low) / 2.0

    def centre(xy):  # pin-profile point -> plug-frame part centre
        return (*map(float, transform([xy], pin.offset, pin.yaw)[0]), zc)

    if c >= r:
        return [Box((w / 2.0 - c, h / 2.0 - c, hz), centre((0.0, 0.0)), pin.yaw)]
    cx, cy, rr = w / 2.0 - r, h / 2.0 - r, r - c
    boxes = [(cx + rr, cy), (cx, cy + rr)]  # wide and tall arms of the cross
    parts: list[Part] = [
        Box((bx, by, hz), centre((0.0, 0.0)), pin.yaw) for bx, by in boxes if min(bx, by) > _MIN_SIZE
    ]
    corners = {(sx * cx, sy * cy) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)}  # a set: stadium ends coincide
    parts += [Cylinder(rr, hz, centre(xy)) for xy in sorted(corners)]
    return parts


def pin_parts(pin: Pin, clearance: float, z_low: float, z_high: float) -> list[Part]:
    """Collision parts of one pin spanning [z_low, z_high] (m) in the plug frame."""
    if pin.profile.kind in _ROUND_RECT_RADIUS:
        return _round_rect_pin(pin, clearance, z_low, z_high)
    verts = transform(pin_outline(pin.profile, clearance), (0.0, 0.0), pin.yaw)
    return [Prism(tuple(map(tuple, verts)), (z_high - z_low) / 2.0, (*pin.offset, (z_high + z_low) / 2.0))]


def plug_parts(plug: Plug) -> list[Part]:
    """All collision parts of the plug, in the plug frame: pins first, the body box last."""
    root = _root(plug)
    parts: list[Part] = []
    for pin in plug.pins:
        parts += pin_parts(pin, plug.clearance, root - pin.length, root)
    bx, by, bz = plug.body_size
    parts.append(Box((bx / 2.0, by / 2.0, bz / 2.0), (0.0, 0.0, root + bz / 2.0), 0.0))
    return parts


def plug_pin_outlines(plug: Plug) -> list[np.ndarray]:
    """Per pin, its (N, 2) cross-section polygon (m) in the plug frame, for gap checks."""
    return [transform(pin_outline(pin.profile, plug.clearance), pin.offset, pin.yaw) for pin in plug.pins]
