"""A kinematic cell for testing the pipeline without a simulator (in the manner of a mock robot).

The TCP follows the commanded goal at bounded linear and angular speed. The plug rides rigidly
in the fingers. The hole is a z-range below the socket's top face: the pin tips go down into it
only while the plug is within `clearance` of the hole axis (and `yaw_tolerance` of its yaw);
otherwise they rest on the face, and the wrist feels the press as a force along +z. Ground
truth is exact geometry. Images are synthetic but depend on the pose, so a corrector that
reads them sees something that changes.
"""

from __future__ import annotations

import math

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.robot.impedance import pose_error
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.robot.motion import move_until_reached, raised
from insertionctl.spec.frames import inserted_plug_in_world
from insertionctl.spec.grip import Grip, final_pose_for, nominal_grip
from insertionctl.spec.task import TaskSpec


class FakeCell:
    def __init__(self, spec: TaskSpec, clearance: float = 2e-4, yaw_tolerance: float = math.radians(1.0),
                 speed: float = 0.05, angular_speed: float = 0.5, stiffness: float = 2000.0, image_px: int = 8,
                 period: float = 0.008):
        self.spec = spec
        self.clearance = clearance
        self.yaw_tolerance = yaw_tolerance
        self.speed, self.angular_speed, self.stiffness = speed, angular_speed, stiffness
        self.image_px = image_px
        self._period = period
        self.final_pose = Pose.from_xyz_quat(spec.final_pose.position, spec.final_pose.quaternion)
        self._inserted = inserted_plug_in_world(spec.board, spec.socket)
        self.grip = nominal_grip(spec)
        self._tcp = self.final_pose
        self._goal = self.final_pose
        self._time = 0.0
        self._press = 0.0
        self.calls: list[str] = []  # what the pipeline asked of the cell, in order
        self.lights: list = []  # (cell time, light) of every set_lighting, in order
        self.obstacles: list = []  # the boxes of every set_obstacles, in order
        self.board_moves: list = []  # (cell time, offset) of every move_board, in order
        self._home = self._inserted
        self.closed = False

    # ------------------------------------------------------------ Robot
    @property
    def control_period(self) -> float:
        return self._period

    @property
    def time(self) -> float:
        return self._time

    def command(self, target: Pose) -> None:
        self._goal = target

    def advance(self, duration: float) -> None:
        # in control periods, the last one cut to what is left, so time adds up exactly
        left = duration
        while left > 1e-12:
            self._tick(min(self._period, left))
            left -= self._period

    def _tick(self, dt: float | None = None) -> None:
        dt = self._period if dt is None else dt
        e = pose_error(self._goal, self._tcp)
        step_p = e[:3] * min(1.0, self.speed * dt / max(np.linalg.norm(e[:3]), 1e-12))
        step_r = e[3:] * min(1.0, self.angular_speed * dt / max(np.linalg.norm(e[3:]), 1e-12))
        wanted = Pose(self._tcp.position + step_p, rotation_from_rotvec(step_r) @ self._tcp.rotation)
        self._tcp, self._press = self._constrain(wanted)
        self._time += dt

    def _constrain(self, tcp: Pose) -> tuple[Pose, float]:
        """Where the plug may go: down into the hole when aligned, onto the face otherwise,
        never past the hole's bottom. Returns the TCP pose and how far the goal pushes below it (m)."""
        rel = self._inserted.inverse() @ (tcp @ self.grip.plug_in_tcp())
        depth = self.spec.socket.insertion_depth
        aligned = (math.hypot(rel.position[0], rel.position[1]) <= self.clearance
                   and abs(math.atan2(rel.rotation[1, 0], rel.rotation[0, 0])) <= self.yaw_tolerance)
        floor = 0.0 if aligned or self._inside() else depth  # once in, the walls guide it down
        if rel.position[2] >= floor:
            return tcp, 0.0
        lift = floor - rel.position[2]
        up = self._inserted.rotation[:, 2] * lift
        pushed = float(max(0.0, floor - (self._inserted.inverse() @ (self._goal @ self.grip.plug_in_tcp())).position[2]))
        return Pose(tcp.position + up, tcp.rotation), pushed

    def _inside(self) -> bool:
        return self.insertion_error() < self.spec.socket.insertion_depth

    def pose(self) -> Pose:
        return self._tcp

    def wrench(self) -> Wrench:
        # the board pushes back along the socket's normal: the tool feels it in TCP axes
        f_world = self._inserted.rotation[:, 2] * self.stiffness * self._press
        return Wrench(self._tcp.rotation.T @ f_world, np.zeros(3))

    def observe(self, images: bool = True) -> Observation:
        left = right = None
        if images:
            left, right = self.render()
        return Observation(left, right, self.wrench(), self._tcp, self.time)

    def move_to(self, target: Pose, timeout: float = 5.0, tolerance: float = 2e-4, angle_tolerance: float = 2e-3,
                stop=None) -> bool:
        return move_until_reached(self, target, timeout, tolerance, angle_tolerance, stop, self._tick)

    def close(self) -> None:
        self.closed = True

    def __enter__(self) -> FakeCell:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------ episodes
    @property
    def has_cameras(self) -> bool:
        return True

    @property
    def has_lock(self) -> bool:
        return self.spec.socket.lock is not None

    def reset(self, tcp: Pose, grip: Grip | None = None, lock_angle: float = 0.0) -> None:
        self.calls.append("reset")
        self.grip = grip or nominal_grip(self.spec)
        self._tcp = self._goal = tcp
        self._time = 0.0
        self._press = 0.0

    def approach_pose(self, height: float = 0.03) -> Pose:
        return raised(self.final_pose, height)

    def set_lighting(self, light) -> None:
        self.lights.append((self._time, light))

    def set_obstacles(self, obstacles) -> None:
        self.obstacles.append(tuple(obstacles or ()))

    def move_board(self, offset) -> None:
        self.board_moves.append((self._time, offset))
        self._inserted = (offset or Pose.identity()) @ self._home

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        # a blob that moves with the plug's offset from the hole: enough to tell two poses apart
        rel = self._inserted.inverse() @ self.plug_pose()
        n = self.image_px
        yy, xx = np.mgrid[0:n, 0:n]
        cx, cy = n / 2 + rel.position[0] * 1e3, n / 2 + rel.position[1] * 1e3
        blob = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / 4.0)
        image = np.repeat((255 * blob).astype(np.uint8)[..., None], 3, axis=2)
        return image, image[:, ::-1].copy()

    def overview(self, size: tuple[int, int]) -> None:
        return None

    # ------------------------------------------------------------ ground truth and registration
    @property
    def inserted_plug(self) -> Pose:
        return self._inserted

    def plug_pose(self) -> Pose:
        return self._tcp @ self.grip.plug_in_tcp()

    def held_plug_in_tcp(self) -> Pose:
        return self.grip.plug_in_tcp()

    def _rel(self) -> Pose:
        return self._inserted.inverse() @ self.plug_pose()

    def insertion_error(self) -> float:
        return float(self._rel().position[2])

    def lateral_error(self) -> float:
        p = self._rel().position
        return float(math.hypot(p[0], p[1]))

    def yaw_error(self) -> float:
        r = self._rel().rotation
        return float(math.atan2(r[1, 0], r[0, 0]))

    def lock_angle(self) -> float:
        if not self.has_lock:
            raise ValueError(f"task {self.spec.name!r} has no lock")
        return 0.0

    def grip_drift(self) -> float:
        return 0.0

    def final_pose_for(self, grip: Grip) -> Pose:
        return final_pose_for(self.spec, self.final_pose, grip)
