"""The task's objects in PyBullet: board with socket, optional lock cylinder, and the plug.

Built from the spec through `insertionctl.geometry`, in the physics client (collision +
visual) and mirrored visual-only in the camera client.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from insertionctl.geometry.lock import lock_parts, lock_pose_in_board
from insertionctl.geometry.plug import plug_parts
from insertionctl.geometry.primitives import Box
from insertionctl.geometry.socket import socket_parts
from insertionctl.pose import Pose, quaternion_from_rotation
from insertionctl.sim.bodies import _shape, create_body, create_static
from insertionctl.sim.exceptions import SceneError
from insertionctl.spec.frames import board_in_world
from insertionctl.spec.task import TaskSpec

TABLE_RGBA = (0.82, 0.80, 0.76, 1.0)
MOVING_GROUP, STATIC_GROUP = 1, 2  # PyBullet collision filter groups


def lock_in_world(spec: TaskSpec) -> Pose:
    x, y, yaw = lock_pose_in_board(spec.socket)
    return board_in_world(spec.board) @ Pose.from_xyz_rpy((x, y, 0.0), (0.0, 0.0, yaw))


def _create_lock(client: int, spec: TaskSpec, visual: bool, collision: bool) -> int:
    """A static base with the cylinder on a revolute joint about the lock axis."""
    lock = spec.socket.lock
    parts = lock_parts(spec.socket, spec.board)
    pose = lock_in_world(spec)
    shapes = [_shape(client, part, list(lock.color), visual, collision, on_link=True) for part in parts]
    volumes = np.array([p.volume for p in parts])
    masses = 0.05 * volumes / volumes.sum()  # kg: a light brass-like cylinder
    n = len(parts)
    ident = [0.0, 0.0, 0.0, 1.0]
    body = pb.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=-1,
        basePosition=pose.position.tolist(),
        baseOrientation=quaternion_from_rotation(pose.rotation).tolist(),
        linkMasses=[float(m) for m in masses],
        linkCollisionShapeIndices=[s[0] for s in shapes],
        linkVisualShapeIndices=[s[1] for s in shapes],
        linkPositions=[[0.0, 0.0, 0.0]] * n,
        linkOrientations=[ident] * n,
        linkInertialFramePositions=[[0.0, 0.0, 0.0]] * n,  # see bodies.create_body
        linkInertialFrameOrientations=[ident] * n,
        # link 1 turns about the lock axis; the other parts are welded to it
        linkParentIndices=[0] + [1] * (n - 1),
        linkJointTypes=[pb.JOINT_REVOLUTE] + [pb.JOINT_FIXED] * (n - 1),
        linkJointAxis=[[0.0, 0.0, 1.0]] * n,
        physicsClientId=client,
    )
    if body < 0:
        raise SceneError("PyBullet could not create the lock")
    for link in range(n):
        pb.changeDynamics(body, link, collisionMargin=0.0, lateralFriction=spec.plug.friction, restitution=0.0,
                          linearDamping=0.0, angularDamping=0.0, jointDamping=lock.damping,
                          physicsClientId=client)
    # Coulomb friction of the cylinder: a zero-velocity motor whose force is the friction torque
    pb.setJointMotorControl2(body, 0, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=lock.friction,
                             physicsClientId=client)
    return body


@dataclass
class SceneBodies:
    board: list[int]  # the board with its socket: several static bodies
    plug: int
    lock: int | None
    table: int | None = None


def build_scene(client: int, spec: TaskSpec, plug_pose: Pose, physics: bool) -> SceneBodies:
    """Create the task's bodies in `client`; `physics=False` makes visual-only copies (camera client)."""
    board_pose = board_in_world(spec.board)
    parts = socket_parts(spec.board, spec.socket)
    near = _near_socket(spec, parts)
    board = create_static(client, [p for p, n in zip(parts, near) if not n], board_pose, list(spec.board.color),
                          collision=physics, friction=spec.board.friction)
    # the socket's colour marks where the holes are, as a real socket stands out from its panel
    board += create_static(client, [p for p, n in zip(parts, near) if n], board_pose, list(spec.socket.color),
                           collision=physics, friction=spec.board.friction)
    if physics:
        # the static pieces touch each other; let them collide only with moving things
        # (group 1), or every step solves dozens of board-on-board contacts
        for body in board:
            for link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
                pb.setCollisionFilterGroupMask(body, link, STATIC_GROUP, MOVING_GROUP, physicsClientId=client)
    plug = create_body(client, plug_parts(spec.plug), plug_pose, list(spec.plug.color),
                       mass=spec.plug.mass if physics else 0.0, collision=physics, friction=spec.plug.friction)
    lock = _create_lock(client, spec, visual=True, collision=physics) if spec.socket.lock else None
    if lock is not None and physics:
        # the cylinder turns inside the board's round hole on its joint, not by sliding on it
        for link in range(pb.getNumJoints(lock, physicsClientId=client)):
            for body in board:
                for board_link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
                    pb.setCollisionFilterPair(lock, body, link, board_link, 0, physicsClientId=client)
    table = None
    if not physics:
        bx, by, _ = spec.board.position
        table = create_body(client, [Box((0.6, 0.6, 0.005), (0.0, 0.0, -0.005), 0.0)],
                            Pose(np.array([bx, by, 0.0]), np.eye(3)), list(TABLE_RGBA), collision=False)
    return SceneBodies(board, plug, lock, table)


def _near_socket(spec: TaskSpec, parts) -> list[bool]:
    """Which board parts surround the holes (their centre within the socket's reach)."""
    sx, sy = spec.socket.position
    reach = max(max(h.profile.width, h.profile.height) / 2 + float(np.hypot(*h.offset)) for h in spec.socket.holes)
    if spec.socket.lock:
        reach = max(reach, spec.socket.lock.radius)
    reach += 0.004
    return [bool(np.hypot(p.position[0] - sx, p.position[1] - sy) <= reach) for p in parts]
