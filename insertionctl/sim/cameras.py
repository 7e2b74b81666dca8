"""The two wrist cameras, rendered in a second PyBullet client that holds only what they see.

TinyRenderer touches every triangle in its client for every image, so rendering in the
physics client would pay for the UR5e's meshes on every frame. The render client holds the
board, socket, lock, plug and low-poly fingers as visual-only copies; their poses are copied
from the physics client before each frame.

The rig itself (optics and placement) is `insertionctl.robot.camera_rig`.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from insertionctl.pose import Pose
from insertionctl.robot.camera_rig import CameraConfig, camera_poses_in_tcp
from insertionctl.spec.lighting import NOMINAL, Light

# TinyRenderer's own defaults, passed on every call: the renderer keeps the last values it was
# given, so a frame after a varied light would otherwise not be lit nominally again
AMBIENT, DIFFUSE = 0.6, 0.35


class StereoRenderer:
    """Owns the render-only client; `add` copies of bodies, `render` a stereo pair."""

    def __init__(self, cfg: CameraConfig):
        self.cfg = cfg
        self.client = pb.connect(pb.DIRECT)
        self.projection = pb.computeProjectionMatrixFOV(cfg.fov_deg, 1.0, cfg.near, cfg.far, physicsClientId=self.client)
        self._eyes, self._aim, self._up = camera_poses_in_tcp(cfg)
        self.light: Light = NOMINAL

    def close(self) -> None:
        if self.client >= 0:
            pb.disconnect(self.client)
            self.client = -1

    def render(self, tcp: Pose) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB uint8 images seen from the TCP pose `tcp` (world frame)."""
        aim = tcp.transform_point(self._aim)
        up = tcp.rotation @ self._up
        n, k = self.cfg.size, self.cfg.supersample
        light = self.light
        images = []
        for eye in self._eyes:
            view = pb.computeViewMatrix(tcp.transform_point(eye).tolist(), aim.tolist(), up.tolist(), physicsClientId=self.client)
            _, _, rgba, _, _ = pb.getCameraImage(
                n * k, n * k, view, self.projection, renderer=pb.ER_TINY_RENDERER,
                shadow=int(light.shadow), lightDirection=list(light.direction), lightSpecularCoeff=0.0,
                lightAmbientCoeff=AMBIENT * light.ambient, lightDiffuseCoeff=DIFFUSE * light.diffuse,
                physicsClientId=self.client,
            )
            rgb = np.asarray(rgba, dtype=np.uint8).reshape(n * k, n * k, 4)[:, :, :3]
            rgb = rgb.copy() if k == 1 else supersampled(rgb, k)
            images.append(rgb if light.color == NOMINAL.color else tinted(rgb, light.color))
        return images[0], images[1]


def tinted(rgb: np.ndarray, gain) -> np.ndarray:
    """The light's colour, as a gain per channel: TinyRenderer's own light colour acts on the
    specular term only, which these scenes leave off."""
    return np.clip(np.rint(rgb.astype(np.float32) * np.asarray(gain, dtype=np.float32)), 0, 255).astype(np.uint8)


def supersampled(rgb: np.ndarray, k: int) -> np.ndarray:
    """(k n, k n, 3) uint8 -> (n, n, 3): the mean of each k x k block, rounded.

    TinyRenderer samples one point per pixel, so an edge lands on whole pixels and a shift
    or turn smaller than a pixel does not show at all; a real sensor integrates the light
    over each pixel, and the grey levels of edge pixels then carry the sub-pixel position.
    """
    n = rgb.shape[0] // k
    blocks = rgb.reshape(n, k, n, k, 3).astype(np.float32).mean(axis=(1, 3))
    return np.rint(blocks).astype(np.uint8)
