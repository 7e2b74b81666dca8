"""The YAML task document, as pydantic models: what a task file may contain, nothing resolved.

Units are explicit at this boundary: every dimensioned field ends in `_mm`, `_deg`, `_n`,
`_kg`, `_s`, `_nm` (N m) or `_nms` (N m s / rad). Optional fields left out (`None`) are derived by
`insertionctl.spec.loader`, which also converts to SI and runs the cross-field checks. The
models are strict (no silent str -> number coercion), refuse non-finite numbers (`.nan`, `.inf`)
and unknown keys, so a typo is an error, never an ignored setting; every quantity has a range
(the types below).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, PlainValidator, WithJsonSchema

NAMED_COLORS: dict[str, tuple[float, float, float, float]] = {
    "black": (0.05, 0.05, 0.05, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "grey": (0.5, 0.5, 0.5, 1.0),
    "gray": (0.5, 0.5, 0.5, 1.0),
    "dark_grey": (0.25, 0.25, 0.25, 1.0),
    "light_grey": (0.75, 0.75, 0.75, 1.0),
    "red": (0.8, 0.1, 0.1, 1.0),
    "green": (0.1, 0.6, 0.2, 1.0),
    "blue": (0.1, 0.3, 0.8, 1.0),
    "yellow": (0.95, 0.8, 0.1, 1.0),
    "orange": (0.95, 0.5, 0.1, 1.0),
    "purple": (0.5, 0.2, 0.7, 1.0),
    "cyan": (0.1, 0.7, 0.8, 1.0),
    "magenta": (0.8, 0.2, 0.6, 1.0),
    "brown": (0.45, 0.3, 0.15, 1.0),
    "wood": (0.72, 0.55, 0.35, 1.0),
    "brass": (0.78, 0.65, 0.3, 1.0),
}


def _color(value: Any) -> str | list[float]:
    if isinstance(value, str):
        if value not in NAMED_COLORS:
            got = value if len(value) <= 40 else value[:37] + "..."
            raise ValueError(f"unknown colour {got!r} (named colours: {', '.join(NAMED_COLORS)})")
        return value
    if (
        isinstance(value, list)
        and len(value) == 4
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) and 0.0 <= c <= 1.0 for c in value)
    ):
        return [float(c) for c in value]
    got = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
    raise ValueError(f"must be a colour name or [r, g, b, a] with each value in 0..1 (got {got})")


# A plain validator keeps colour errors to one message instead of one per union branch.
Color = Annotated[
    Any,
    PlainValidator(_color),
    WithJsonSchema(
        {
            "anyOf": [
                {"type": "string", "enum": list(NAMED_COLORS)},
                {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1}, "minItems": 4, "maxItems": 4},
            ]
        }
    ),
]

# --- physical quantities ---------------------------------------------------------------------
# Every number is finite (`allow_inf_nan=False` on every model) and every quantity has a range:
# generous for any cell a robot arm works in, small enough that no product or sum of them
# overflows or loses all precision. The cross-field checks in the loader narrow them further.

MAX_LENGTH_MM = 5000.0  # sizes, positions, offsets: 5 m either way
MAX_ANGLE_DEG = 360.0  # one full turn either way
MASS_KG = (0.001, 10.0)  # 1 g .. 10 kg
MAX_FRICTION = 10.0  # Coulomb coefficients; real ones are below 2
MAX_FORCE_N = 10_000.0
MAX_TORQUE_NM = 100.0  # also for damping, N m s / rad
MAX_TIME_S = 3600.0  # one hour
MAX_RATE_DEG_S = 3600.0
MAX_RATIO = 1000.0  # unitless factors such as Delta_Z
MAX_COUNT = 1_000_000  # iterations, samples, trials
MAX_LIGHT_FACTOR = 4.0  # scales the cell's nominal light; beyond, images are white
MAX_LIGHT_SPREAD_DEG = 80.0  # from the nominal direction, which points down from above
MAX_LIGHT_CHANGES = 20
MAX_OBSTACLES = 12  # distractors on the board per trial or iteration

Length = Annotated[float, Field(ge=-MAX_LENGTH_MM, le=MAX_LENGTH_MM)]
PositiveLength = Annotated[float, Field(gt=0, le=MAX_LENGTH_MM)]
NonNegativeLength = Annotated[float, Field(ge=0, le=MAX_LENGTH_MM)]
# a bevel wider than a hole's window margin (geometry.socket.WINDOW_MARGIN) would reach past it
MAX_CHAMFER_MM = 2.0
DEFAULT_CHAMFER_MM = 0.5  # see docs/decisions/0005-entry-chamfers.md
Angle = Annotated[float, Field(ge=-MAX_ANGLE_DEG, le=MAX_ANGLE_DEG)]
PositiveAngle = Annotated[float, Field(gt=0, le=MAX_ANGLE_DEG)]
NonNegativeAngle = Annotated[float, Field(ge=0, le=MAX_ANGLE_DEG)]
GraspYaw = Annotated[float, Field(ge=-90, le=90)]  # further round, the fingers hold another face of the plug
Mass = Annotated[float, Field(ge=MASS_KG[0], le=MASS_KG[1])]
Friction = Annotated[float, Field(ge=0, le=MAX_FRICTION)]
Force = Annotated[float, Field(gt=0, le=MAX_FORCE_N)]
Torque = Annotated[float, Field(ge=0, le=MAX_TORQUE_NM)]
Duration = Annotated[float, Field(gt=0, le=MAX_TIME_S)]
Rate = Annotated[float, Field(gt=0, le=MAX_RATE_DEG_S)]
Ratio = Annotated[float, Field(gt=0, le=MAX_RATIO)]
Count = Annotated[int, Field(gt=0, le=MAX_COUNT)]
NonNegativeCount = Annotated[int, Field(ge=0, le=MAX_COUNT)]

Vec2 = Annotated[list[Length], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[Length], Field(min_length=3, max_length=3)]
AngleVec3 = Annotated[list[Angle], Field(min_length=3, max_length=3)]
PositiveVec3 = Annotated[list[PositiveLength], Field(min_length=3, max_length=3)]
NonNegativeVec3 = Annotated[list[NonNegativeLength], Field(min_length=3, max_length=3)]
NonNegativeAngleVec3 = Annotated[list[NonNegativeAngle], Field(min_length=3, max_length=3)]


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


# --- cross-sections ------------------------------------------------------------------------


class Rectangle(_Doc):
    kind: Literal["rectangle"] = Field(description="Rectangle, width along x and height along y.")
    width_mm: PositiveLength = Field(description="Extent along the profile's x axis (mm).")
    height_mm: PositiveLength = Field(description="Extent along the profile's y axis (mm).")


class RoundedRectangle(_Doc):
    kind: Literal["rounded_rectangle"] = Field(description="Rectangle with rounded corners.")
    width_mm: PositiveLength = Field(description="Extent along the profile's x axis (mm).")
    height_mm: PositiveLength = Field(description="Extent along the profile's y axis (mm).")
    corner_radius_mm: PositiveLength = Field(description="Corner radius (mm), at most min(width, height) / 2.")


class Stadium(_Doc):
    kind: Literal["stadium"] = Field(description="Rectangle with fully rounded short sides (a slot).")
    width_mm: PositiveLength = Field(description="Extent along the profile's x axis (mm).")
    height_mm: PositiveLength = Field(description="Extent along the profile's y axis (mm).")


class Circle(_Doc):
    kind: Literal["circle"] = Field(description="Full disc.")
    diameter_mm: PositiveLength = Field(description="Diameter (mm).")


class HalfCircle(_Doc):
    kind: Literal["half_circle"] = Field(description="Half disc, flat side along x at the bottom (-y).")
    diameter_mm: PositiveLength = Field(description="Diameter of the full disc, i.e. the flat side's length (mm).")


class Trapezoid(_Doc):
    kind: Literal["trapezoid"] = Field(description="Isosceles trapezoid, the wide side at the bottom (-y).")
    width_mm: PositiveLength = Field(description="Bottom side length, along x (mm).")
    top_width_mm: PositiveLength = Field(description="Top side length, along x (mm).")
    height_mm: PositiveLength = Field(description="Distance between the two parallel sides, along y (mm).")


class Polygon(_Doc):
    kind: Literal["polygon"] = Field(description="Convex polygon.")
    vertices_mm: list[Vec2] = Field(
        min_length=3,
        description="Vertices [x, y] (mm), convex, either winding (stored counter-clockwise), "
        "centred on their bounding box.",
    )


Profile = Annotated[
    Union[Rectangle, RoundedRectangle, Stadium, Circle, HalfCircle, Trapezoid, Polygon],
    Field(discriminator="kind"),
]

# --- board and socket ----------------------------------------------------------------------


class BoardDoc(_Doc):
    position_mm: Vec3 = Field(description="Centre of the board's top face in the world frame, robot base at the origin (mm).")
    yaw_deg: Angle = Field(0.0, description="Board rotation about world z (deg).")
    size_mm: PositiveVec3 = Field(description="Board extent [x, y, thickness] (mm); thickness must exceed every hole depth.")
    color: Color = Field("wood", description="Board colour: a name or [r, g, b, a] in 0..1.")
    friction: Friction = Field(0.8, description="Board surface friction coefficient.")


PolygonalProfile = Annotated[Union[Rectangle, Trapezoid, Polygon], Field(discriminator="kind")]


class LobeDoc(_Doc):
    profile: PolygonalProfile = Field(description="Cross-section of the lobe: rectangle, trapezoid or polygon.")
    offset_mm: Vec2 = Field(description="Lobe centre in the hole frame (mm).")
    yaw_deg: Angle = Field(0.0, description="Lobe rotation about z in the hole frame (deg).")


class PostDoc(_Doc):
    profile: Profile = Field(description="Cross-section of the post.")
    offset_mm: Vec2 = Field([0.0, 0.0], description="Post centre in the hole frame (mm).")
    yaw_deg: Angle = Field(0.0, description="Post rotation about z in the hole frame (deg).")
    height_mm: PositiveLength = Field(description="Post height above the hole floor (mm), at most the hole depth.")


class HoleDoc(_Doc):
    profile: Profile = Field(description="Cross-section of the hole.")
    offset_mm: Vec2 = Field([0.0, 0.0], description="Hole centre in the socket frame (mm).")
    yaw_deg: Angle = Field(0.0, description="Hole rotation about z in the socket frame (deg).")
    depth_mm: PositiveLength = Field(description="Hole depth below the board's top face (mm).")
    lobes: list[LobeDoc] = Field(
        default_factory=list, max_length=16,
        description="Convex pieces joined to the profile, touching or overlapping it, for outlines that are not convex "
        "(a latch notch, a key's wards, a shell's key groove); the pin gets the same lobes, beside its bores where "
        "the hole has posts too.")
    posts: list[PostDoc] = Field(
        default_factory=list, max_length=16,
        description="Islands standing on the hole floor (a tongue, a centre pin); the pin gets a bore around each, "
        "the post grown by the clearance.")
    curve_segments: int = Field(
        16, ge=8, le=64, description="Edges of a full circle where the hole's (and its pin's) outlines are curved; "
        "fewer lets a thin curved shell be built of at most 16 thin boxes.")


class LockDoc(_Doc):
    radius_mm: PositiveLength = Field(description="Radius of the lock cylinder turning about the socket's z axis (mm).")
    lower_deg: Angle = Field(description="Lower joint limit (deg), <= 0: the key enters at 0.")
    upper_deg: Angle = Field(description="Upper joint limit (deg), >= 0.")
    friction_nm: Torque = Field(0.05, description="Coulomb joint friction torque (N m).")
    damping_nms: Torque = Field(0.01, description="Viscous joint damping (N m s / rad).")
    color: Color = Field("brass", description="Lock cylinder colour: a name or [r, g, b, a] in 0..1.")


class SocketDoc(_Doc):
    position_mm: Vec2 = Field([0.0, 0.0], description="Socket-frame origin on the board's top face, in the board frame (mm).")
    yaw_deg: Angle = Field(0.0, description="Socket rotation about z in the board frame (deg).")
    color: Color = Field("dark_grey", description="Socket (hole walls) colour: a name or [r, g, b, a] in 0..1.")
    insertion_depth_mm: PositiveLength | None = Field(
        None, description="How deep the pin tips sit when inserted (mm); default: the shallowest hole's depth."
    )
    holes: list[HoleDoc] = Field(min_length=1, description="The socket's holes; the plug gets one pin per hole.")
    lock: LockDoc | None = Field(None, description="Optional articulated lock; needs exactly one hole (the keyway).")
    chamfer_mm: Annotated[float, Field(ge=0, le=MAX_CHAMFER_MM)] = Field(
        DEFAULT_CHAMFER_MM, description="Entry chamfer: every hole's top edge bevelled at 45 deg, this wide and deep "
        "(mm); 0 for a sharp edge. Less than every hole's depth; a lock's keyway has none.")


# --- plug and grasp ------------------------------------------------------------------------


class PinDoc(_Doc):
    profile: Profile = Field(
        description="Real cross-section of the pin; same kind as its hole and at least 2 * clearance smaller."
    )


class PlugDoc(_Doc):
    clearance_mm: PositiveLength = Field(
        description="Gap per side between each pin and its hole wall (mm); pins are derived by insetting "
        "each hole's profile by it."
    )
    pin_length_mm: PositiveLength | None = Field(None, description="Pin length (mm); default: deepest hole + 5 mm.")
    body_size_mm: PositiveVec3 | None = Field(
        None, description="Plug body box above the pins [x, y, z] (mm); default: pins' bounding box + 4 mm per side, 15 mm high."
    )
    color: Color = Field("orange", description="Plug colour: a name or [r, g, b, a] in 0..1.")
    mass_kg: Mass = Field(0.02, description="Plug mass (kg).")
    friction: Friction = Field(0.5, description="Plug surface friction coefficient.")
    pins: list[PinDoc] | None = Field(
        None, description="Explicit pins, one per hole in the same order, instead of deriving them from holes and clearance."
    )


class NoiseDoc(_Doc):
    position_mm: NonNegativeVec3 = Field([0.2, 0.2, 0.0], description="Per-trial uniform half-widths on the grasp offset [x, y, z] (mm).")
    angle_deg: NonNegativeAngleVec3 = Field([0.0, 0.0, 1.0], description="Per-trial uniform half-widths on the grasp angle [roll, pitch, yaw] (deg).")


class SlipDoc(_Doc):
    enabled: bool = Field(True, description="Whether the plug may slip in the fingers.")
    max_force_n: Force = Field(40.0, description="Holding force above which the plug slips (N).")


class GraspDoc(_Doc):
    height_mm: PositiveLength | None = Field(
        None, description="TCP height above the pin tips (mm); default: the middle of the plug body."
    )
    offset_mm: Vec2 = Field([0.0, 0.0], description="TCP offset from the plug axis in the plug frame (mm).")
    angle_deg: AngleVec3 = Field([0.0, 0.0, 0.0], description="Nominal plug rotation in the fingers [roll, pitch, yaw] (deg).")
    noise: NoiseDoc = Field(default_factory=NoiseDoc, description="Per-trial grasp variation.")
    slip: SlipDoc = Field(default_factory=SlipDoc, description="Slip of the plug in the fingers.")


class FinalPoseDoc(_Doc):
    position_mm: Vec3 = Field(description="TCP position with the plug inserted, world frame (mm).")
    rpy_deg: AngleVec3 = Field([180.0, 0.0, 0.0], description="TCP orientation [roll, pitch, yaw] (deg); default: tool pointing down.")


# --- sequence and algorithm parameters -----------------------------------------------------


class InsertStep(_Doc):
    kind: Literal["insert"] = Field(description="Insert the plug down to the insertion depth.")


class RotateStep(_Doc):
    kind: Literal["rotate"] = Field(description="Turn the inserted plug (and the lock) about an axis.")
    axis: Literal["x", "y", "z"] = Field("z", description="Rotation axis in the plug frame; a lock turns about z.")
    angle_deg: Angle = Field(description="Signed angle relative to the previous step (deg).")
    tolerance_deg: PositiveAngle = Field(5.0, description="Allowed lock-angle error for success (deg).")


Step = Annotated[Union[InsertStep, RotateStep], Field(discriminator="kind")]


Factor = Annotated[float, Field(ge=0, le=MAX_LIGHT_FACTOR)]
FactorRange = Annotated[list[Factor], Field(min_length=2, max_length=2)]
Chance = Annotated[float, Field(ge=0, le=1)]


class LightingDoc(_Doc):
    """Light drawn afresh per trial (or per collection iteration), and optionally switched
    within it: the room lights on and off, a lamp moved, daylight against tungsten. Factors
    scale the cell's nominal light, so a range of [1, 1] is that light."""

    direction_spread_deg: Annotated[float, Field(ge=0, le=MAX_LIGHT_SPREAD_DEG)] = Field(
        45.0, description="The light's direction is drawn uniformly within this angle of the nominal one (deg).")
    intensity: FactorRange = Field([0.5, 1.5], description="Range of the diffuse (directional) light's factor on the nominal, drawn uniformly.")
    ambient: FactorRange = Field([0.5, 1.5], description="Range of the ambient light's factor on the nominal, drawn uniformly.")
    ambient_off_chance: Chance = Field(0.25, description="Chance that the ambient light is off (factor 0).")
    color_spread: Chance = Field(0.2, description="Each colour channel of the light is scaled by a factor drawn from [1 - this, 1].")
    shadow_chance: Chance = Field(0.5, description="Chance that objects cast shadows.")
    changes: Annotated[int, Field(ge=0, le=MAX_LIGHT_CHANGES)] = Field(
        0, description="Times the light is drawn again at a random moment within the trial or iteration; 0: one light each.")


LengthRange = Annotated[list[PositiveLength], Field(min_length=2, max_length=2)]
CountRange = Annotated[list[Annotated[int, Field(ge=0, le=MAX_OBSTACLES)]], Field(min_length=2, max_length=2)]


class BoardMotionDoc(_Doc):
    """The board, with its socket, moves once per trial after the policy has started: it glides
    to a shifted and turned pose, drawn afresh per trial, and stays there. The robot is not
    told: only what it sees and feels shows the move."""

    shift_mm: Annotated[float, Field(ge=0, le=20)] = Field(3.0, description="Half-width of the uniform shift of the socket "
                                                                            "in world x, and in y (mm).")
    turn_deg: Annotated[float, Field(ge=0, le=20)] = Field(3.0, description="Half-width of the uniform turn about the "
                                                                           "socket's vertical axis (deg).")
    start_s: Annotated[list[Annotated[float, Field(ge=0, le=600)]], Field(min_length=2, max_length=2)] = Field(
        [0.2, 1.0], description="Range of when the move starts after the policy does (s), drawn uniformly.")
    duration_s: Annotated[float, Field(gt=0, le=60)] = Field(0.5, description="How long the move takes (s), easing in "
                                                                                "and out.")


class RunawayStopDoc(_Doc):
    """Where a trial stops as a failure: the TCP this far beyond the region the localization
    error allows (evaluation.b_xy_mm and b_theta_deg about the start, and the evaluation's
    grasp_yaw_deg), as a real cell's safety limits would stop a loop that runs away."""

    beyond_mm: NonNegativeLength = Field(5.0, description="Past b_xy_mm, in world x and in y (mm).")
    beyond_deg: NonNegativeAngle | None = Field(
        15.0, description="Past b_theta_deg plus grasp_yaw_deg, about world z (deg). Not checked where the socket is "
                          "one round hole on its axis (posts round and on the axis too): a round plug's turn there is "
                          "free and invisible to the cameras, so it wanders. null: never checked.")


class ObstaclesDoc(_Doc):
    """Distractor boxes on the board around the socket, drawn afresh per trial (or per
    collection iteration): count, size and place, kept clear of the socket."""

    count: CountRange = Field([1, 4], description="Range of the number of boxes, drawn uniformly.")
    size_mm: LengthRange = Field([8.0, 25.0], description="Range of each box's side lengths in x and y (mm), each drawn uniformly.")
    height_mm: LengthRange = Field([5.0, 30.0], description="Range of each box's height above the board (mm).")
    keep_out_mm: PositiveLength = Field(25.0, description="No part of a box comes closer than this to the socket's origin (mm).")
    reach_mm: PositiveLength = Field(70.0, description="Every box's centre lies within this distance of the socket's origin (mm), and on the board.")
    colors: list[Color] = Field(["red", "green", "blue", "yellow", "white", "black"], min_length=1, max_length=32,
                                description="Each box takes one of these colours, drawn uniformly.")


class CollectionDoc(_Doc):
    # the paper's r_0 = 10 mm and theta_0 = 10 deg are "maximum" values; read as the std, they
    # put most board-touching samples beyond the +-5 mm execution starts from, where the policy
    # then fails (docs/decisions/0006-collection-spread-5mm-5deg.md)
    r0_mm: PositiveLength = Field(5.0, description="Algorithm 1 r_0: position std of the random targets (mm); the paper's maximum of 10 mm read as 2 std.")
    theta0_deg: NonNegativeAngle = Field(5.0, description="Algorithm 1 theta_0: std of the random targets' rotation about the tool axis (deg); the paper's maximum of 10 deg read as 2 std.")
    tilt0_deg: NonNegativeAngle = Field(0.0, description="Std of the random targets' tilt about the tool x and y axes (deg); default 0, as the evaluation's start error turns about the tool axis only (the paper draws all three angles with theta_0).")
    z_max_mm: PositiveLength = Field(50.0, description="Algorithm 1 z_max: maximum height of T_high above z_0 (mm).")
    iterations: Count = Field(150, description="Algorithm 1 N_tau: number of backward-learning iterations.")
    t_max_s: Duration = Field(1.0, description="Algorithm 1 t_max: reaching time per target (s).")
    points_per_move: Count = Field(10, description="Algorithm 1 P_rc: records per t_max.")
    unlabeled: NonNegativeCount = Field(150, description="Unlabeled samples around the hole.")
    regrasp: bool = Field(
        False, description="true: each labeled iteration holds the plug with its own draw of grasp.noise and registers "
                           "L_final for that grasp (a real cell: open and close the fingers with the plug seated, read the "
                           "TCP pose). false: every sample shares the nominal grasp, one registration as in the paper.")
    lighting: LightingDoc | None = Field(None, description="Vary the light between iterations (and within them); "
                                                           "null: the cell's nominal light. Part of the scene: it changes the data.")
    obstacles: ObstaclesDoc | None = Field(None, description="Distractor boxes around the socket, drawn per iteration; null: "
                                                             "none. Part of the scene: it changes the data.")
    grasp_yaws_deg: Annotated[list[GraspYaw], Field(min_length=1, max_length=16)] | None = Field(
        None, description="Grasp yaws of the labeled iterations, added to grasp.angle_deg and cycled: iteration i holds "
                          "the plug at the (i mod n)-th. Each iteration's labels are taken about L_final for its grasp, "
                          "and grasp_yaws_centre says where its targets are drawn. null: every iteration at the "
                          "nominal grasp. Part of the scene: it changes the data.")
    grasp_yaws_centre: Literal["grasp", "nominal"] = Field(
        "nominal", description="Where the targets of a turned-grasp iteration are drawn: nominal, about L_final for the "
                               "nominal grasp, as a trial with a turned grasp starts, so the plug arrives turned by the "
                               "grasp yaw and the label turns it back; grasp, about L_final for its own grasp (the plug "
                               "explores the hole aligned, as at yaw 0). Labels are taken about the iteration's own "
                               "grasp either way. Setting it needs grasp_yaws_deg.")


class ExecutionDoc(_Doc):
    policy: Literal["delta", "relation"] = Field("delta", description="Residual policy network used by Algorithm 2.")
    transition_radius_mm: PositiveLength = Field(20.0, description="Algorithm 2 R: transition radius (mm).")
    lowering_rate: Ratio = Field(10.0, description="Algorithm 2 Delta_Z: each step lowers by R / Delta_Z.")
    z_final_mm: PositiveLength = Field(0.5, description="Algorithm 2 z_final: finish when z - z_0 is below this (mm).")
    step_period_s: Duration = Field(0.08, description="Time between residual-policy steps (s); with R / Delta_Z it sets the lowering speed.")
    engaged_depth_mm: NonNegativeLength | None = Field(
        2.0, description="Once the pin tips are this far below the socket's top face (by the known z_0), the residual step "
                         "only lowers: it stops correcting x, y and orientation, and the walls guide the plug. null applies "
                         "Delta all the way down, as Algorithm 2 is written (mm).")
    engaged_from: Literal["face", "posts"] = Field(
        "posts", description="Where engaged_depth_mm counts from: the socket's top face, or the top of the deepest post "
                             "standing in a hole (the face where there is none). A shell around a post is held by the "
                             "outer walls before its bore meets the post, so corrections that stop at the face's "
                             "engaged depth leave the bore to land on the post's top edge.")
    contact_step_mm: PositiveLength | None = Field(
        0.6, description="While the wrist feels contact (contact_force_n), each residual step moves the plug at most this "
                         "far sideways, and does not lower while the correction it was asked for is larger: a plug "
                         "dragged or pressed across the face tilts in the fingers. Set it above what the network asks "
                         "for, wrongly, of a plug pressed on the face, or the plug is never pressed in "
                         "(docs/decisions/0029-contact-step-0.6-mm.md). null applies Delta in contact as in free space, "
                         "as Algorithm 2 is written (mm).")
    contact_force_n: Force = Field(2.0, description="The wrist force above which contact_step_mm applies (N).")
    unload_every: int | None = Field(
        2, ge=2, le=100, description="While the wrist feels contact (contact_force_n) above the engaged depth, every Nth "
                                     "residual step does not lower, so the plug is not pressed for that step and its "
                                     "correction can slide it where friction held it "
                                     "(docs/decisions/0026-unload-every-other-step.md). null lowers at every step, as "
                                     "Algorithm 2 is written.")
    tilt_limit_deg: NonNegativeAngle | None = Field(
        0.0, description="Each residual step commands the tool's tilt (about its x and y axes) within this angle of the "
                         "trial's start pose, whatever tilt it measures; 0 holds the start's tilt. A compliant wrist "
                         "pressed on the socket yields to the contact torque, a step taken from the measured pose keeps "
                         "what it yielded, and a network trained without tilt (collection.tilt0_deg 0) never asks it "
                         "back. Left out, it is null where collection.tilt0_deg is above 0 (the network then corrects "
                         "tilt itself). null steps from the tilt the wrist reads, as Algorithm 2 is written (deg).")
    face_search_mm: PositiveLength | None = Field(
        0.6, description="Pressed on the face above the engaged depth, a plug that stops lowering is walked along a "
                          "spiral around where it stalled, out to this radius, its turns at most twice the clearance "
                          "apart; where it drops it is held there, and where the spiral ends the network steps again "
                          "(docs/decisions/0031-face-search.md, 0035-face-search-by-default.md). null: the network "
                          "alone, as Algorithm 2 is written (mm).")
    runaway_stop: RunawayStopDoc | None = Field(
        default_factory=RunawayStopDoc,
        description="A residual policy's trial stops as a failure once the TCP is runaway_stop.beyond_mm or "
                    "beyond_deg past the region the localization error allows; it only stops, it never clips a "
                    "correction (docs/decisions/0033-runaway-stop.md). null: a trial runs to its timeout wherever "
                    "the corrections take it, as Algorithm 2 is written.")
    turn_rate_deg_s: Rate = Field(30.0, description="Multi-step: speed of a rotate step's commanded turn about the key axis (deg/s).")
    similarity: Literal["ncc", "features"] = Field(
        "ncc", description="Multi-step: how the current image pair is compared with the step's goal pair: `ncc`, normalised "
                           "cross-correlation of the grey images; `features`, cosine of the network's backbone features.")
    similarity_threshold: float = Field(0.95, gt=0, le=1, description="Multi-step: a rotate step is done once the similarity to its goal reaches this.")
    turn_overshoot_deg: PositiveAngle = Field(30.0, description="Multi-step: a rotate step fails if it turns this far past its nominal angle without reaching the goal (deg).")


class EvaluationDoc(_Doc):
    trials: Count = Field(200, description="Number of test trials.")
    b_xy_mm: NonNegativeLength = Field(5.0, description="B_xy: start-point half-width in x and y (mm).")
    b_theta_deg: NonNegativeAngle = Field(5.0, description="B_theta: start-angle half-width about z (deg).")
    b_z_mm: NonNegativeLength = Field(10.0, description="B_z: start-height half-width (mm).")
    success_tolerance_mm: PositiveLength = Field(1.0, description="Success when z - z_0 is below this (mm).")
    timeout_s: Duration = Field(10.0, description="A trial fails after this long (s).")
    grasp: Literal["fresh", "carry"] = Field(
        "fresh", description="fresh: each trial draws its grasp from grasp.noise (slip still acts within the trial); carry: "
                             "each trial starts with the grasp the previous one left, the paper's consecutive trials, which "
                             "is one draw for the whole run unless the plug slips.")
    lighting: LightingDoc | None = Field(None, description="Vary the light between trials (and within them); null: the "
                                                           "cell's nominal light. Evaluation only: it retrains nothing.")
    obstacles: ObstaclesDoc | None = Field(None, description="Distractor boxes around the socket, drawn per trial; null: none. "
                                                             "Evaluation only: it retrains nothing.")
    grasp_yaw_deg: Annotated[float, Field(gt=0, le=90)] | None = Field(None, description="Half-width of an extra grasp yaw drawn uniformly per "
                                                                  "trial, on top of grasp.noise (deg); null: none. "
                                                                  "Evaluation only: it retrains nothing.")
    board_motion: BoardMotionDoc | None = Field(None, description="Move the board during each trial; null: it stands "
                                                                  "still. Evaluation only: it retrains nothing.")


# --- the document --------------------------------------------------------------------------


class TaskDocument(_Doc):
    """One task file."""

    model_config = ConfigDict(title="insertionctl task", extra="forbid", strict=True)

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$", description="Task name, a slug equal to the file name without .yaml.")
    description: str = Field(description="What the task is, in prose (first sentence is its summary).")
    randomization: str = Field(description="What varies between trials, in prose.")
    success: str = Field(description="When a trial counts as a success, in prose.")
    tags: list[str] = Field([], description="Free-form labels.")
    board: BoardDoc = Field(description="The board the socket is cut into.")
    socket: SocketDoc = Field(description="The socket: holes, optional lock.")
    plug: PlugDoc = Field(description="The plug held by the robot.")
    grasp: GraspDoc = Field(default_factory=GraspDoc, description="How the fingers hold the plug.")
    final_pose: FinalPoseDoc | None = Field(
        None, description="Override of L_final, the TCP pose with the plug inserted; default: derived from the socket and grasp."
    )
    steps: list[Step] = Field([InsertStep(kind="insert")], min_length=1, description="Step sequence; the first is an insert.")
    collection: CollectionDoc = Field(default_factory=CollectionDoc, description="Data collection (Algorithm 1) parameters.")
    execution: ExecutionDoc = Field(default_factory=ExecutionDoc, description="Residual policy (Algorithm 2) parameters.")
    evaluation: EvaluationDoc = Field(default_factory=EvaluationDoc, description="Test procedure parameters.")


def json_schema() -> dict:
    """JSON schema of a task file, for editors."""
    schema = TaskDocument.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}
