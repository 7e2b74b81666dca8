"""Task-space impedance control law (torque level), independent of the simulator.

tau = J^T (K e - D v) + g(q), with e the pose error (position; rotation vector of
R_target R^T, world frame) and v the frame's twist, both at the TCP in world-aligned axes.
The error is clipped so the commanded force and torque stay bounded whatever the target:
pressing a misaligned plug on the board pushes with at most K * max_position_error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from insertionctl.pose import Pose
from insertionctl.robot.kinematics import Kinematics


@dataclass(frozen=True)
class ImpedanceGains:
    stiffness: float = 2000.0  # translational K (N/m)
    damping: float = 120.0  # translational D (N s/m)
    rot_stiffness: float = 60.0  # rotational K (N m/rad)
    # kept low: explicit damping at 1 kHz makes the light wrist_3 + palm diverge when it is
    # too high (docs/decisions/0014-setpoint-generator-and-impedance.md)
    rot_damping: float = 1.0  # rotational D (N m s/rad)
    max_position_error: float = 0.010  # clip of |e_pos| (m): force bound = K * this
    max_rotation_error: float = 0.10  # clip of |e_rot| (rad)


def _clip(v: np.ndarray, limit: float) -> np.ndarray:
    n = math.sqrt(float(v @ v))
    return v if n <= limit else v * (limit / n)


_LOWER = np.tril_indices(6, -1)


def pose_error(target: Pose, current: Pose) -> np.ndarray:
    """6-vector: target - current position (m); rotation vector taking current to target (rad), world axes."""
    return pose_error_arrays(target.position, target.rotation, current.position, current.rotation)


def pose_error_arrays(p_target, r_target, p_current, r_current) -> np.ndarray:
    e = np.empty(6)
    e[:3] = p_target - p_current
    e[3:] = pin.log3(r_target @ r_current.T)
    return e


def impedance_torques(kin: Kinematics, q: np.ndarray, dq: np.ndarray, target: Pose, gains: ImpedanceGains,
                      target_twist: np.ndarray | None = None,
                      target_acceleration: np.ndarray | None = None) -> tuple[np.ndarray, Pose]:
    """Joint torques (N m) of the impedance law, and the current TCP pose.

    `target_twist` (linear m/s; angular rad/s, world axes) is the setpoint's own velocity: the
    damping acts on the velocity error, so a moving setpoint is tracked without lag.
    `target_acceleration` adds the inertial feed-forward M J^-1 a: without it the arm's coupled
    task-space inertia turns a vertical acceleration into a sideways error. Coriolis and
    centrifugal torques are compensated along with gravity.
    """
    position, rotation, jac, bias, mass_upper = kin.dynamics(q, dq)
    e = pose_error_arrays(target.position, target.rotation, position, rotation)
    e[:3] = _clip(e[:3], gains.max_position_error)
    e[3:] = _clip(e[3:], gains.max_rotation_error)
    v = jac @ dq
    if target_twist is not None:
        v = v - target_twist
    wrench = np.empty(6)
    wrench[:3] = gains.stiffness * e[:3] - gains.damping * v[:3]
    wrench[3:] = gains.rot_stiffness * e[3:] - gains.rot_damping * v[3:]
    tau = jac.T @ wrench + bias
    if target_acceleration is not None and target_acceleration.any():
        mass = mass_upper.copy()
        mass[_LOWER] = mass_upper.T[_LOWER]  # crba fills the upper triangle only
        tau += mass @ np.linalg.solve(jac, target_acceleration)
    return tau, Pose(position.copy(), rotation.copy())
