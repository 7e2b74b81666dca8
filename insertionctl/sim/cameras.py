"""The two wrist cameras, rendered in a second PyBullet client that holds only what they see.

TinyRenderer touches every triangle in its client for every image, so rendering in the
physics client would pay for the UR5e's meshes on every frame. The render client holds the
board, socket, lock, plug and low-poly fingers as visual-only copies; their poses are copied
from the physics client before each frame.

Camera placement (TCP frame, z along the tool): both cameras look at a point `aim_depth`
below the TCP between the fingertips, from `distance` away, tilted 45 degrees off the tool
axis on opposite sides (+x and -x) of the finger opening, image up = TCP +y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb

from insertionctl.pose import Pose


@dataclass(frozen=True)
class CameraConfig:
    size: int = 64  # image width = height (px)
    # 45 deg: at 70 a 64 px image spent about 3 px on a 13 mm hole (measured on the contact sheet)
    fov_deg: float = 45.0  # vertical field of view (deg)
    tilt_deg: float = 45.0  # angle between the optical axis and the tool axis (deg)
    distance: float = 0.11  # camera to aim point (m)
    aim_depth: float = 0.040  # aim point below the TCP along the tool axis: just below the pin tips (m)
    near: float = 0.01  # (m)
    far: float = 1.0  # (m)


def camera_poses_in_tcp(cfg: CameraConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eye positions (2 x 3, left then right), the shared aim point and up vector, TCP frame."""
    t = np.deg2rad(cfg.tilt_deg)
    aim = np.array([0.0, 0.0, cfg.aim_depth])
    eyes = np.array([aim + cfg.distance * np.array([s * np.sin(t), 0.0, -np.cos(t)]) for s in (1.0, -1.0)])
    return eyes, aim, np.array([0.0, 1.0, 0.0])


def intrinsics(cfg: CameraConfig) -> dict:
    """Pinhole intrinsics of the square image (pixels)."""
    f = cfg.size / 2 / np.tan(np.deg2rad(cfg.fov_deg) / 2)
    return {"width": cfg.size, "height": cfg.size, "fx": f, "fy": f, "cx": cfg.size / 2, "cy": cfg.size / 2}


class StereoRenderer:
    """Owns the render-only client; `add` copies of bodies, `render` a stereo pair."""

    def __init__(self, cfg: CameraConfig):
        self.cfg = cfg
        self.client = pb.connect(pb.DIRECT)
        self.projection = pb.computeProjectionMatrixFOV(cfg.fov_deg, 1.0, cfg.near, cfg.far, physicsClientId=self.client)
        self._eyes, self._aim, self._up = camera_poses_in_tcp(cfg)

    def close(self) -> None:
        if self.client >= 0:
            pb.disconnect(self.client)
            self.client = -1

    def render(self, tcp: Pose) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB uint8 images seen from the TCP pose `tcp` (world frame)."""
        aim = tcp.transform_point(self._aim)
        up = tcp.rotation @ self._up
        images = []
        for eye in self._eyes:
            view = pb.computeViewMatrix(tcp.transform_point(eye).tolist(), aim.tolist(), up.tolist(), physicsClientId=self.client)
            _, _, rgba, _, _ = pb.getCameraImage(
                self.cfg.size, self.cfg.size, view, self.projection, renderer=pb.ER_TINY_RENDERER,
                shadow=0, lightDirection=[0.3, 0.2, 1.0], lightSpecularCoeff=0.0, physicsClientId=self.client,
            )
            images.append(np.asarray(rgba, dtype=np.uint8).reshape(self.cfg.size, self.cfg.size, 4)[:, :, :3].copy())
        return images[0], images[1]
