"""The resolved task specification: frozen dataclasses in SI units.

This is what every layer below `spec/` consumes. It is produced from a YAML file by
`insertionctl.spec.loader.load_task`, which converts the YAML's `_mm` / `_deg` fields to metres
and radians and fills every derived value (plug profiles from holes and clearance, grasp height,
final pose), so consumers never see optional or unit-suffixed fields.

Frames (all right-handed, z up unless stated):
- world: robot base on the table top, x away from the robot, z up.
- board: origin at the centre of the board's top face, axes rotated by `Board.yaw` about z.
- socket: origin on the board's top face at `Socket.position`, rotated by `Socket.yaw`.
  Hole offsets are given in this frame; the plug's pins use the same offsets.
- plug: origin at the pin tips at the socket-frame origin (x, y), z up along the pins towards
  the plug body. Inserted, the plug frame equals the socket frame shifted down by
  `Socket.insertion_depth`.
- tcp: the point between the fingertips, z along the tool axis (pointing down when inserting).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

ProfileKind = Literal[
    "rectangle", "rounded_rectangle", "stadium", "circle", "half_circle", "trapezoid", "polygon"
]
RGBA = tuple[float, float, float, float]
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Profile:
    """A convex cross-section centred on its bounding box, in its own 2-D frame (metres).

    - rectangle: `width` along x, `height` along y.
    - rounded_rectangle: as rectangle, corners rounded with `corner_radius`.
    - stadium: rounded_rectangle with `corner_radius = min(width, height) / 2`.
    - circle: `width == height ==` diameter.
    - half_circle: a half disc of diameter `width`, flat side along x at y = -height/2,
      `height = width / 2`.
    - trapezoid: `width` is the bottom (y = -height/2) side, `top_width` the top side.
    - polygon: `vertices`, convex, counter-clockwise; width/height are its bounding box.
    """

    kind: ProfileKind
    width: float
    height: float
    corner_radius: float = 0.0
    top_width: float = 0.0
    vertices: tuple[Vec2, ...] = ()


@dataclass(frozen=True)
class Lobe:
    """A convex piece joined to a hole's profile, for outlines that are not convex (a latch
    notch, a key's wards). The plug's pin gets the same lobe, inset by the clearance where it
    meets the hole wall."""

    profile: Profile  # rectangle, trapezoid or polygon
    offset: Vec2  # lobe centre in the hole frame (m)
    yaw: float  # (rad), in the hole frame


@dataclass(frozen=True)
class Post:
    """A convex island standing on a hole's floor (a tongue, a centre pin, an inlet's pins).
    The plug's pin gets a bore around it: the post grown by the clearance, the pin's length."""

    profile: Profile
    offset: Vec2  # post centre in the hole frame (m)
    yaw: float  # (rad), in the hole frame
    height: float  # above the hole floor (m), at most the hole's depth


@dataclass(frozen=True)
class Hole:
    """One hole of a socket."""

    profile: Profile  # the hole's cross-section
    offset: Vec2  # hole centre in the socket frame (m)
    yaw: float  # hole rotation about z in the socket frame (rad)
    depth: float  # hole depth below the board's top face (m)
    lobes: tuple[Lobe, ...] = ()
    posts: tuple[Post, ...] = ()
    segments: int = 16  # edges of a full circle in this hole's curved outlines


@dataclass(frozen=True)
class Lock:
    """An articulated lock: a cylinder turning about the socket's z axis, keyway = the socket hole."""

    radius: float  # cylinder radius (m)
    lower: float  # joint lower limit (rad)
    upper: float  # joint upper limit (rad)
    friction: float  # Coulomb joint friction torque (N m)
    damping: float  # viscous joint damping (N m s / rad)
    color: RGBA


@dataclass(frozen=True)
class Socket:
    position: Vec2  # socket-frame origin on the board's top face, in the board frame (m)
    yaw: float  # socket-frame rotation about z in the board frame (rad)
    holes: tuple[Hole, ...]
    insertion_depth: float  # how deep the pin tips sit when inserted (m), <= every hole depth
    color: RGBA
    lock: Lock | None = None
    chamfer: float = 0.0  # 45-degree entry bevel on every hole's top edge, this wide and deep (m)

    def turn_is_free(self) -> bool:
        """Whether a plug may turn freely in it: one round hole on the socket's axis, no lobes, its
        posts round and on the axis too, no lock. A turn there is neither held nor seen."""
        def centred_circle(profile, offset) -> bool:
            return profile.kind == "circle" and max(abs(offset[0]), abs(offset[1])) < 1e-9

        if self.lock is not None or len(self.holes) != 1:
            return False
        hole = self.holes[0]
        return centred_circle(hole.profile, hole.offset) and not hole.lobes and \
            all(centred_circle(p.profile, p.offset) for p in hole.posts)

    @property
    def post_top_depth(self) -> float:
        """Depth of the deepest post top below the top face (m), 0 without posts: the last edge a
        plug's bore has to find."""
        return max((h.depth - p.height for h in self.holes for p in h.posts), default=0.0)


@dataclass(frozen=True)
class Board:
    position: Vec3  # centre of the board's top face in the world frame (m)
    yaw: float  # rotation about world z (rad)
    size: Vec3  # x, y extent and thickness (m)
    color: RGBA
    friction: float


@dataclass(frozen=True)
class Pin:
    """One pin of the plug. Its real cross-section is `profile` inset by `inset` on every side.

    Derived pins (the usual case) carry the matching hole's profile unchanged and
    `inset == Plug.clearance`, so the geometry layer builds the exact inward offset for every
    kind. Pins given explicitly in the task file carry their own profile and `inset == 0`.
    """

    profile: Profile
    offset: Vec2  # in the plug frame (m), equal to the matching hole's offset
    yaw: float  # (rad)
    length: float  # (m)
    inset: float = 0.0  # (m)
    lobes: tuple[Lobe, ...] = ()  # the hole's lobes, inset like the profile
    bores: tuple[Post, ...] = ()  # the hole's posts; each bore is its post grown by `inset`
    segments: int = 16  # the hole's: a pin's facets face its hole's


@dataclass(frozen=True)
class Plug:
    pins: tuple[Pin, ...]
    clearance: float  # gap per side between every pin and its hole wall (m)
    body_size: Vec3  # box above the pins: x, y, z (m)
    color: RGBA
    mass: float  # (kg)
    friction: float


@dataclass(frozen=True)
class Grasp:
    """Where the fingers hold the plug, and how that varies between trials."""

    height: float  # TCP above the pin tips along the plug axis (m)
    offset: Vec2  # TCP offset from the plug axis in the plug frame (m)
    angle: Vec3  # nominal plug rotation in the fingers, roll/pitch/yaw about plug x, y, z (rad)
    noise_position: Vec3  # per-trial uniform noise half-width on the offset (m)
    noise_angle: Vec3  # per-trial uniform noise half-width on the angle (rad)
    slip: bool  # whether the plug may slip in the fingers
    slip_force: float  # grasp holding force above which it slips (N)
    finger_gap: float  # distance between the finger pads (m), derived from the plug body


@dataclass(frozen=True)
class FinalPose:
    """L_final: the TCP pose with the plug inserted (world frame)."""

    position: Vec3  # (m)
    quaternion: tuple[float, float, float, float]  # orientation of the TCP, (x, y, z, w)


@dataclass(frozen=True)
class Step:
    """One step of a multi-step sequence."""

    kind: Literal["insert", "rotate"]
    axis: Literal["x", "y", "z"] = "z"  # rotate: axis of the key / plug frame
    angle: float = 0.0  # rotate: signed angle relative to the previous step (rad)
    tolerance: float = 0.0  # rotate: allowed ground-truth joint-angle error (rad)


@dataclass(frozen=True)
class Lighting:
    """How the light varies; factors scale the cell's nominal light (see spec.lighting)."""

    direction_spread: float = 0.7853981633974483  # rad, 45 deg
    intensity: tuple[float, float] = (0.5, 1.5)
    ambient: tuple[float, float] = (0.5, 1.5)
    ambient_off_chance: float = 0.25
    color_spread: float = 0.2
    shadow_chance: float = 0.5
    changes: int = 0


@dataclass(frozen=True)
class Obstacles:
    """Distractor boxes around the socket (see spec.obstacles)."""

    count: tuple[int, int] = (1, 4)
    size: tuple[float, float] = (0.008, 0.025)  # side lengths in x and y (m)
    height: tuple[float, float] = (0.005, 0.030)  # (m)
    keep_out: float = 0.025  # no part closer to the socket origin (m)
    reach: float = 0.070  # centres within this of the socket origin (m)
    colors: tuple[RGBA, ...] = ((0.8, 0.1, 0.1, 1.0),)


@dataclass(frozen=True)
class BoardMotion:
    """The board moving during a trial (see spec.board_motion)."""

    shift: float = 0.003  # half-width of the uniform shift in world x and in y (m)
    turn: float = 0.05235987755982988  # half-width of the uniform turn about the socket's axis (rad), 3 deg
    start: tuple[float, float] = (0.2, 1.0)  # range of its start after the trial's (s)
    duration: float = 0.5  # (s)


@dataclass(frozen=True)
class Collection:
    """Algorithm 1 parameters (General Backward Learning)."""

    r0: float = 0.005  # position std of the random targets (m); the paper's 10 mm maximum as 2 std
    theta0: float = 0.08726646259971647  # angle std of the random targets (rad), 5 deg
    z_max: float = 0.050  # maximum height above z0 of T_high (m)
    iterations: int = 150  # N_tau
    t_max: float = 1.0  # reaching time budget per target (s)
    points_per_move: int = 10  # P_rc: records per t_max
    unlabeled: int = 150  # unlabeled samples around the hole
    tilt0: float = 0.0  # tilt std about the tool x and y axes (rad); the paper uses theta0 for all three
    regrasp: bool = False  # True: each labeled iteration its own grasp draw, labelled for that grasp
    lighting: Lighting | None = None  # None: the cell's nominal light
    obstacles: Obstacles | None = None  # None: a bare board
    grasp_yaws: tuple[float, ...] | None = None  # labeled iteration i at the nominal yaw + [i mod n] (rad); None: nominal
    grasp_yaws_centre: Literal["grasp", "nominal"] = "nominal"  # targets about the nominal L_final, or that grasp's


@dataclass(frozen=True)
class RunawayStop:
    """A residual policy's trial stops as a failure once its TCP is this far beyond the region
    the localization error (and the evaluation's grasp yaw) allows."""

    beyond_xy: float = 0.005  # m, per axis, past b_xy
    beyond_yaw: float | None = 0.2617993877991494  # rad past b_theta and the grasp yaw, 15 deg; None: never


@dataclass(frozen=True)
class Execution:
    """Algorithm 2 parameters (residual policy)."""

    policy: Literal["delta", "relation"] = "delta"
    transition_radius: float = 0.020  # R (m)
    lowering_rate: float = 10.0  # Delta_Z: delta_z = R / Delta_Z per step
    z_final: float = 0.0005  # finish when z - z0 below this (m)
    step_period: float = 0.08  # time between residual steps (s)
    turn_rate: float = 0.5235987755982988  # rotate steps: commanded turn speed (rad/s), 30 deg/s
    similarity: Literal["ncc", "features"] = "ncc"  # how a view is compared with a step's goal view
    similarity_threshold: float = 0.95  # a rotate step is done at this similarity
    turn_overshoot: float = 0.5235987755982988  # rotate steps fail this far past the nominal angle (rad), 30 deg
    engaged_depth: float | None = 0.002  # pins this far into the hole: only lower, no more Delta (m); None: never
    contact_step: float | None = 0.0006  # in contact: at most this far sideways per step, no lowering past it (m); None: off
    contact_force: float = 2.0  # wrist |F| above which contact_step applies (N)
    unload_every: int | None = 2  # pressed above the engaged depth: every Nth step does not lower; None: never
    tilt_limit: float | None = 0.0  # residual steps command at most this tilt from the start's (rad); None: any
    engaged_from: Literal["face", "posts"] = "posts"  # engaged_depth counts from the face, or below the deepest post top
    face_search: float | None = 0.0006  # a stalled press searches a spiral out to this radius (m); None: off
    runaway_stop: RunawayStop | None = RunawayStop()  # None: a trial runs to its timeout wherever it goes


@dataclass(frozen=True)
class Evaluation:
    trials: int = 200
    b_xy: float = 0.005  # localization error half-width in x and y (m)
    b_theta: float = 0.08726646259971647  # half-width about z (rad), 5 deg
    b_z: float = 0.010  # half-width of the start height error (m)
    success_tolerance: float = 0.001  # success when z - z0 < this (m)
    timeout: float = 10.0  # (s)
    grasp: str = "fresh"  # "fresh" per trial, or "carry" the previous trial's (see schema)
    lighting: Lighting | None = None  # None: the cell's nominal light
    obstacles: Obstacles | None = None  # None: a bare board
    grasp_yaw: float | None = None  # half-width of an extra uniform grasp yaw per trial (rad); None: none
    board_motion: BoardMotion | None = None  # None: the board stands still


@dataclass(frozen=True)
class TaskSpec:
    name: str
    description: str
    randomization: str
    success: str
    tags: tuple[str, ...]
    board: Board
    socket: Socket
    plug: Plug
    grasp: Grasp
    final_pose: FinalPose
    steps: tuple[Step, ...]
    collection: Collection = field(default_factory=Collection)
    execution: Execution = field(default_factory=Execution)
    evaluation: Evaluation = field(default_factory=Evaluation)
    source: str = ""  # file the spec was loaded from


def with_regrasp(spec: TaskSpec, regrasp: bool | None) -> TaskSpec:
    """`spec` collected with a grasp per labeled iteration (True) or one for all (False); None
    keeps the spec's own. A recipe's or a command's choice lands in the spec, not beside it, so
    its data and keys are those of a task file that says the same."""
    if regrasp is None or regrasp == spec.collection.regrasp:
        return spec
    return replace(spec, collection=replace(spec.collection, regrasp=regrasp))
