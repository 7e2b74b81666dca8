"""A real UR5e cell over ur_rtde: the `Cell` seam of `insertionctl.robot.interface` on hardware.

Motion is the simulator's: a command sets a goal, and every control period (1 / frequency)
the `SetpointGenerator` moves a setpoint towards it at bounded speed and acceleration, which
is streamed to the arm with servoL. Robot time counts those periods, not the wall clock, so
the pipeline's timing logic is the same as in simulation.

Safety: a target outside the workspace, a contact force above the limit, a protective (or
other safety) stop, or a lost connection stops the motion and raises `CellStopped`.

The judge knows only what the registration and the sensors tell it: the insertion error is the
TCP height above the registered L_final (the paper's z0 test); everything else is UNKNOWN.
The grasp and the lock are the operator's: `reset` records the grasp it is told, and cannot set
the lock.

The driver modules (`rtde_control`, `rtde_receive`, `pyrealsense2`) are imported when a cell is
made, never at module import. `modules` maps those names to stand-ins (tests use fakes).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import ModuleType
from typing import Callable

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec, rotvec_from_rotation
from insertionctl.robot.camera_rig import CameraConfig
from insertionctl.robot.exceptions import RobotError
from insertionctl.robot.interface import UNKNOWN, Observation, Wrench
from insertionctl.robot.motion import move_until_reached, raised
from insertionctl.robot.realsense import RealSenseRig, import_optional
from insertionctl.robot.setpoint import MotionLimits, SetpointGenerator
from insertionctl.robot.ur_config import URConfig, Workspace
from insertionctl.spec.frames import inserted_plug_in_world
from insertionctl.spec.grip import Grip, final_pose_for, nominal_grip
from insertionctl.spec.task import TaskSpec

# reset passes this far above its target: the plug leaves the socket and arrives vertically
RESET_CLEARANCE = 0.03  # m
# the controller's safety modes (RTDE safety_mode); NORMAL and REDUCED allow motion
SAFETY_MODES = {1: "normal", 2: "reduced", 3: "protective stop", 4: "recovery", 5: "safeguard stop",
                6: "system emergency stop", 7: "robot emergency stop", 8: "violation", 9: "fault",
                12: "automatic mode safeguard stop", 13: "three-position enabling stop"}
MOVING_SAFETY_MODES = (1, 2)
# a setpoint this far from the TCP means the arm is not where the cell thinks (moved by hand,
# stopped and recovered): servoL would jump there at full speed
MAX_TRACKING_ERROR = 0.02  # m


class CellStopped(RobotError):
    """The real cell stopped the motion for safety (workspace, force, stop, connection)."""


# ---------------------------------------------------------------- pose conversion
def pose_from_ur(vector) -> Pose:
    """[x, y, z, rx, ry, rz] (m, rotation vector in rad) -> Pose."""
    v = np.asarray(vector, dtype=float)
    if v.shape != (6,):
        raise RobotError(f"a UR pose has 6 numbers, got {v.shape}")
    return Pose(v[:3].copy(), rotation_from_rotvec(v[3:]))


def ur_rotvec(rotation: np.ndarray, reference=None) -> np.ndarray:
    """Rotation vector of `rotation`; of its two forms near pi (angle a about k, and a - 2 pi about
    k, which is nearly its negation) the one closest to `reference`, so that consecutive servo
    targets of a tool pointing down (angle pi) do not jump sign."""
    v = rotvec_from_rotation(rotation)
    angle = float(np.linalg.norm(v))
    if reference is None or angle < 1e-9:
        return v
    other = v * (1.0 - 2.0 * math.pi / angle)
    ref = np.asarray(reference, dtype=float)
    return other if np.linalg.norm(other - ref) < np.linalg.norm(v - ref) else v


def ur_from_pose(pose: Pose, reference=None) -> list[float]:
    """Pose -> [x, y, z, rx, ry, rz] for servoL and moveL; `reference`: see `ur_rotvec`."""
    return [float(c) for c in (*pose.position, *ur_rotvec(pose.rotation, reference))]


def _point(p) -> str:
    return "(" + ", ".join(str(round(float(c), 4)) for c in p) + ")"


def _box(w: Workspace) -> str:
    return " x ".join(f"[{lo:g}, {hi:g}]" for lo, hi in zip(w.low, w.high))


def _module(name: str, modules: Mapping[str, ModuleType] | None) -> ModuleType:
    if modules is not None and name in modules:
        return modules[name]
    return import_optional(name)


def _connect(config: URConfig, modules: Mapping[str, ModuleType] | None):
    """(control, receive) interfaces to the controller at config.host."""
    rtde_control = _module("rtde_control", modules)
    rtde_receive = _module("rtde_receive", modules)
    try:
        receive = rtde_receive.RTDEReceiveInterface(config.host, config.frequency)
    except RuntimeError as exc:
        raise RobotError(f"cannot connect to the UR controller at {config.host}: {exc}") from exc
    try:
        control = rtde_control.RTDEControlInterface(config.host, config.frequency)
    except RuntimeError as exc:
        receive.disconnect()
        raise RobotError(f"cannot take control of the UR at {config.host} (is it in remote control?): {exc}") from exc
    return control, receive


def _tcp_wrench(receive, rotation: np.ndarray) -> Wrench:
    """getActualTCPForce is at the TCP in base axes; the seam wants TCP axes."""
    w = np.asarray(receive.getActualTCPForce(), dtype=float)
    return Wrench(rotation.T @ w[:3], rotation.T @ w[3:])


class URCell:
    """A UR5e with a wrist F/T reading and (optionally) two RealSense cameras, for one task."""

    def __init__(self, spec: TaskSpec, config: URConfig, cameras: CameraConfig | None,
                 motion: MotionLimits | None = None, final_pose: Pose | None = None, *,
                 modules: Mapping[str, ModuleType] | None = None):
        self._spec = spec
        self.config = config
        self.motion = motion or MotionLimits()
        self._final_pose = final_pose or Pose.from_xyz_quat(spec.final_pose.position, spec.final_pose.quaternion)
        self._inserted_plug = inserted_plug_in_world(spec.board, spec.socket)
        self._grip: Grip = nominal_grip(spec)
        self._closed = False
        self._rig: RealSenseRig | None = None
        self._control, self._receive = _connect(config, modules)
        try:
            if cameras is not None:
                rs = modules.get("pyrealsense2") if modules is not None else None
                self._rig = RealSenseRig(config.camera_serials, cameras, rs_module=rs)
            actual = np.asarray(self._receive.getActualTCPPose(), dtype=float)
        except BaseException:
            self.close()
            raise
        self._rotvec = actual[3:].copy()  # the last orientation sent (or read): keeps rotvecs continuous
        self._ticks = 0
        self._setpoints = SetpointGenerator(pose_from_ur(actual), self.motion)
        self._goal = self._setpoints.pose

    # ---------------------------------------------------------------- Cell: the task
    @property
    def spec(self) -> TaskSpec:
        return self._spec

    @property
    def has_cameras(self) -> bool:
        return self._rig is not None

    @property
    def has_lock(self) -> bool:
        return self._spec.socket.lock is not None

    # ---------------------------------------------------------------- Robot
    @property
    def control_period(self) -> float:
        return 1.0 / self.config.frequency

    @property
    def time(self) -> float:
        return self._ticks / self.config.frequency

    def pose(self) -> Pose:
        return pose_from_ur(self._receive.getActualTCPPose())

    def wrench(self) -> Wrench:
        return _tcp_wrench(self._receive, self.pose().rotation)

    def observe(self, images: bool = True) -> Observation:
        pose = self.pose()
        left = right = None
        if images and self._rig is not None:
            left, right = self._rig.read()
        return Observation(left, right, _tcp_wrench(self._receive, pose.rotation), pose, self.time)

    def command(self, target: Pose) -> None:
        self._check_target(target.position)
        self._goal = target

    def advance(self, duration: float) -> None:
        for _ in range(int(round(duration * self.config.frequency))):
            self._period()

    def move_to(self, target: Pose, timeout: float = 5.0, tolerance: float = 2e-4, angle_tolerance: float = 2e-3,
                stop: Callable[[URCell], bool] | None = None) -> bool:
        """Servoed like every other motion (bounded speed, safety checks each period), so that
        `stop` and `timeout` hold as in simulation."""
        return move_until_reached(self, target, timeout, tolerance, angle_tolerance, stop, self._period)

    def _period(self) -> None:
        """One control period: step the setpoint, check safety, stream it, wait out the period."""
        c = self._control
        t0 = c.initPeriod()
        self._setpoints.goal = self._goal
        setpoint = self._setpoints.step(self.control_period)
        self._check_state()
        self._check_force()
        self._check_target(setpoint.position)
        self._check_tracking(setpoint.position)
        target = ur_from_pose(setpoint, self._rotvec)
        ok = c.servoL(target, self.motion.speed, self.motion.acceleration, self.control_period,
                      self.config.lookahead_time, self.config.servo_gain)
        if ok is False:
            self._stop("the controller rejected servoL")
        self._rotvec = np.asarray(target[3:])
        c.waitPeriod(t0)
        self._ticks += 1

    # ---------------------------------------------------------------- safety
    def _stop(self, reason: str) -> None:
        self._halt()
        raise CellStopped(reason)

    def _halt(self) -> None:
        # servoStop is harmless when nothing is servoing; a lost controller cannot take it
        if self._control.isConnected():
            self._control.servoStop()

    def _check_state(self) -> None:
        if not (self._control.isConnected() and self._receive.isConnected()):
            self._stop(f"connection to the UR controller at {self.config.host} lost")
        if self._receive.isProtectiveStopped():
            self._stop("protective stop")
        mode = int(self._receive.getSafetyMode())
        if mode not in MOVING_SAFETY_MODES:
            self._stop(f"safety mode {mode} ({SAFETY_MODES.get(mode, 'unknown')})")

    def _check_force(self) -> None:
        f = float(np.linalg.norm(np.asarray(self._receive.getActualTCPForce(), dtype=float)[:3]))
        if f > self.config.force_limit:
            self._stop(f"force {f:.1f} N above the cell's limit {self.config.force_limit:g} N")

    def _check_target(self, point) -> None:
        if not self.config.workspace.contains(point):
            self._stop(f"target {_point(point)} m outside the workspace {_box(self.config.workspace)}")

    def _check_tracking(self, point) -> None:
        gap = float(np.linalg.norm(np.asarray(point) - np.asarray(self._receive.getActualTCPPose()[:3])))
        if gap > MAX_TRACKING_ERROR:
            self._stop(f"setpoint {gap * 1e3:.1f} mm from the TCP (over {MAX_TRACKING_ERROR * 1e3:g} mm): "
                       "reset the cell")

    # ---------------------------------------------------------------- episodes
    def reset(self, tcp: Pose, grip: Grip | None = None, lock_angle: float = 0.0) -> None:
        """Move to `tcp` (free space): up from where the TCP is, across to above `tcp`, down to it;
        then tare the F/T reading and restart robot time. The plug is held as the operator set it,
        recorded here as `grip` (default: the nominal grasp). The lock is the operator's too: a real
        cell cannot set it, so only `lock_angle` 0.0 (as left) is accepted."""
        if lock_angle != 0.0:
            raise ValueError(f"a real cell cannot set the lock to {lock_angle} rad: the operator sets it")
        above = raised(tcp, RESET_CLEARANCE)
        for p in (tcp.position, above.position):
            self._check_target(p)
        self._check_state()
        self._halt()
        now = self.pose()
        path = [above, tcp]
        if now.position[2] < above.position[2]:
            path.insert(0, Pose(np.array([now.position[0], now.position[1], above.position[2]]), now.rotation))
        for p in path:
            self._move_linear(p)
        self._control.zeroFtSensor()
        self._grip = grip or nominal_grip(self._spec)
        self._setpoints.reset(tcp)
        self._goal = tcp
        self._ticks = 0

    def _move_linear(self, target: Pose) -> None:
        """Blocking moveL (free space, the cell's move speed)."""
        self._check_target(target.position)
        vector = ur_from_pose(target, self._rotvec)
        ok = self._control.moveL(vector, self.config.move_speed, self.config.move_acceleration)
        self._check_state()
        if ok is False:
            raise CellStopped(f"moveL to {_point(target.position)} m did not complete")
        self._rotvec = np.asarray(vector[3:])

    # ---------------------------------------------------------------- Registration
    @property
    def final_pose(self) -> Pose:
        return self._final_pose

    def final_pose_for(self, grip: Grip) -> Pose:
        return final_pose_for(self._spec, self._final_pose, grip)

    def approach_pose(self, height: float = 0.03) -> Pose:
        return raised(self._final_pose, height)

    # ---------------------------------------------------------------- GroundTruth (what a real cell can tell)
    def insertion_error(self) -> float:
        """TCP height above L_final for the grasp held (the paper's z0 test)."""
        return float(self.pose().position[2] - self.final_pose_for(self._grip).position[2])

    def lateral_error(self) -> float:
        return UNKNOWN

    def yaw_error(self) -> float:
        return UNKNOWN

    def grip_drift(self) -> float:
        return UNKNOWN

    def lock_angle(self) -> float:
        if not self.has_lock:
            raise ValueError(f"task {self._spec.name!r} has no lock")
        return UNKNOWN

    def held_plug_in_tcp(self) -> Pose:
        return self._grip.plug_in_tcp()

    def plug_pose(self) -> Pose:
        raise RobotError("the real cell cannot measure the plug's pose; the oracle policy runs in simulation only")

    @property
    def inserted_plug(self) -> Pose:
        return self._inserted_plug

    # ---------------------------------------------------------------- pictures
    def set_obstacles(self, obstacles) -> None:
        if obstacles:  # a person places real ones; refused before a run starts
            raise RobotError("a real cell cannot place obstacles; remove the task's obstacles")

    def move_board(self, offset) -> None:
        if offset is not None:  # the board is bolted down; refused before a run starts
            raise RobotError("a real cell cannot move its board; remove the task's board_motion")

    def set_lighting(self, light) -> None:
        if light is not None:  # the room's light is what it is; refused before a run starts
            raise RobotError("a real cell cannot change its lighting; remove the task's lighting")

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        if self._rig is None:
            raise ValueError("this cell has no cameras")
        return self._rig.read()

    def overview(self, size: tuple[int, int]) -> np.ndarray | None:
        return None

    # ---------------------------------------------------------------- lifetime
    def close(self) -> None:
        """Stop servoing, end the control script, disconnect, stop the cameras; idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._control.isConnected():
                self._control.servoStop()
                self._control.stopScript()
            self._control.disconnect()
            self._receive.disconnect()
        finally:
            if self._rig is not None:
                self._rig.close()

    def __enter__(self) -> URCell:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def check_cell(config: URConfig, cameras: CameraConfig | None, *,
               modules: Mapping[str, ModuleType] | None = None) -> dict:
    """Connect, read the TCP pose, the wrench (TCP axes, as the controller last tared it) and the
    camera pair, and disconnect, sending no motion. For `insertionctl cell check`."""
    control, receive = _connect(config, modules)
    rig = None
    try:
        raw = np.asarray(receive.getActualTCPPose(), dtype=float)
        pose = pose_from_ur(raw)
        wrench = _tcp_wrench(receive, pose.rotation)
        mode = int(receive.getSafetyMode())
        report = {
            "host": config.host,
            "connected": bool(control.isConnected() and receive.isConnected()),
            "protective_stop": bool(receive.isProtectiveStopped()),
            "safety_mode": SAFETY_MODES.get(mode, f"mode {mode}"),
            "pose": {"position": raw[:3].tolist(), "rotvec": raw[3:].tolist()},
            "in_workspace": config.workspace.contains(raw[:3]),
            "force": wrench.force.tolist(),
            "moment": wrench.moment.tolist(),
            "force_n": float(np.linalg.norm(wrench.force)),
            "cameras": None,
        }
        if cameras is not None:
            rs = modules.get("pyrealsense2") if modules is not None else None
            rig = RealSenseRig(config.camera_serials, cameras, rs_module=rs)
            images = rig.read()
            report["cameras"] = {side: {"serial": serial, "shape": list(img.shape), "mean": float(img.mean())}
                                 for side, serial, img in zip(("left", "right"), rig.serials, images)}
        return report
    finally:
        if rig is not None:
            rig.close()
        if control.isConnected():
            control.stopScript()
        control.disconnect()
        receive.disconnect()
