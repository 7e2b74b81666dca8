"""Frame bookkeeping derived from a spec: where the socket, plug and TCP are.

See `insertionctl.spec.task` for the frame definitions. Everything here is pure numpy.
"""

from __future__ import annotations

import numpy as np

from insertionctl.pose import Pose, rotation_from_rpy

# The TCP's z axis points along the tool, i.e. down onto the board, so a plug held upright
# (plug z up) is rotated by pi about x relative to the TCP.
TOOL_DOWN = Pose(np.zeros(3), rotation_from_rpy(np.pi, 0.0, 0.0))


def board_in_world(board) -> Pose:
    return Pose.from_xyz_rpy(board.position, (0.0, 0.0, board.yaw))


def socket_in_world(board, socket) -> Pose:
    """Socket frame (origin on the board's top face) in the world."""
    local = Pose.from_xyz_rpy((socket.position[0], socket.position[1], 0.0), (0.0, 0.0, socket.yaw))
    return board_in_world(board) @ local


def plug_in_tcp(height: float, offset, angle) -> Pose:
    """The plug frame seen from the TCP for a grasp at `height` above the pin tips, lateral
    `offset` (plug frame) and plug rotation `angle` (roll, pitch, yaw) in the fingers."""
    tcp_in_plug_upright = Pose(np.array([offset[0], offset[1], height]), np.eye(3))
    # Rotating the plug about the TCP point: T_tcp_plug = TOOL_DOWN * R(angle) * T_plug_tcp^-1.
    return TOOL_DOWN @ Pose(np.zeros(3), rotation_from_rpy(*angle)) @ tcp_in_plug_upright.inverse()


def nominal_plug_in_tcp(grasp) -> Pose:
    return plug_in_tcp(grasp.height, grasp.offset, grasp.angle)


def inserted_plug_in_world(board, socket) -> Pose:
    """Plug frame when fully inserted: the socket frame lowered by the insertion depth."""
    return socket_in_world(board, socket) @ Pose(np.array([0.0, 0.0, -socket.insertion_depth]), np.eye(3))


def final_tcp_in_world(board, socket, grasp) -> Pose:
    """L_final derived from the socket, the insertion depth and the nominal grasp."""
    return inserted_plug_in_world(board, socket) @ nominal_plug_in_tcp(grasp).inverse()
