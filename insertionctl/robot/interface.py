"""What a policy sees and commands: the same for the simulated cell and a real UR5e.

The paper's observation is O = (Img, F, M): a stereo pair from the two wrist cameras, and the
wrist force and moment. Poses are the TCP's in the world (robot base) frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from insertionctl.pose import Pose


@dataclass(frozen=True)
class Wrench:
    """Contact force (N) and moment (N m) at the wrist, in the TCP frame, tared."""

    force: np.ndarray
    moment: np.ndarray


@dataclass(frozen=True)
class Observation:
    left: np.ndarray | None  # H x W x 3 uint8, camera on the TCP's +x side (None: cameras off)
    right: np.ndarray | None  # H x W x 3 uint8, camera on the TCP's -x side
    wrench: Wrench
    pose: Pose  # TCP in the world frame
    time: float  # seconds since the episode began


class Robot(Protocol):
    """A compliant arm taking Cartesian pose targets, as in "move robot to T using an impedance controller"."""

    def observe(self, images: bool = True) -> Observation:
        """Latest sensor readings; images only when asked (rendering costs time)."""

    def command(self, target: Pose) -> None:
        """Set the Cartesian goal; the controller moves towards it at bounded speed."""

    def advance(self, duration: float) -> None:
        """Let `duration` seconds of robot time pass under the current command."""

    def pose(self) -> Pose:
        """Current TCP pose (world frame)."""

    def wrench(self) -> Wrench:
        """Latest tared wrench."""

    @property
    def time(self) -> float:
        """Seconds of robot time since the episode began."""
