"""Whether the plug touches the socket at a pose: the probe the gap, chamfer and rib tests share."""

import pybullet as pb

from insertionctl.pose import Pose
from insertionctl.sim.bodies import set_body_pose


def touches(cell, plug_pose: Pose) -> bool:
    """Whether contact generation (distance threshold 0, what the solver acts on) finds any
    plug-wall point with the plug at `plug_pose`."""
    c = cell.client
    set_body_pose(c, cell.bodies.plug, plug_pose)
    pb.performCollisionDetection(physicsClientId=c)
    others = list(cell.bodies.board) + ([cell.bodies.lock] if cell.bodies.lock is not None else [])
    return any(pb.getClosestPoints(cell.bodies.plug, body, 0.0, physicsClientId=c) for body in others)
