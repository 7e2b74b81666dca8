"""The UR5e with our parallel gripper as URDF text, shared by PyBullet and Pinocchio.

The airo-models UR5e is used as shipped except for two corrections that make PyBullet's
dynamics agree with Pinocchio's (see docs/architecture.md): links without `<inertial>` get a
negligible mass instead of PyBullet's default 1 kg, and mesh paths become absolute so the text
can be loaded from anywhere. Collision geometry of the arm is dropped: only the plug touches
the scene, and fewer collision shapes make every physics step cheaper.

The gripper is a rigid palm with two fixed finger pads (the grasp does not open or close
during a trial). It hangs from `tool0` by the fixed joint `ft_joint`, where the wrist
force/torque sensor sits, and carries the frame `tcp` between the fingertips.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

TINY_MASS = 1e-4  # kg: "massless" links; zero would make PyBullet treat the link as fixed


@dataclass(frozen=True)
class GripperGeometry:
    """Dimensions of the simple parallel gripper (metres, kilograms)."""

    tcp_distance: float = 0.145  # tool0 flange to the point between the fingertips, along tool z
    palm_size: tuple[float, float, float] = (0.06, 0.09, 0.06)  # x, y, z of the palm box
    palm_mass: float = 0.8
    finger_size: tuple[float, float, float] = (0.02, 0.008, 0.06)  # x, y (thickness), z (length)
    finger_mass: float = 0.05
    finger_gap: float = 0.02  # distance between the pads (set from the plug body)


def ur5e_urdf_path() -> Path:
    import airo_models

    return Path(airo_models.get_urdf_path("ur5e"))


def _box_inertia(mass: float, size) -> str:
    x, y, z = size
    ixx, iyy, izz = (mass / 12 * (y * y + z * z), mass / 12 * (x * x + z * z), mass / 12 * (x * x + y * y))
    return f'<inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{iyy:.9g}" iyz="0" izz="{izz:.9g}"/>'


def _box_link(name: str, size, mass: float, xyz, rgba: str) -> str:
    sx, sy, sz = size
    x, y, z = xyz
    return f"""
  <link name="{name}">
    <visual><origin xyz="{x} {y} {z}"/><geometry><box size="{sx} {sy} {sz}"/></geometry>
      <material name="{name}_mat"><color rgba="{rgba}"/></material></visual>
    <inertial><origin xyz="{x} {y} {z}"/><mass value="{mass}"/>{_box_inertia(mass, size)}</inertial>
  </link>"""


def _fixed_joint(name: str, parent: str, child: str, xyz=(0, 0, 0), rpy=(0, 0, 0)) -> str:
    return (
        f'\n  <joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/></joint>'
    )


def gripper_urdf_fragment(g: GripperGeometry, payload_mass: float = 0.0, payload_com=(0, 0, 0)) -> str:
    """Links and joints of the gripper below `tool0`, in the tool0 frame (z out of the flange).

    `payload_mass` at `payload_com` (tcp frame) is the held plug, added for Pinocchio only: in
    PyBullet the plug is a separate body.
    """
    px, py, pz = g.palm_size
    fx, fy, fz = g.finger_size
    finger_centre_y = g.finger_gap / 2 + fy / 2
    parts = [
        _box_link("gripper_palm", g.palm_size, g.palm_mass, (0, 0, pz / 2), "0.15 0.15 0.15 1"),
        _fixed_joint("ft_joint", "tool0", "gripper_palm"),
    ]
    for side, sign in (("left", 1), ("right", -1)):
        # finger pads hang from the palm down to just past the TCP
        parts.append(
            _box_link(f"finger_{side}", g.finger_size, g.finger_mass, (0, sign * finger_centre_y, g.tcp_distance - fz / 2 + 0.005), "0.6 0.6 0.62 1")
        )
        parts.append(_fixed_joint(f"finger_{side}_joint", "gripper_palm", f"finger_{side}"))
    tcp_inertial = f'<inertial><mass value="{TINY_MASS}"/>{_box_inertia(TINY_MASS, (0.001,) * 3)}</inertial>'
    if payload_mass > 0:
        cx, cy, cz = payload_com
        tcp_inertial = (
            f'<inertial><origin xyz="{cx} {cy} {cz}"/><mass value="{payload_mass}"/>'
            f"{_box_inertia(payload_mass, (0.01,) * 3)}</inertial>"
        )
    parts.append(f'\n  <link name="tcp">{tcp_inertial}</link>')
    parts.append(_fixed_joint("tcp_joint", "gripper_palm", "tcp", (0, 0, g.tcp_distance)))
    return "".join(parts)


def arm_urdf_text(gripper: GripperGeometry, payload_mass: float = 0.0, payload_com=(0, 0, 0)) -> str:
    """The corrected UR5e plus gripper as one URDF document."""
    path = ur5e_urdf_path()
    # drake:* attributes use an undeclared namespace prefix, which XML parsers reject
    raw = re.sub(r'\sdrake:[\w]+="[^"]*"', "", path.read_text())
    root = ET.fromstring(raw)
    for link in root.findall("link"):
        for col in link.findall("collision"):
            link.remove(col)
        for mesh in link.iter("mesh"):
            mesh.set("filename", str((path.parent / mesh.get("filename")).resolve()))
        if link.find("inertial") is None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value=str(TINY_MASS))
            ET.SubElement(inertial, "inertia", ixx="1e-9", ixy="0", ixz="0", iyy="1e-9", iyz="0", izz="1e-9")
    for trans in root.findall("transmission"):
        root.remove(trans)
    text = ET.tostring(root, encoding="unicode")
    fragment = gripper_urdf_fragment(gripper, payload_mass, payload_com)
    return text.replace("</robot>", fragment + "\n</robot>")
