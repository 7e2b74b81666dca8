"""Collision geometry of the plug, the board with its holes and the lock, as exact PyBullet
primitives (boxes, z-cylinders, convex prisms). Pure numpy; metres and radians throughout."""

from insertionctl.geometry.lock import lock_depth, lock_parts, lock_pose_in_board
from insertionctl.geometry.outline import gap_per_side, hole_outline, min_gap, pin_outline
from insertionctl.geometry.plug import plug_parts, plug_pin_outlines
from insertionctl.geometry.primitives import Box, Cylinder, Part, Prism
from insertionctl.geometry.socket import socket_parts

__all__ = [
    "Box", "Cylinder", "Part", "Prism",
    "gap_per_side", "hole_outline", "min_gap", "pin_outline",
    "lock_depth", "lock_parts", "lock_pose_in_board",
    "plug_parts", "plug_pin_outlines", "socket_parts",
]
