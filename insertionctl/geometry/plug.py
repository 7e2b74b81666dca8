"""The plug as collision parts: each pin's profile inset by its `inset` (the clearance for pins
derived from their holes, 0 for pins the task file gives), and a body.

Plug frame (metres, radians): origin at the pin tips on the plug axis, z up along the pins.
The longest pin's tip is at z = 0 and every pin ends at its root z = L (L = longest pin
length), where the body box starts; with equal pin lengths every pin spans [0, L].
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from insertionctl.geometry.compound import bore_outlines, pin_pieces
from insertionctl.geometry.outline import pin_outline, transform
from insertionctl.geometry.primitives import Box, Part, Prism, extrude
from insertionctl.geometry.walls import solid_parts, wall_boxes
from insertionctl.spec.task import Pin, Plug

# Profiles whose inset is exactly a union of boxes and cylinders (a rounded rectangle inset
# by c is the core rectangle (+) disc(r - c), or a sharp rectangle once c >= r).

_MIN_SIZE = 1e-12  # m; a box thinner than this is a degenerate strip and is left out


def _root(plug: Plug) -> float:
    return max(pin.length for pin in plug.pins)


def pin_parts(pin: Pin, inset: float, z_low: float, z_high: float) -> list[Part]:
    """Collision parts of one pin spanning [z_low, z_high] (m) in the plug frame, its profile
    shrunk by `inset` on every side: a Box for a rectangle, otherwise one convex Prism of the
    inset outline; a shell's walls as boxes, beside its lobes. Rounded pins are not built from
    boxes plus cylinders: Bullet's cylinder-versus-convex-mesh distance is far less exact than
    the polygon's facet error (docs/decisions/0013-pybullet-margins-and-lock-limits.md)."""
    pieces = [transform(p, pin.offset, pin.yaw) for p in pin_pieces(replace(pin, inset=inset))] if pin.lobes else []
    if pin.bores:  # a shell or a sleeve: its walls are thinner than a convex mesh can be
        outer = transform(pin_outline(pin.profile, inset, pin.segments), pin.offset, pin.yaw)
        bores = [transform(b, pin.offset, pin.yaw) for b in bore_outlines(pin.bores, inset, pin.segments)]
        # a key rib on the shell: a solid beside the walls, which the loader keeps clear of the bores
        return wall_boxes(outer, bores, z_low, z_high) + [p for lobe in pieces[1:] for p in solid_parts(lobe, z_low, z_high)]
    if pin.lobes:
        return [extrude(piece, z_low, z_high) for piece in pieces]
    if pin.profile.kind == "rectangle":
        w, h, c = pin.profile.width, pin.profile.height, inset
        if min(w, h) / 2.0 - c <= _MIN_SIZE:
            raise ValueError(f"clearance {c} m leaves nothing of a {w} x {h} m pin")
        centre = (*map(float, transform([(0.0, 0.0)], pin.offset, pin.yaw)[0]), (z_high + z_low) / 2.0)
        return [Box((w / 2.0 - c, h / 2.0 - c, (z_high - z_low) / 2.0), centre, pin.yaw)]
    verts = transform(pin_outline(pin.profile, inset, pin.segments), (0.0, 0.0), pin.yaw)
    return [Prism(tuple(map(tuple, verts)), (z_high - z_low) / 2.0, (*pin.offset, (z_high + z_low) / 2.0))]


def plug_parts(plug: Plug) -> list[Part]:
    """All collision parts of the plug, in the plug frame: pins first, the body box last."""
    root = _root(plug)
    parts: list[Part] = []
    for pin in plug.pins:
        # derived pins carry the clearance as their inset; explicit ones are built as declared
        parts += pin_parts(pin, pin.inset, root - pin.length, root)
    bx, by, bz = plug.body_size
    parts.append(Box((bx / 2.0, by / 2.0, bz / 2.0), (0.0, 0.0, root + bz / 2.0), 0.0))
    return parts


def plug_pin_outlines(plug: Plug) -> list[np.ndarray]:
    """Per pin, the (N, 2) cross-section polygon (m) of its profile in the plug frame, for gap
    checks; lobes and bores left out."""
    return [transform(pin_outline(pin.profile, pin.inset, pin.segments), pin.offset, pin.yaw) for pin in plug.pins]
