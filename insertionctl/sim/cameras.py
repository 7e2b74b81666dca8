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
    # k > 1: render (k size)^2 points and average k x k blocks, as a sensor pixel integrates its
    # area. square_peg's yaw error on unseen data: 0.74 deg at 1, 0.60 at 2 (README, "Datasets").
    supersample: int = 1

    def __post_init__(self) -> None:
        if self.size < 1 or self.supersample < 1:
            raise ValueError(f"size and supersample must be positive, got {self.size} and {self.supersample}")


def camera_from_dict(d: dict) -> CameraConfig:
    """The camera a checkpoint or dataset records; those from before `supersample` existed
    were rendered one point per pixel."""
    return CameraConfig(**{"supersample": 1, **d})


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
        n, k = self.cfg.size, self.cfg.supersample
        images = []
        for eye in self._eyes:
            view = pb.computeViewMatrix(tcp.transform_point(eye).tolist(), aim.tolist(), up.tolist(), physicsClientId=self.client)
            _, _, rgba, _, _ = pb.getCameraImage(
                n * k, n * k, view, self.projection, renderer=pb.ER_TINY_RENDERER,
                shadow=0, lightDirection=[0.3, 0.2, 1.0], lightSpecularCoeff=0.0, physicsClientId=self.client,
            )
            rgb = np.asarray(rgba, dtype=np.uint8).reshape(n * k, n * k, 4)[:, :, :3]
            images.append(rgb.copy() if k == 1 else supersampled(rgb, k))
        return images[0], images[1]


def supersampled(rgb: np.ndarray, k: int) -> np.ndarray:
    """(k n, k n, 3) uint8 -> (n, n, 3): the mean of each k x k block, rounded.

    TinyRenderer samples one point per pixel, so an edge lands on whole pixels and a shift
    or turn smaller than a pixel does not show at all; a real sensor integrates the light
    over each pixel, and the grey levels of edge pixels then carry the sub-pixel position.
    """
    n = rgb.shape[0] // k
    blocks = rgb.reshape(n, k, n, k, 3).astype(np.float32).mean(axis=(1, 3))
    return np.rint(blocks).astype(np.uint8)
