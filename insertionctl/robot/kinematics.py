"""Pinocchio kinematics of the arm: forward kinematics, Jacobian, gravity torques, IK."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from insertionctl.pose import Pose
from insertionctl.robot.exceptions import IKDidNotConverge


class Kinematics:
    """Kinematics of a fixed-base arm described by URDF text, about one named frame."""

    def __init__(self, urdf_text: str, frame: str = "tcp"):
        self.model = pin.buildModelFromXML(urdf_text)
        self.data = self.model.createData()
        if not self.model.existFrame(frame):
            raise ValueError(f"URDF has no frame {frame!r}")
        self.frame_id = self.model.getFrameId(frame)
        self.nq = self.model.nq
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def forward(self, q) -> Pose:
        """Pose of the frame in the base frame at joint angles `q` (rad)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        m = self.data.oMf[self.frame_id]
        return Pose(m.translation.copy(), m.rotation.copy())

    def jacobian(self, q) -> np.ndarray:
        """6 x nq Jacobian (linear; angular) of the frame, in the world-aligned frame at its origin."""
        return pin.computeFrameJacobian(
            self.model, self.data, np.asarray(q, dtype=float), self.frame_id, pin.LOCAL_WORLD_ALIGNED
        )

    def gravity(self, q) -> np.ndarray:
        """Joint torques (N m) that hold the arm still against gravity."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def dynamics(self, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Everything the control law needs from one Pinocchio pass (computeAllTerms):
        frame position (m), rotation, world-aligned Jacobian, bias torques C(q, dq) dq + g(q)
        (N m) and the joint-space inertia matrix (upper triangle only, as crba fills it)."""
        pin.computeAllTerms(self.model, self.data, q, dq)
        m = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        jac = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        return m.translation, m.rotation, jac, self.data.nle, self.data.M

    def inverse(self, target: Pose, q0, tol: float = 1e-6, max_iter: int = 200, damping: float = 1e-6) -> np.ndarray:
        """Joint angles placing the frame at `target`, by damped least squares from `q0`.

        `tol` bounds the position error (m) and the orientation error (rad). Raises
        IKDidNotConverge when `max_iter` iterations do not reach it.
        """
        q = np.asarray(q0, dtype=float).copy()
        goal = pin.SE3(target.rotation, target.position)
        for _ in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            current = self.data.oMf[self.frame_id]
            # error expressed in the frame itself, so use the LOCAL Jacobian with it
            err = pin.log6(current.actInv(goal)).vector
            if np.linalg.norm(err[:3]) < tol and np.linalg.norm(err[3:]) < tol:
                return q
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL)
            dq = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), err)
            q = pin.integrate(self.model, q, dq)
        raise IKDidNotConverge(f"IK did not reach {tol:g} in {max_iter} iterations (error {np.linalg.norm(err):.3g})")
