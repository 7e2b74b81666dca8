"""The 6-D correction Delta = L_final - E, defined once for collection, training and the policies.

Delta = (dp, dtheta):
- dp = p_final - p_E: the translation from the current TCP position to the final one, in
  world axes (m).
- dtheta = log(R_final R_E^T): the rotation vector (axis * angle, rad, world axes) of the
  rotation that, applied on the left, turns the current TCP orientation into the final one.

So `apply_correction(E, correction(L_final, E)) == L_final` exactly, and a policy that
predicts Delta from what it sees moves by `apply_correction(current, Delta)`. With the tool
pointing down, a world-z rotation is a turn about the tool axis, so dtheta[2] is the yaw
correction the task's clearance is sensitive to, and dtheta[0:2] are tilts.
"""

from __future__ import annotations

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec, rotvec_from_rotation

AXES = ("x", "y", "z", "rx", "ry", "rz")
UNITS = ("m", "m", "m", "rad", "rad", "rad")


def correction(final: Pose, current: Pose) -> np.ndarray:
    """Delta = L_final - E (see module docstring), shape (6,)."""
    dp = final.position - current.position
    dtheta = rotvec_from_rotation(final.rotation @ current.rotation.T)
    return np.concatenate([dp, dtheta])


def apply_correction(current: Pose, delta) -> Pose:
    """The pose reached by adding `delta` to `current`: the inverse of `correction`."""
    delta = np.asarray(delta, dtype=float)
    return Pose(current.position + delta[:3], rotation_from_rotvec(delta[3:]) @ current.rotation)
