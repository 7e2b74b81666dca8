"""The simulated UR5e cell: arm, gripper holding the plug, wrist cameras, F/T sensor, scene.

This module holds the arm and its controller loop and composes the rest: the wrist sensor
(`wrist_sensor`), the grasp (`grasp`), the lock (`lock`), the ground truth (`judge`) and the
stereo renderer (`cameras`).

Timing follows the paper's UR5e set-up: physics at 1 kHz, the Cartesian target (setpoint)
updated at 125 Hz, the F/T sensor sampled at 500 Hz. A command sets a goal pose; every
control tick the setpoint moves towards it at bounded linear and angular speed, and the
torque-level impedance law tracks the setpoint at every physics step.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from insertionctl.backend import SimConfig
from insertionctl.pose import Pose
from insertionctl.robot.arm_model import GripperGeometry, arm_urdf_text
from insertionctl.robot.impedance import impedance_torques
from insertionctl.robot.interface import Observation, Wrench
from insertionctl.robot.kinematics import Kinematics
from insertionctl.robot.motion import move_until_reached, raised
from insertionctl.robot.setpoint import SetpointGenerator
from insertionctl.sim.bodies import set_body_pose
from insertionctl.sim.cameras import StereoRenderer
from insertionctl.sim.exceptions import SimulationUnstable
from insertionctl.sim.grasp import GraspJoint
from insertionctl.sim.judge import PlugJudge
from insertionctl.sim.lock import LockJoint
from insertionctl.sim.wrist_sensor import WristSensor
from insertionctl.sim.scene import SceneBodies, build_scene
from insertionctl.spec.frames import inserted_plug_in_world
from insertionctl.spec.grip import Grip, final_pose_for, nominal_grip
from insertionctl.spec.lighting import NOMINAL, Light
from insertionctl.spec.task import TaskSpec

ARM_JOINTS = (1, 2, 3, 4, 5, 6)  # PyBullet joint i+1 is Pinocchio q[i]; joint 0 is fixed
FT_JOINT = 9  # tool0 -> gripper_palm
TCP_LINK = 12
FINGER_LINKS = (10, 11)
HOME_Q = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])  # elbow up, tool down, near the board


__all__ = ["SimCell", "SimConfig"]  # SimConfig lives in insertionctl.backend; named here for the simulator's users


class SimCell:
    """A `Cell` (`insertionctl.robot.interface`) in PyBullet for one task. Call `reset` before each trial."""

    def __init__(self, spec: TaskSpec, config: SimConfig | None = None, cameras: bool = True):
        self.spec = spec
        self.cfg = config or SimConfig()
        self.gripper = GripperGeometry(finger_gap=spec.grasp.finger_gap)
        self.client = pb.connect(pb.DIRECT)
        # sorted contact pairs: without them the solver order, and so the result, depends on
        # what the world did before the current episode, and a dataset would depend on how
        # work was split over workers (docs/decisions/0013-pybullet-margins-and-lock-limits.md)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.cfg.dt, numSolverIterations=self.cfg.solver_iterations,
                                     deterministicOverlappingPairs=1, physicsClientId=self.client)
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)
        self._load_arm()
        # L_final as the spec resolved it (derived from socket and grasp, or overridden)
        self.final_pose = Pose.from_xyz_quat(spec.final_pose.position, spec.final_pose.quaternion)
        self.inserted_plug = inserted_plug_in_world(spec.board, spec.socket)
        self.grip = nominal_grip(spec)
        self.sensor.set_payload(self._plug_com_in_tcp(self.grip))
        self.bodies: SceneBodies = build_scene(self.client, spec, self._plug_pose_for(self.final_pose, self.grip), physics=True)
        self.grasp = GraspJoint(self.client, self.arm, TCP_LINK, self.bodies.plug, spec.grasp, self.cfg.slip_threshold)
        self.lock = None if self.bodies.lock is None else LockJoint(self.client, self.bodies.lock, spec.socket.lock)
        self.judge = PlugJudge(self.client, self.bodies.plug, self.inserted_plug)
        self.renderer = None
        self.render_bodies = None
        if cameras:
            self.renderer = StereoRenderer(self.cfg.cameras)
            self.render_bodies = build_scene(self.renderer.client, spec, self.inserted_plug, physics=False)
            self._render_fingers = self._build_render_fingers()
        self._obstacle_bodies: list[tuple[int, int, Pose]] = []  # (client, body, pose on the unmoved board)
        self._inserted_home = self.inserted_plug
        self._board_home: list | None = None  # (client, body, pose) of the board's bodies before any move
        self._board_offset = Pose.identity()
        self._steps = 0
        self._q = HOME_Q.copy()
        self._dq = np.zeros(6)
        self._setpoints = SetpointGenerator(self.final_pose, self.cfg.motion)
        self._goal = self.final_pose

    # ---------------------------------------------------------------- set-up
    def _load_arm(self) -> None:
        import tempfile
        from pathlib import Path

        plug = self.spec.plug
        payload_com = self._plug_com_in_tcp(nominal_grip(self.spec))
        text_pin = arm_urdf_text(self.gripper, payload_mass=plug.mass, payload_com=payload_com)
        self.kin = Kinematics(text_pin)
        # PyBullet gets the arm without the payload: the plug is its own body there
        text = arm_urdf_text(self.gripper)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "ur5e_gripper.urdf"
            path.write_text(text)
            self.arm = pb.loadURDF(str(path), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                                   physicsClientId=self.client)
        for link in range(-1, pb.getNumJoints(self.arm, physicsClientId=self.client)):
            pb.changeDynamics(self.arm, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                              physicsClientId=self.client)
        # the default velocity motors would fight the torque commands
        pb.setJointMotorControlArray(self.arm, ARM_JOINTS, pb.VELOCITY_CONTROL, forces=[0.0] * 6,
                                     physicsClientId=self.client)
        self._tcp_in_tool0 = np.array([0.0, 0.0, self.gripper.tcp_distance])
        self.sensor = WristSensor(self.client, self.arm, FT_JOINT, self.gripper, plug.mass, self._tcp_in_tool0)

    def _plug_com_in_tcp(self, grip: Grip) -> np.ndarray:
        """Approximate plug centre of mass (the body's centre) in the TCP frame."""
        pins_len = max(p.length for p in self.spec.plug.pins)
        com_plug = np.array([0.0, 0.0, pins_len + self.spec.plug.body_size[2] / 2])
        return grip.plug_in_tcp().transform_point(com_plug)

    def _build_render_fingers(self) -> list[int]:
        from insertionctl.geometry.primitives import Box
        from insertionctl.sim.bodies import create_body

        fx, fy, fz = self.gripper.finger_size
        return [
            create_body(self.renderer.client, [Box((fx / 2, fy / 2, fz / 2), (0.0, 0.0, 0.0), 0.0)], Pose.identity(),
                        [0.6, 0.6, 0.62, 1.0], collision=False)
            for _ in FINGER_LINKS
        ]

    def _plug_pose_for(self, tcp: Pose, grip: Grip) -> Pose:
        return tcp @ grip.plug_in_tcp()

    def final_pose_for(self, grip: Grip) -> Pose:
        return final_pose_for(self.spec, self.final_pose, grip)

    # ---------------------------------------------------------------- episodes
    def reset(self, tcp: Pose, grip: Grip | None = None, lock_angle: float = 0.0) -> None:
        """Start an episode with the TCP at `tcp` (free space) holding the plug per `grip`
        (default: the nominal grasp); the lock cylinder, if any, at `lock_angle`."""
        self.grip = grip or nominal_grip(self.spec)
        self.sensor.set_payload(self._plug_com_in_tcp(self.grip))
        q = self.kin.inverse(tcp, HOME_Q)
        self._set_joints(q)
        plug_pose = self._plug_pose_for(tcp, self.grip)
        set_body_pose(self.client, self.bodies.plug, plug_pose)
        pb.resetBaseVelocity(self.bodies.plug, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        if self.lock is not None:
            self.lock.reset(lock_angle)
        self.grasp.attach(self.grip.plug_in_tcp())
        # contact points are the last step's until the next collision pass: without this the
        # stability check of the first tick read the previous episode's (an unstable trial
        # then failed every later one at t = 0)
        pb.performCollisionDetection(physicsClientId=self.client)
        self._steps = 0
        self._setpoints.reset(tcp)
        self._goal = tcp
        self.sensor.clear_tare()
        self._step_physics(50)
        self.sensor.tare(self.pose())
        self._steps = 0

    def _set_joints(self, q: np.ndarray) -> None:
        for i, j in enumerate(ARM_JOINTS):
            pb.resetJointState(self.arm, j, float(q[i]), 0.0, physicsClientId=self.client)
        self._q = np.asarray(q, dtype=float).copy()
        self._dq = np.zeros(6)

    # ---------------------------------------------------------------- Robot interface
    @property
    def time(self) -> float:
        return self._steps * self.cfg.dt

    @property
    def control_period(self) -> float:
        return self.cfg.dt * self.cfg.control_period

    @property
    def has_cameras(self) -> bool:
        return self.renderer is not None

    @property
    def has_lock(self) -> bool:
        return self.bodies.lock is not None

    def command(self, target: Pose) -> None:
        self._goal = target

    def advance(self, duration: float) -> None:
        n = int(round(duration / self.cfg.dt))
        self._step_physics(n)

    def pose(self) -> Pose:
        return self.kin.forward(self._q)

    def wrench(self) -> Wrench:
        w = self.sensor.contact(self.pose())
        return Wrench(w[:3].copy(), w[3:].copy())

    def observe(self, images: bool = True) -> Observation:
        pose = self.pose()
        left = right = None
        if images and self.renderer is not None:
            left, right = self.render(pose)
        return Observation(left, right, self.wrench(), pose, self.time)

    # ---------------------------------------------------------------- motion helpers
    def move_to(self, target: Pose, timeout: float = 5.0, tolerance: float = 2e-4,
                angle_tolerance: float = 2e-3, stop=None) -> bool:
        """Command `target` and advance until the TCP is within tolerance, `stop(self)` says
        so (checked every control tick), or `timeout` seconds pass. Returns whether it reached."""
        return move_until_reached(self, target, timeout, tolerance, angle_tolerance, stop,
                                  lambda: self._step_physics(self.cfg.control_period))

    # ---------------------------------------------------------------- ground truth
    def plug_pose(self) -> Pose:
        return self.judge.plug_pose()

    def plug_in_hole(self) -> Pose:
        return self.judge.plug_in_hole()

    def insertion_error(self) -> float:
        return self.judge.insertion_error()

    def lateral_error(self) -> float:
        return self.judge.lateral_error()

    def yaw_error(self) -> float:
        return self.judge.yaw_error()

    def lock_angle(self) -> float:
        if self.lock is None:
            raise ValueError(f"task {self.spec.name!r} has no lock")
        return self.lock.angle()

    def held_plug_in_tcp(self) -> Pose:
        """The plug pose in the TCP frame that the grasp holds it at (moves only on a slip)."""
        return self.grasp.held

    def grip_drift(self) -> float:
        return self.grasp.drift(self.pose(), self.plug_pose())

    # ---------------------------------------------------------------- scene variations
    def move_board(self, offset: Pose | None) -> None:
        """Displace the board and its socket by `offset` (world frame) from where the task puts
        them; None: back there. In the physics and the camera client; the judge and the obstacles
        on the board follow the socket, L_final (the robot's registration) does not."""
        from insertionctl.sim.bodies import body_pose

        if self._board_home is None:
            clients = [(self.client, self.bodies.board)] + \
                ([(self.renderer.client, self.render_bodies.board)] if self.renderer is not None else [])
            self._board_home = [(c, b, body_pose(c, b)) for c, bodies in clients for b in bodies]
        m = offset or Pose.identity()
        self._board_offset = m
        for client, body, home in self._board_home + self._obstacle_bodies:
            set_body_pose(client, body, m @ home)
        self.inserted_plug = m @ self._inserted_home
        self.judge.inserted_plug = self.inserted_plug

    def set_obstacles(self, obstacles) -> None:
        """Replace the distractor boxes on the board by `obstacles` (spec.obstacles.Obstacle;
        empty: none), in the physics and the camera client, on the board where it is now."""
        from insertionctl.geometry.primitives import Box
        from insertionctl.sim.bodies import create_body
        from insertionctl.sim.scene import MOVING_GROUP, STATIC_GROUP
        from insertionctl.spec.frames import board_in_world

        for client, body, _ in self._obstacle_bodies:
            pb.removeBody(body, physicsClientId=client)
        self._obstacle_bodies = []
        board = board_in_world(self.spec.board)
        clients = [(self.client, True)] + ([(self.renderer.client, False)] if self.renderer is not None else [])
        for o in obstacles or ():
            part = [Box((o.size[0] / 2, o.size[1] / 2, o.size[2] / 2), (0.0, 0.0, 0.0), 0.0)]
            pose = board @ Pose.from_xyz_rpy((o.center[0], o.center[1], o.size[2] / 2), (0.0, 0.0, o.yaw))
            for client, physics in clients:
                body = create_body(client, part, self._board_offset @ pose, list(o.rgba), collision=physics,
                                   friction=self.spec.board.friction)
                if physics:  # like the board: it meets the arm and the plug, not the board
                    pb.setCollisionFilterGroupMask(body, -1, STATIC_GROUP, MOVING_GROUP, physicsClientId=client)
                self._obstacle_bodies.append((client, body, pose))

    def set_lighting(self, light: Light | None) -> None:
        """Render the wrist views under `light` from now on (None: the nominal light)."""
        if self.renderer is not None:
            self.renderer.light = light or NOMINAL

    def render(self, tcp: Pose | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Stereo pair at the current state (cameras ride on the TCP)."""
        if self.renderer is None:
            raise ValueError("this cell was created without cameras")
        tcp = tcp or self.pose()
        rc = self.renderer.client
        plug = self.plug_pose()
        set_body_pose(rc, self.render_bodies.plug, plug)
        if self.bodies.lock is not None:
            pb.resetJointState(self.render_bodies.lock, 0, self.lock_angle(), physicsClientId=rc)
        for body, link in zip(self._render_fingers, FINGER_LINKS):
            state = pb.getLinkState(self.arm, link, computeForwardKinematics=True, physicsClientId=self.client)
            # link frame (indices 4:6); the finger box is centred on the link's inertial origin
            pos, orn = state[0], state[1]
            pb.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=rc)
        return self.renderer.render(tcp)

    def overview(self, size: tuple[int, int]) -> np.ndarray:
        from insertionctl.sim.snapshots import overview_image

        return overview_image(self, size)

    # ---------------------------------------------------------------- physics loop
    def _step_physics(self, n: int) -> None:
        c = self.client
        gains = self.cfg.gains
        for _ in range(n):
            if self._steps % self.cfg.control_period == 0:
                self._control_tick()
                self._check_stability()
            states = pb.getJointStates(self.arm, ARM_JOINTS, physicsClientId=c)
            self._q = np.array([s[0] for s in states])
            self._dq = np.array([s[1] for s in states])
            setpoint = self._setpoints.step(self.cfg.dt)
            tau, _ = impedance_torques(self.kin, self._q, self._dq, setpoint, gains, self._setpoints.twist,
                                       self._setpoints.acceleration)
            pb.setJointMotorControlArray(self.arm, ARM_JOINTS, pb.TORQUE_CONTROL, forces=tau.tolist(),
                                         physicsClientId=c)
            if self.lock is not None:
                self.lock.enforce_limits()
            pb.stepSimulation(physicsClientId=c)
            self._steps += 1
            if self._steps % self.cfg.ft_period == 0:
                self.sensor.sample()
        states = pb.getJointStates(self.arm, ARM_JOINTS, physicsClientId=c)
        self._q = np.array([s[0] for s in states])
        self._dq = np.array([s[1] for s in states])

    def _control_tick(self) -> None:
        """125 Hz: latch the commanded goal, let a slipping plug settle where it went."""
        self._setpoints.goal = self._goal
        if self.spec.grasp.slip:
            self.grasp.follow_slip(self.kin.forward(self._q), self.plug_pose())

    def _check_stability(self) -> None:
        if not (np.all(np.isfinite(self._q)) and np.all(np.isfinite(self._dq))):
            raise SimulationUnstable(f"non-finite joint state at t={self.time:.3f} s")
        if np.max(np.abs(self._dq)) > self.cfg.max_joint_speed:
            raise SimulationUnstable(
                f"joint speed {np.max(np.abs(self._dq)):.1f} rad/s exceeds {self.cfg.max_joint_speed} at t={self.time:.3f} s")
        contacts = pb.getContactPoints(bodyA=self.bodies.plug, physicsClientId=self.client)
        if contacts:
            deepest = min(cp[8] for cp in contacts)
            if deepest < -self.cfg.max_penetration:
                raise SimulationUnstable(f"plug penetrates {-deepest * 1e3:.2f} mm at t={self.time:.3f} s")

    # ---------------------------------------------------------------- poses
    def approach_pose(self, height: float = 0.03) -> Pose:
        """L_final raised by `height` along world z."""
        return raised(self.final_pose, height)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
        if self.client >= 0:
            pb.disconnect(self.client)
            self.client = -1

    def __enter__(self) -> "SimCell":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
