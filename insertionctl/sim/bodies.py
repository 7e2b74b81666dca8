"""Rigid bodies made of geometry parts (boxes, z-cylinders, convex prisms).

Each object is one multibody whose base and fixed-joint links each carry one part. Links
rather than a compound shape because PyBullet silently keeps at most 16 children of a
compound, and because convex meshes need their collision margin set to zero per shape (the
default 1 mm margin inflates meshes outward, which would eat a sub-millimetre clearance).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from insertionctl.geometry.outline import halfplane_polygon, halfplanes
from insertionctl.geometry.primitives import BevelledPrism, Box, Cylinder, Prism, Wedge
from insertionctl.pose import Pose, quaternion_from_rotation, rotation_from_rpy
from insertionctl.sim.exceptions import SceneError


# Bullet inflates a convex mesh outward by its collision margin. `changeDynamics` can zero the
# margin of a body's base shape but not of its links, so a convex mesh on a link is shrunk by
# the margin instead: the inflated result has the exact flat faces, with its edges rounded by
# this radius (docs/decisions/0013-pybullet-margins-and-lock-limits.md).
CONVEX_MARGIN = 0.001  # m


def _shrunk(xy: np.ndarray, half_height: float, margin: float) -> tuple[np.ndarray, float]:
    normals, offsets = halfplanes(xy)
    extent = float(np.abs(xy).max()) + 1.0
    out = halfplane_polygon(normals, offsets - margin, extent)
    if len(out) < 3 or half_height <= margin:
        raise SceneError(f"a convex part thinner than {2 * margin * 1e3:.1f} mm cannot be simulated exactly on a link")
    return out, half_height - margin


def _shape(client: int, part, rgba, visual: bool, collision: bool, on_link: bool = False) -> tuple[int, int]:
    """(collision id, visual id) of one part, each carrying the part's offset in its own frame."""
    pos = [float(v) for v in part.position]
    orn = [0.0, 0.0, 0.0, 1.0]
    if isinstance(part, Box):
        orn = quaternion_from_rotation(rotation_from_rpy(0, 0, part.yaw)).tolist()
    frames_c = dict(collisionFramePosition=pos, collisionFrameOrientation=orn, physicsClientId=client)
    frames_v = dict(visualFramePosition=pos, visualFrameOrientation=orn, rgbaColor=rgba, physicsClientId=client)
    col = vis = -1
    if isinstance(part, Box):
        he = [float(v) for v in part.half_extents]
        if collision:
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=he, **frames_c)
        if visual:
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=he, **frames_v)
    elif isinstance(part, Cylinder):
        r, length = float(part.radius), 2.0 * float(part.half_length)
        if collision:
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=length, **frames_c)
        if visual:
            vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=length, **frames_v)
    elif isinstance(part, Prism):
        # the offset is baked into the vertices: a shape with a frame offset becomes a compound,
        # and a compound does not pass a zero collision margin on to its convex child
        cx, cy, cz = pos
        xy = np.asarray(part.vertices, dtype=float)
        hh = float(part.half_height)
        verts = [[x + cx, y + cy, z + cz] for z in (-hh, hh) for x, y in xy]
        frames_c.update(collisionFramePosition=[0.0, 0.0, 0.0])
        frames_v.update(visualFramePosition=[0.0, 0.0, 0.0])
        if collision:
            cxy, chh = _shrunk(xy, hh, CONVEX_MARGIN) if on_link else (xy, hh)
            cverts = [[x + cx, y + cy, z + cz] for z in (-chh, chh) for x, y in cxy]
            col = pb.createCollisionShape(pb.GEOM_MESH, vertices=cverts, **frames_c)
        if visual:
            n = len(xy)
            # side quads and fan-triangulated caps (convex polygon, CCW seen from +z)
            idx = []
            for i in range(n):
                j = (i + 1) % n
                idx += [i, j, n + j, i, n + j, n + i]
            for i in range(1, n - 1):
                idx += [n, n + i, n + i + 1, 0, i + 1, i]
            vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=idx, **frames_v)
    elif isinstance(part, (Wedge, BevelledPrism)):
        # vertices in the parent frame, as for a prism; only a base can zero its margin
        verts = part.vertices().tolist()
        frames_c.update(collisionFramePosition=[0.0, 0.0, 0.0])
        frames_v.update(visualFramePosition=[0.0, 0.0, 0.0])
        if collision:
            if on_link:
                raise SceneError(f"a {type(part).__name__} cannot be simulated exactly on a link")
            col = pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, **frames_c)
        if visual:
            vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=[i for f in part.triangles() for i in f],
                                       **frames_v)
    else:
        raise SceneError(f"unsupported part type {type(part).__name__}")
    if (collision and col < 0) or (visual and vis < 0):
        raise SceneError(f"PyBullet refused a {type(part).__name__} part")
    return col, vis


def create_body(client: int, parts, pose: Pose, rgba, mass: float = 0.0, visual: bool = True,
                collision: bool = True, friction: float = 0.5) -> int:
    """A body at `pose` made of `parts` (given in the body frame).

    A dynamic body (`mass` > 0) spreads its mass over the parts by volume, so its inertia is
    roughly right without a separate inertia model.
    """
    if not parts:
        raise SceneError("a body needs at least one part")
    # the thinnest wall boxes go on the base; a box whose every side is twice the margin is
    # exact on a link as well
    walls = sorted((p for p in parts if isinstance(p, Box) and p.wall), key=lambda b: min(b.half_extents))
    if walls:
        base, rest = walls[:MAX_COMPOUND_CHILDREN], walls[MAX_COMPOUND_CHILDREN:]
        if rest and min(rest[0].half_extents) < CONVEX_MARGIN:
            raise SceneError(f"a thin wall of {len(walls)} boxes cannot be simulated exactly: at most "
                             f"{MAX_COMPOUND_CHILDREN} boxes thinner than {2e3 * CONVEX_MARGIN:.0f} mm fit on one body")
        return _create_walled_body(client, base, [p for p in parts if p not in base], pose, rgba, mass, visual,
                                   collision, friction)
    shapes = [_shape(client, part, rgba, visual, collision, on_link=i > 0) for i, part in enumerate(parts)]
    volumes = np.array([part.volume for part in parts], dtype=float)
    masses = mass * volumes / volumes.sum() if mass > 0 else np.zeros(len(parts))
    return _assemble(client, parts, shapes, masses, pose, visual, friction,
                     [float(v) for v in parts[0].position] if mass > 0 else [0.0, 0.0, 0.0])


# PyBullet keeps at most this many children of a compound shape, and drops the rest silently.
MAX_COMPOUND_CHILDREN = 16


def _create_walled_body(client: int, walls: list[Box], others: list, pose: Pose, rgba, mass: float, visual: bool,
                        collision: bool, friction: float) -> int:
    """A body whose base is one compound of the thin-wall boxes. A box on a link keeps Bullet's
    margin, which rounds a box thinner than twice the margin past its own faces; on the base
    the margin is zeroed for every child (decision 0002)."""
    frames = dict(collisionFramePositions=[[float(v) for v in b.position] for b in walls],
                  collisionFrameOrientations=[quaternion_from_rotation(rotation_from_rpy(0, 0, b.yaw)).tolist()
                                              for b in walls], physicsClientId=client)
    col = vis = -1
    extents = [[float(v) for v in b.half_extents] for b in walls]
    if collision:
        col = pb.createCollisionShapeArray([pb.GEOM_BOX] * len(walls), halfExtents=extents, **frames)
    if visual:
        vis = pb.createVisualShapeArray([pb.GEOM_BOX] * len(walls), halfExtents=extents,
                                        visualFramePositions=frames["collisionFramePositions"],
                                        visualFrameOrientations=frames["collisionFrameOrientations"],
                                        rgbaColors=[rgba] * len(walls), physicsClientId=client)
    if (collision and col < 0) or (visual and vis < 0):
        raise SceneError("PyBullet refused a thin-wall compound")
    volumes = np.array([sum(b.volume for b in walls)] + [p.volume for p in others], dtype=float)
    masses = mass * volumes / volumes.sum() if mass > 0 else np.zeros(len(volumes))
    centre = np.average([b.position for b in walls], axis=0, weights=[b.volume for b in walls])
    shapes = [(col, vis)] + [_shape(client, part, rgba, visual, collision, on_link=True) for part in others]
    return _assemble(client, [None] + others, shapes, masses, pose, visual, friction,
                     [float(v) for v in centre] if mass > 0 else [0.0, 0.0, 0.0])


def _assemble(client: int, parts: list, shapes: list, masses, pose: Pose, visual: bool, friction: float,
              base_inertial: list[float]) -> int:
    """One multibody: the first shape on the base, every other on a fixed link."""
    n = len(parts) - 1
    zero3, ident = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
    body = pb.createMultiBody(
        baseMass=float(masses[0]),
        baseCollisionShapeIndex=shapes[0][0],
        baseVisualShapeIndex=shapes[0][1],
        # placed at the origin first: PyBullet positions a base by its centre of mass
        basePosition=[0.0, 0.0, 0.0],
        baseInertialFramePosition=base_inertial,
        linkMasses=[float(m) for m in masses[1:]],
        linkCollisionShapeIndices=[s[0] for s in shapes[1:]],
        linkVisualShapeIndices=[s[1] for s in shapes[1:]],
        linkPositions=[zero3] * n,
        linkOrientations=[ident] * n,
        # link frames sit at the body origin; their inertial frames must too, because PyBullet
        # places link visual shapes relative to the inertial frame, so an offset one would
        # draw the part out of place
        linkInertialFramePositions=[zero3] * n,
        linkInertialFrameOrientations=[ident] * n,
        linkParentIndices=[0] * n,
        linkJointTypes=[pb.JOINT_FIXED] * n,
        linkJointAxis=[[0.0, 0.0, 1.0]] * n,
        physicsClientId=client,
    )
    if body < 0:
        raise SceneError("PyBullet could not create the body")
    for link in range(-1, n):
        pb.changeDynamics(body, link, collisionMargin=0.0, lateralFriction=friction, restitution=0.0,
                          linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
        if visual:
            # matte: TinyRenderer's default specular term paints a white glare band across a
            # flat board seen at 45 degrees
            pb.changeVisualShape(body, link, specularColor=[0.0, 0.0, 0.0], physicsClientId=client)
    set_body_pose(client, body, pose)
    return body


MESHES = (Prism, Wedge, BevelledPrism)  # convex meshes: a static one is its own base body


def create_static(client: int, parts, pose: Pose, rgba, visual: bool = True, collision: bool = True,
                  friction: float = 0.5) -> list[int]:
    """Static bodies for `parts`: boxes and cylinders share one multibody; every convex mesh
    is its own base-only body so that its collision margin can be zeroed (see
    CONVEX_MARGIN)."""
    if not collision:
        return [create_body(client, parts, pose, rgba, visual=visual, collision=False)]
    prisms = [p for p in parts if isinstance(p, MESHES)]
    others = [p for p in parts if not isinstance(p, MESHES)]
    bodies = [create_body(client, others, pose, rgba, visual=visual, collision=collision, friction=friction)] if others else []
    bodies += [create_body(client, [p], pose, rgba, visual=visual, collision=collision, friction=friction) for p in prisms]
    return bodies


def inertial_offset(client: int, body: int) -> Pose:
    """The base's centre-of-mass frame in the body frame. PyBullet places and reports a base by
    this frame, not by the frame the parts were given in."""
    info = pb.getDynamicsInfo(body, -1, physicsClientId=client)
    return Pose.from_xyz_quat(info[3], info[4])


def body_pose(client: int, body: int) -> Pose:
    """Pose of the body frame (the frame its parts are given in), world frame."""
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    return Pose.from_xyz_quat(pos, orn) @ inertial_offset(client, body).inverse()


def set_body_pose(client: int, body: int, pose: Pose) -> None:
    com = pose @ inertial_offset(client, body)
    pb.resetBasePositionAndOrientation(body, com.position.tolist(), quaternion_from_rotation(com.rotation).tolist(),
                                       physicsClientId=client)
