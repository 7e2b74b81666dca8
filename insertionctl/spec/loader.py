"""Task file -> `TaskSpec`: parse YAML with line numbers, validate, cross-check, convert to SI.

Every problem of a file is collected (schema errors, duplicate keys and the cross-field checks
below) and raised together as one `SpecError`, each problem pointing at the line of the
offending key. Reading and parsing (size, nesting and alias limits, line numbers) and the
wording of schema errors are shared with the recipe loader, in `insertionctl.spec.document`. Cross-field checks run on every top-level section that passed the schema, so a
typo in `grasp` does not hide a hole that is too deep.

Conventions decided here:
- Pins are derived from the holes: `Pin.profile` is the hole's profile and `Pin.inset` the
  clearance, so the geometry layer builds the exact inward offset for every kind. Explicit
  `plug.pins` keep their own profile with `inset = 0`; they must be the same kind as their
  hole and fit it with the stated clearance.
- Polygon vertices may be given in either winding and are stored counter-clockwise; they must
  be convex and centred on their bounding box (so the hole offset says where the hole is,
  not a hidden shift in the vertices).
- Hole-in-board and hole-overlap checks use each hole's rotated bounding box, which is exact
  for rectangles and conservative for round shapes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import TypeAdapter

from insertionctl.pose import quaternion_from_rotation, rotation_from_rpy
from insertionctl.spec import document, frames, task
from insertionctl.spec.document import Finding, Loc
from insertionctl.spec.errors import Problem, SpecError
from insertionctl.spec.schema import NAMED_COLORS, TaskDocument
from insertionctl.units import deg, mm

BOARD_MARGIN_MM = 3.0  # wall between a hole (or the lock) and the board edge
FIT_TOLERANCE_MM = 1e-6  # slack on explicit-pin fit comparisons, against float round-off
DEFAULT_PIN_EXTRA_MM = 5.0  # default pin length = deepest hole + this
BODY_MARGIN_MM = 4.0  # default plug body = pins' bounding box + this per side
BODY_HEIGHT_MM = 15.0


def load_task(path: str | Path) -> task.TaskSpec:
    """Load, validate and resolve a task file into SI units. Raises `SpecError`."""
    doc, shown = _load(Path(path))
    return _build(doc, shown)


def load_task_document(path: str | Path) -> TaskDocument:
    """The validated, cross-checked but unresolved document (YAML units). Raises `SpecError`."""
    return _load(Path(path))[0]


def _load(path: Path) -> tuple[TaskDocument, str]:
    shown = document.display(path)
    data, lines, findings = document.parse_yaml(document.read_text(path, shown, "task file"), shown)
    if not isinstance(data, dict):
        raise document.not_a_mapping(shown, data, "task file")

    def problem(loc: Loc, message: str) -> Problem:
        return document.problem(shown, lines, loc, message)

    problems = [problem(loc, msg) for loc, msg in findings]
    doc, schema_problems, errors = document.validate(TaskDocument, data, shown, lines)
    problems += schema_problems
    if doc is not None:
        sections = {name: getattr(doc, name) for name in TaskDocument.model_fields}
    else:
        sections = _valid_sections(data, errors)
    problems += [problem(loc, msg) for loc, msg in _cross_check(sections, path.stem)]
    if problems:
        problems.sort(key=lambda p: p.line or 0)
        raise SpecError(problems)
    assert doc is not None
    return doc, shown


def _num(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value) if isinstance(value, str) else str(value)


def _valid_sections(data: dict, errors: list[dict]) -> dict[str, Any]:
    """The top-level sections that pass the schema on their own, validated."""
    bad = {err["loc"][0] for err in errors if err["loc"]}
    sections: dict[str, Any] = {}
    for name, field in TaskDocument.model_fields.items():
        if name in bad:
            continue
        if name in data:
            sections[name] = TypeAdapter(Annotated[field.annotation, field]).validate_python(data[name])
        else:
            sections[name] = field.get_default(call_default_factory=True)
    return sections


# --- derived values, in mm, shared by the checks and the conversion -------------------------


def _bbox_mm(p) -> tuple[float, float]:
    """Bounding box (width, height) of a profile document."""
    if p.kind == "circle":
        return p.diameter_mm, p.diameter_mm
    if p.kind == "half_circle":
        return p.diameter_mm, p.diameter_mm / 2
    if p.kind == "trapezoid":
        return max(p.width_mm, p.top_width_mm), p.height_mm
    if p.kind == "polygon":
        v = np.array(p.vertices_mm)
        return float(np.ptp(v[:, 0])), float(np.ptp(v[:, 1]))
    return p.width_mm, p.height_mm


def _hole_bbox_mm(hole) -> tuple[float, float]:
    """Bounding box (width, height) of a hole with its lobes, centred on the hole centre (so
    the hole offset still says where the box is): the lobes' farthest reach on each side."""
    reach = np.array(_bbox_mm(hole.profile)) / 2
    for lobe in hole.lobes:
        reach = np.maximum(reach, np.abs(lobe.offset_mm) + _half_extents(deg(lobe.yaw_deg), *_bbox_mm(lobe.profile)))
    return float(2 * reach[0]), float(2 * reach[1])


def _vertices_mm(p) -> np.ndarray:
    """Counter-clockwise vertices of a trapezoid or polygon document."""
    if p.kind == "trapezoid":
        w, t, h = p.width_mm / 2, p.top_width_mm / 2, p.height_mm / 2
        return np.array([[-w, -h], [w, -h], [t, h], [-t, h]])
    v = np.array(p.vertices_mm, dtype=float)
    return v[::-1] if _signed_area(v) < 0 else v


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _inset_polygon(v: np.ndarray, d: float) -> np.ndarray:
    """A convex CCW polygon moved inwards by `d` on every edge (exact for convex polygons)."""
    out = v
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        edge = b - a
        if not np.any(edge):
            continue  # repeated vertex; the convexity check reports it
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)  # inward for CCW
        out = _clip(out, a + d * normal, normal)
        if len(out) == 0:
            break
    return out


def _clip(poly: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman: keep the part of `poly` on the `normal` side of the line."""
    kept = []
    side = (poly - point) @ normal
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        if side[i] >= 0:
            kept.append(poly[i])
        if (side[i] >= 0) != (side[j] >= 0):
            kept.append(poly[i] + (poly[j] - poly[i]) * side[i] / (side[i] - side[j]))
    return np.array(kept).reshape(-1, 2)


def _inradius_mm(p) -> float:
    """Largest clearance that still leaves a pin of positive size."""
    if p.kind in ("rectangle", "rounded_rectangle", "stadium"):
        return min(p.width_mm, p.height_mm) / 2
    if p.kind == "circle":
        return p.diameter_mm / 2
    if p.kind == "half_circle":
        return p.diameter_mm / 4
    v = _vertices_mm(p)
    lo, hi = 0.0, max(_bbox_mm(p)) / 2
    for _ in range(50):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if abs(_signed_area(_inset_polygon(v, mid))) > 1e-12 else (lo, mid)
    return lo


def _insertion_depth_mm(socket) -> float:
    return socket.insertion_depth_mm if socket.insertion_depth_mm is not None else min(h.depth_mm for h in socket.holes)


def _pin_length_mm(socket, plug) -> float:
    return plug.pin_length_mm if plug.pin_length_mm is not None else max(h.depth_mm for h in socket.holes) + DEFAULT_PIN_EXTRA_MM


def _pin_boxes_mm(socket, plug) -> list[tuple[np.ndarray, float, float, float]]:
    """(centre, yaw rad, width, height) of each pin's bounding box in the plug frame."""
    boxes = []
    for i, hole in enumerate(socket.holes):
        if plug.pins is not None and i < len(plug.pins):
            w, h = _bbox_mm(plug.pins[i].profile)
        else:
            w, h = (s - 2 * plug.clearance_mm for s in _hole_bbox_mm(hole))
        boxes.append((np.array(hole.offset_mm, dtype=float), deg(hole.yaw_deg), w, h))
    return boxes


def _half_extents(yaw: float, w: float, h: float) -> np.ndarray:
    """Axis-aligned half extents of a w x h box rotated by `yaw`."""
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    return np.array([c * w / 2 + s * h / 2, s * w / 2 + c * h / 2])


def _body_size_mm(socket, plug) -> list[float]:
    if plug.body_size_mm is not None:
        return plug.body_size_mm
    reach = np.zeros(2)
    for centre, yaw, w, h in _pin_boxes_mm(socket, plug):
        reach = np.maximum(reach, np.abs(centre) + _half_extents(yaw, w, h))
    # Centred on the plug axis so the default grasp (on the axis) is in the middle of the body.
    return [float(2 * reach[0] + 2 * BODY_MARGIN_MM), float(2 * reach[1] + 2 * BODY_MARGIN_MM), BODY_HEIGHT_MM]


def _grasp_height_mm(socket, plug, grasp) -> float:
    if grasp.height_mm is not None:
        return grasp.height_mm
    return _pin_length_mm(socket, plug) + _body_size_mm(socket, plug)[2] / 2


def _hole_box_in_board(socket, hole) -> tuple[np.ndarray, float]:
    """Centre (mm) and yaw (rad) of a hole in the board frame."""
    sy = deg(socket.yaw_deg)
    rot = np.array([[math.cos(sy), -math.sin(sy)], [math.sin(sy), math.cos(sy)]])
    return np.array(socket.position_mm) + rot @ np.array(hole.offset_mm), sy + deg(hole.yaw_deg)


def _boxes_overlap(c1, yaw1, size1, c2, yaw2, size2) -> bool:
    """Separating-axis test of two rotated rectangles; touching counts as overlapping."""
    axes = [np.array([math.cos(a), math.sin(a)]) for a in (yaw1, yaw1 + math.pi / 2, yaw2, yaw2 + math.pi / 2)]
    d = np.asarray(c2) - np.asarray(c1)

    def radius(yaw, size, axis):
        u, v = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
        return abs(u @ axis) * size[0] / 2 + abs(v @ axis) * size[1] / 2

    return all(abs(d @ a) <= radius(yaw1, size1, a) + radius(yaw2, size2, a) for a in axes)


# --- cross-field checks --------------------------------------------------------------------
# Each yields (path, message); `_cross_check` runs those whose sections passed the schema.


def _check_profiles(socket, plug) -> Iterator[Finding]:
    """Shape rules the schema cannot express: corner radii, polygon convexity and centring."""
    profiles = [(("socket", "holes", i, "profile"), h.profile) for i, h in enumerate(socket.holes)]
    profiles += [(("plug", "pins", i, "profile"), p.profile) for i, p in enumerate(plug.pins or [])]
    for i, h in enumerate(socket.holes):
        profiles += [(("socket", "holes", i, part, j, "profile"), x.profile)
                     for part in ("lobes", "posts") for j, x in enumerate(getattr(h, part))]
    for loc, p in profiles:
        if p.kind == "rounded_rectangle" and p.corner_radius_mm > min(p.width_mm, p.height_mm) / 2:
            limit = min(p.width_mm, p.height_mm) / 2
            yield (*loc, "corner_radius_mm"), f"must be <= min(width, height) / 2 = {_num(limit)} (got {_num(p.corner_radius_mm)})"
        if p.kind == "polygon":
            v = np.array(p.vertices_mm, dtype=float)
            edges = np.roll(v, -1, axis=0) - v
            cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
            if not (np.all(cross > 0) or np.all(cross < 0)):
                yield (*loc, "vertices_mm"), "must be a strictly convex polygon (no reflex, repeated or collinear vertices)"
                continue
            centre = (v.min(axis=0) + v.max(axis=0)) / 2
            if np.any(np.abs(centre) > FIT_TOLERANCE_MM):
                yield (*loc, "vertices_mm"), (
                    f"must be centred on their bounding box (its centre is at [{_num(centre[0])}, {_num(centre[1])}]); "
                    "shift them and move the hole with offset_mm"
                )


def _check_holes_in_board(board, socket) -> Iterator[Finding]:
    limit = np.array(board.size_mm[:2]) / 2 - BOARD_MARGIN_MM
    for i, hole in enumerate(socket.holes):
        centre, yaw = _hole_box_in_board(socket, hole)
        reach = np.abs(centre) + _half_extents(yaw, *_hole_bbox_mm(hole))
        if np.any(reach > limit + FIT_TOLERANCE_MM):
            margin = np.array(board.size_mm[:2]) / 2 - reach
            yield ("socket", "holes", i), (
                f"hole is not inside the board with a {_num(BOARD_MARGIN_MM)} mm margin "
                f"(margin x {_num(round(margin[0], 3))} mm, y {_num(round(margin[1], 3))} mm)"
            )


def _check_holes_apart(socket) -> Iterator[Finding]:
    for i, a in enumerate(socket.holes):
        for j in range(i + 1, len(socket.holes)):
            b = socket.holes[j]
            if _boxes_overlap(a.offset_mm, deg(a.yaw_deg), _hole_bbox_mm(a), b.offset_mm, deg(b.yaw_deg), _hole_bbox_mm(b)):
                yield ("socket", "holes", j), f"overlaps socket.holes[{i}] (their bounding boxes touch or intersect)"


def _check_hole_depths(board, socket) -> Iterator[Finding]:
    for i, hole in enumerate(socket.holes):
        if hole.depth_mm >= board.size_mm[2]:
            yield ("socket", "holes", i, "depth_mm"), (
                f"must be < the board thickness {_num(board.size_mm[2])} mm (got {_num(hole.depth_mm)})"
            )


def _check_insertion_depth(socket) -> Iterator[Finding]:
    depth = socket.insertion_depth_mm
    if depth is None:
        return
    i = min(range(len(socket.holes)), key=lambda k: socket.holes[k].depth_mm)
    if depth > socket.holes[i].depth_mm:
        yield ("socket", "insertion_depth_mm"), (
            f"must be <= every hole depth; socket.holes[{i}] is {_num(socket.holes[i].depth_mm)} mm deep (got {_num(depth)})"
        )


def _lighting(doc) -> task.Lighting | None:
    if doc is None:
        return None
    return task.Lighting(deg(doc.direction_spread_deg), tuple(doc.intensity), tuple(doc.ambient), doc.ambient_off_chance,
                         doc.color_spread, doc.shadow_chance, doc.changes)


def _obstacles(doc) -> task.Obstacles | None:
    if doc is None:
        return None
    return task.Obstacles(tuple(doc.count), (mm(doc.size_mm[0]), mm(doc.size_mm[1])),
                          (mm(doc.height_mm[0]), mm(doc.height_mm[1])), mm(doc.keep_out_mm), mm(doc.reach_mm),
                          tuple(_rgba(c) for c in doc.colors))


def _runaway_stop(doc) -> task.RunawayStop | None:
    return None if doc is None else task.RunawayStop(mm(doc.beyond_mm), None if doc.beyond_deg is None else deg(doc.beyond_deg))


def _board_motion(doc) -> task.BoardMotion | None:
    if doc is None:
        return None
    return task.BoardMotion(mm(doc.shift_mm), deg(doc.turn_deg), tuple(doc.start_s), doc.duration_s)


# the [low, high] pairs of each scene variation
_RANGES = {"lighting": ("intensity", "ambient"), "obstacles": ("count", "size_mm", "height_mm"), "board_motion": ("start_s",)}


def _check_variations(section: str):
    """Every [low, high] of `section`'s scene variations in order, and obstacles' reach past
    their keep-out."""
    def check(doc) -> Iterator[Finding]:
        for variation, names in _RANGES.items():
            block = getattr(doc, variation, None)
            for name in names if block is not None else ():
                lo, hi = getattr(block, name)
                if lo > hi:
                    yield (section, variation, name), f"must be [low, high] with low <= high (got [{_num(lo)}, {_num(hi)}])"
        o = doc.obstacles
        if o is not None and o.reach_mm <= o.keep_out_mm:
            yield (section, "obstacles", "reach_mm"), (f"must be > keep_out_mm {_num(o.keep_out_mm)} "
                                                       f"(got {_num(o.reach_mm)})")
    return check


def _check_obstacles_clear_of_the_start(evaluation, plug) -> Iterator[Finding]:
    """A trial starts up to b_xy beside the socket: no box may stand where the plug starts."""
    o = evaluation.obstacles
    if o is None or plug.body_size_mm is None:
        return
    need = math.hypot(plug.body_size_mm[0], plug.body_size_mm[1]) / 2 + math.hypot(evaluation.b_xy_mm, evaluation.b_xy_mm)
    if o.keep_out_mm < need:
        yield ("evaluation", "obstacles", "keep_out_mm"), (
            f"must be >= {_num(round(need, 3))}, the plug body's half diagonal plus the start's reach b_xy "
            f"(got {_num(o.keep_out_mm)})")


def _check_grasp_yaws_centre(collection) -> Iterator[Finding]:
    if "grasp_yaws_centre" in collection.model_fields_set and collection.grasp_yaws_deg is None:  # changes nothing
        yield ("collection", "grasp_yaws_centre"), "needs collection.grasp_yaws_deg, the turned grasps it centres"


def _check_board_still_with_a_lock(evaluation, socket) -> Iterator[Finding]:
    if evaluation.board_motion is not None and socket.lock is not None:  # the lock's joint is anchored to the world
        yield ("evaluation", "board_motion"), "cannot move a board with a lock (socket.lock); remove one of them"


def _check_chamfer(socket) -> Iterator[Finding]:
    i = min(range(len(socket.holes)), key=lambda k: socket.holes[k].depth_mm)
    if socket.lock is None and socket.chamfer_mm >= socket.holes[i].depth_mm:
        yield ("socket", "chamfer_mm"), (
            f"must be < every hole depth; socket.holes[{i}] is {_num(socket.holes[i].depth_mm)} mm deep "
            f"(got {_num(socket.chamfer_mm)})"
        )


def _check_clearance(socket, plug) -> Iterator[Finding]:
    if plug.pins is not None:
        return  # explicit pins are checked against their holes instead
    for i, hole in enumerate(socket.holes):
        limit = _inradius_mm(hole.profile)
        if plug.clearance_mm >= limit:
            yield ("plug", "clearance_mm"), (
                f"leaves no pin for socket.holes[{i}] ({hole.profile.kind}): must be < {_num(round(limit, 6))} "
                f"(got {_num(plug.clearance_mm)})"
            )


def _check_lobes_and_posts(socket, plug) -> Iterator[Finding]:
    """Lobes must join their profile and leave a pin; posts must leave a pin wall around their
    bore and stand below the board's top face."""
    c = plug.clearance_mm
    for i, hole in enumerate(socket.holes):
        loc = ("socket", "holes", i)
        if not (hole.lobes or hole.posts):
            continue
        if socket.lock is not None:
            yield (*loc, "lobes" if hole.lobes else "posts"), "a lock's keyway takes no lobes or posts"
        if plug.pins is not None:
            yield ("plug", "pins"), f"socket.holes[{i}] has lobes or posts: its pin must be derived (leave plug.pins out)"
        for j, k in _lobes_on_posts(hole, c):  # a bored pin's lobes are solids of their own beside its walls
            yield (*loc, "lobes", j, "offset_mm"), (
                f"reaches posts[{k}]'s bore: the lobe's box grown by 2 x {_num(c)} mm clearance and the post's by "
                f"{_num(c)} mm must not overlap")
        main = np.array(_bbox_mm(hole.profile)) / 2
        for j, lobe in enumerate(hole.lobes):
            reach = _half_extents(deg(lobe.yaw_deg), *_bbox_mm(lobe.profile))
            if np.any(np.abs(lobe.offset_mm) - reach > main + FIT_TOLERANCE_MM):
                yield (*loc, "lobes", j, "offset_mm"), "must touch or overlap the hole's profile (the lobe stands apart from it)"
            if c >= _inradius_mm(lobe.profile):
                yield (*loc, "lobes", j, "profile"), f"leaves no pin with {_num(c)} mm clearance"
        for j, post in enumerate(hole.posts):
            reach = np.abs(post.offset_mm) + _half_extents(deg(post.yaw_deg), *_bbox_mm(post.profile))
            if np.any(reach + 2 * c >= main - FIT_TOLERANCE_MM):
                yield (*loc, "posts", j), (
                    f"leaves no pin wall around its bore: the post's box grown by 2 x {_num(c)} mm clearance must stay "
                    f"inside the profile's box ({_num(round(2 * main[0], 3))} x {_num(round(2 * main[1], 3))} mm)"
                )
            if post.height_mm > hole.depth_mm:
                yield (*loc, "posts", j, "height_mm"), f"must be <= the hole depth {_num(hole.depth_mm)} mm (got {_num(post.height_mm)})"


def _lobes_on_posts(hole, c: float) -> Iterator[tuple[int, int]]:
    """(lobe, post) pairs whose boxes, grown as the pin's pieces are, overlap: the lobe would
    fill the post's bore."""
    for j, lobe in enumerate(hole.lobes):
        reach = _half_extents(deg(lobe.yaw_deg), *_bbox_mm(lobe.profile)) + 2 * c
        for k, post in enumerate(hole.posts):
            room = _half_extents(deg(post.yaw_deg), *_bbox_mm(post.profile)) + c
            if np.all(np.abs(np.subtract(lobe.offset_mm, post.offset_mm)) < reach + room - FIT_TOLERANCE_MM):
                yield j, k


def _check_explicit_pins(socket, plug) -> Iterator[Finding]:
    if plug.pins is None:
        return
    if len(plug.pins) != len(socket.holes):
        yield ("plug", "pins"), f"needs one pin per hole: {len(socket.holes)} (got {len(plug.pins)})"
        return
    c = plug.clearance_mm
    for i, (pin, hole) in enumerate(zip(plug.pins, socket.holes)):
        loc = ("plug", "pins", i, "profile")
        p, h = pin.profile, hole.profile
        if p.kind != h.kind:
            yield (*loc, "kind"), f"must match socket.holes[{i}]'s kind {h.kind!r} (got {p.kind!r})"
            continue
        if p.kind in ("trapezoid", "polygon"):
            room = _inset_polygon(_vertices_mm(h), c)
            if len(room) < 3 or not _inside_convex(_vertices_mm(p), room):
                yield loc, f"does not fit socket.holes[{i}] with {_num(c)} mm clearance on every side"
            continue
        # A half disc centred on its bounding box moves up by half its size change, so its flat
        # side and arc both keep clearance c only when the diameter shrinks by 4c.
        shrink = 4 * c if p.kind == "half_circle" else 2 * c
        for key in ("width_mm", "height_mm", "diameter_mm"):
            if hasattr(p, key) and getattr(p, key) > getattr(h, key) - shrink + FIT_TOLERANCE_MM:
                yield (*loc, key), (
                    f"does not fit socket.holes[{i}] with {_num(c)} mm clearance: must be <= "
                    f"{_num(round(getattr(h, key) - shrink, 6))} (got {_num(getattr(p, key))})"
                )
        # Sharper pin corners than the hole's (inset) corners would cut into the hole wall.
        if p.kind == "rounded_rectangle" and p.corner_radius_mm < h.corner_radius_mm - c - FIT_TOLERANCE_MM:
            yield (*loc, "corner_radius_mm"), (
                f"must be >= socket.holes[{i}]'s corner radius - clearance = {_num(round(h.corner_radius_mm - c, 6))} "
                f"(got {_num(p.corner_radius_mm)})"
            )


def _inside_convex(points: np.ndarray, poly: np.ndarray) -> bool:
    edges = np.roll(poly, -1, axis=0) - poly
    for a, e in zip(poly, edges):
        if np.any(e[0] * (points[:, 1] - a[1]) - e[1] * (points[:, 0] - a[0]) < -FIT_TOLERANCE_MM):
            return False
    return True


def _check_pin_length(socket, plug) -> Iterator[Finding]:
    depth = _insertion_depth_mm(socket)
    if plug.pin_length_mm is not None and plug.pin_length_mm < depth:
        yield ("plug", "pin_length_mm"), f"must be >= the insertion depth {_num(depth)} mm (got {_num(plug.pin_length_mm)})"


def _check_body(socket, plug) -> Iterator[Finding]:
    if plug.body_size_mm is None:
        return
    reach = np.zeros(2)
    for centre, yaw, w, h in _pin_boxes_mm(socket, plug):
        reach = np.maximum(reach, np.abs(centre) + _half_extents(yaw, w, h))
    need = 2 * reach
    if np.any(np.array(plug.body_size_mm[:2]) < need - FIT_TOLERANCE_MM):
        yield ("plug", "body_size_mm"), (
            f"must cover the pins: x >= {_num(round(need[0], 3))}, y >= {_num(round(need[1], 3))} "
            f"(got {_num(plug.body_size_mm[0])}, {_num(plug.body_size_mm[1])})"
        )


def _check_grasp(socket, plug, grasp) -> Iterator[Finding]:
    """The fingers must close on the plug body, not on the pins or on air."""
    length, body = _pin_length_mm(socket, plug), _body_size_mm(socket, plug)
    if grasp.height_mm is not None and not length <= grasp.height_mm <= length + body[2]:
        yield ("grasp", "height_mm"), (
            f"must be on the plug body, between {_num(length)} and {_num(length + body[2])} (got {_num(grasp.height_mm)})"
        )
    if abs(grasp.offset_mm[0]) > body[0] / 2 or abs(grasp.offset_mm[1]) > body[1] / 2:
        yield ("grasp", "offset_mm"), (
            f"must be within the plug body, |x| <= {_num(body[0] / 2)} and |y| <= {_num(body[1] / 2)} "
            f"(got {_num(grasp.offset_mm[0])}, {_num(grasp.offset_mm[1])})"
        )


def _check_lock(board, socket) -> Iterator[Finding]:
    lock = socket.lock
    if lock is None:
        return
    if not lock.lower_deg <= 0 <= lock.upper_deg or lock.lower_deg == lock.upper_deg:
        yield ("socket", "lock", "lower_deg"), (
            f"limits must satisfy lower <= 0 <= upper, lower < upper: the key enters at 0 "
            f"(got [{_num(lock.lower_deg)}, {_num(lock.upper_deg)}])"
        )
    reach = np.abs(np.array(socket.position_mm)) + lock.radius_mm
    if np.any(reach > np.array(board.size_mm[:2]) / 2 - BOARD_MARGIN_MM + FIT_TOLERANCE_MM):
        yield ("socket", "lock", "radius_mm"), f"the lock cylinder is not inside the board with a {_num(BOARD_MARGIN_MM)} mm margin"
    if len(socket.holes) != 1:
        yield ("socket", "lock"), f"a lock needs exactly one hole, its keyway (got {len(socket.holes)})"
        return
    hole = socket.holes[0]
    w, h = _bbox_mm(hole.profile)
    yaw = deg(hole.yaw_deg)
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    corners = np.array(hole.offset_mm) + (np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) * [w / 2, h / 2]) @ rot.T
    keyway = float(np.max(np.linalg.norm(corners, axis=1)))
    if keyway >= lock.radius_mm:
        yield ("socket", "holes", 0), (
            f"must fit inside the lock cylinder (radius {_num(lock.radius_mm)} mm; hole reaches {_num(round(keyway, 3))} mm)"
        )


def _check_steps(socket, steps) -> Iterator[Finding]:
    if steps[0].kind != "insert":
        yield ("steps", 0, "kind"), "the first step must be an insert"
    angle = 0.0
    for i, step in enumerate(steps):
        if step.kind == "insert":
            if i > 0:
                yield ("steps", i, "kind"), "only the first step may be an insert"
            continue
        if socket.lock is None:
            yield ("steps", i), "a rotate step needs a socket.lock to turn"
            continue
        if step.axis != "z":
            yield ("steps", i, "axis"), f"must be 'z': the lock turns about the socket's z axis (got {step.axis!r})"
        angle += step.angle_deg
        if not socket.lock.lower_deg <= angle <= socket.lock.upper_deg:
            yield ("steps", i, "angle_deg"), (
                f"turns the lock to {_num(angle)} deg, outside its limits "
                f"[{_num(socket.lock.lower_deg)}, {_num(socket.lock.upper_deg)}]"
            )


def _check_tilt_limit_without_tilt_data(execution, collection) -> Iterator[Finding]:
    given = "tilt_limit_deg" in execution.model_fields_set
    if given and execution.tilt_limit_deg is not None and collection.tilt0_deg > 0:
        yield ("execution", "tilt_limit_deg"), ("must be null when collection.tilt0_deg is above 0 "
                                                f"(got {_num(collection.tilt0_deg)}): a network trained on tilted "
                                                "targets corrects the tilt itself")


_CHECKS: list[tuple[tuple[str, ...], Callable[..., Iterable[Finding]]]] = [
    (("socket", "plug"), _check_profiles),
    (("board", "socket"), _check_holes_in_board),
    (("socket",), _check_holes_apart),
    (("board", "socket"), _check_hole_depths),
    (("socket",), _check_insertion_depth),
    (("socket",), _check_chamfer),
    (("socket", "plug"), _check_clearance),
    (("socket", "plug"), _check_explicit_pins),
    (("socket", "plug"), _check_lobes_and_posts),
    (("socket", "plug"), _check_pin_length),
    (("socket", "plug"), _check_body),
    (("socket", "plug", "grasp"), _check_grasp),
    (("board", "socket"), _check_lock),
    (("socket", "steps"), _check_steps),
    (("collection",), _check_variations("collection")),
    (("collection",), _check_grasp_yaws_centre),
    (("evaluation",), _check_variations("evaluation")),
    (("evaluation", "plug"), _check_obstacles_clear_of_the_start),
    (("evaluation", "socket"), _check_board_still_with_a_lock),
    (("execution", "collection"), _check_tilt_limit_without_tilt_data),
]


def _cross_check(sections: dict[str, Any], stem: str) -> list[Finding]:
    findings: list[Finding] = []
    if "name" in sections and sections["name"] != stem:
        findings.append((("name",), f"must equal the file name {stem!r} (got {sections['name']!r})"))
    for needs, check in _CHECKS:
        if all(s in sections for s in needs):
            findings += check(*(sections[s] for s in needs))
    return findings


# --- conversion to SI ----------------------------------------------------------------------


def _tilt_limit(execution, collection) -> float | None:
    """execution.tilt_limit_deg in rad; left out, none where the network learns tilt itself."""
    if "tilt_limit_deg" not in execution.model_fields_set and collection.tilt0_deg > 0:
        return None
    return None if execution.tilt_limit_deg is None else deg(execution.tilt_limit_deg)


def _rgba(color) -> task.RGBA:
    return NAMED_COLORS[color] if isinstance(color, str) else tuple(color)


def _vec(values, scale: Callable[[float], float]) -> tuple[float, ...]:
    return tuple(scale(v) for v in values)


def _profile(p) -> task.Profile:
    w, h = _bbox_mm(p)
    if p.kind == "rounded_rectangle":
        return task.Profile(p.kind, mm(w), mm(h), corner_radius=mm(p.corner_radius_mm))
    if p.kind == "stadium":
        return task.Profile(p.kind, mm(w), mm(h), corner_radius=mm(min(w, h) / 2))
    if p.kind == "trapezoid":
        return task.Profile(p.kind, mm(p.width_mm), mm(h), top_width=mm(p.top_width_mm))
    if p.kind == "polygon":
        return task.Profile(p.kind, mm(w), mm(h), vertices=tuple((mm(x), mm(y)) for x, y in _vertices_mm(p)))
    return task.Profile(p.kind, mm(w), mm(h))


def _build(doc: TaskDocument, source: str) -> task.TaskSpec:
    s, pl, g = doc.socket, doc.plug, doc.grasp
    board = task.Board(
        position=_vec(doc.board.position_mm, mm),
        yaw=deg(doc.board.yaw_deg),
        size=_vec(doc.board.size_mm, mm),
        color=_rgba(doc.board.color),
        friction=doc.board.friction,
    )
    holes = tuple(task.Hole(_profile(h.profile), _vec(h.offset_mm, mm), deg(h.yaw_deg), mm(h.depth_mm),
                            tuple(task.Lobe(_profile(b.profile), _vec(b.offset_mm, mm), deg(b.yaw_deg)) for b in h.lobes),
                            tuple(task.Post(_profile(p.profile), _vec(p.offset_mm, mm), deg(p.yaw_deg), mm(p.height_mm))
                                  for p in h.posts), h.curve_segments)
                  for h in s.holes)
    lock = None
    if s.lock is not None:
        lk = s.lock
        lock = task.Lock(mm(lk.radius_mm), deg(lk.lower_deg), deg(lk.upper_deg), lk.friction_nm, lk.damping_nms, _rgba(lk.color))
    socket = task.Socket(
        position=_vec(s.position_mm, mm),
        yaw=deg(s.yaw_deg),
        holes=holes,
        insertion_depth=mm(_insertion_depth_mm(s)),
        color=_rgba(s.color),
        lock=lock,
        chamfer=mm(s.chamfer_mm),
    )
    length = mm(_pin_length_mm(s, pl))
    if pl.pins is None:
        pins = tuple(task.Pin(h.profile, h.offset, h.yaw, length, mm(pl.clearance_mm), h.lobes, h.posts, h.segments)
                     for h in holes)
    else:
        pins = tuple(task.Pin(_profile(p.profile), h.offset, h.yaw, length, inset=0.0, segments=h.segments)
                     for p, h in zip(pl.pins, holes))
    body = _body_size_mm(s, pl)
    plug = task.Plug(pins, mm(pl.clearance_mm), _vec(body, mm), _rgba(pl.color), pl.mass_kg, pl.friction)
    grasp = task.Grasp(
        height=mm(_grasp_height_mm(s, pl, g)),
        offset=_vec(g.offset_mm, mm),
        angle=_vec(g.angle_deg, deg),
        noise_position=_vec(g.noise.position_mm, mm),
        noise_angle=_vec(g.noise.angle_deg, deg),
        slip=g.slip.enabled,
        slip_force=g.slip.max_force_n,
        finger_gap=mm(body[1]),  # the fingers close on the body along the plug's y axis
    )
    if doc.final_pose is None:
        pose = frames.final_tcp_in_world(board, socket, grasp)
        final = task.FinalPose(tuple(float(x) for x in pose.position), tuple(float(x) for x in pose.quaternion))
    else:
        rot = rotation_from_rpy(*_vec(doc.final_pose.rpy_deg, deg))
        final = task.FinalPose(_vec(doc.final_pose.position_mm, mm), tuple(float(x) for x in quaternion_from_rotation(rot)))
    steps = tuple(
        task.Step("insert") if st.kind == "insert" else task.Step("rotate", st.axis, deg(st.angle_deg), deg(st.tolerance_deg))
        for st in doc.steps
    )
    c, e, v = doc.collection, doc.execution, doc.evaluation
    return task.TaskSpec(
        name=doc.name,
        description=doc.description.strip(),
        randomization=doc.randomization.strip(),
        success=doc.success.strip(),
        tags=tuple(doc.tags),
        board=board,
        socket=socket,
        plug=plug,
        grasp=grasp,
        final_pose=final,
        steps=steps,
        collection=task.Collection(mm(c.r0_mm), deg(c.theta0_deg), mm(c.z_max_mm), c.iterations, c.t_max_s, c.points_per_move, c.unlabeled,
                                   deg(c.tilt0_deg), c.regrasp, _lighting(c.lighting), _obstacles(c.obstacles),
                                   None if c.grasp_yaws_deg is None else tuple(deg(a) for a in c.grasp_yaws_deg),
                                   c.grasp_yaws_centre),
        execution=task.Execution(e.policy, mm(e.transition_radius_mm), e.lowering_rate, mm(e.z_final_mm), e.step_period_s,
                                 deg(e.turn_rate_deg_s), e.similarity, e.similarity_threshold, deg(e.turn_overshoot_deg),
                                 None if e.engaged_depth_mm is None else mm(e.engaged_depth_mm),
                                 None if e.contact_step_mm is None else mm(e.contact_step_mm), e.contact_force_n,
                                 e.unload_every, _tilt_limit(e, c), e.engaged_from,
                                 None if e.face_search_mm is None else mm(e.face_search_mm), _runaway_stop(e.runaway_stop)),
        evaluation=task.Evaluation(v.trials, mm(v.b_xy_mm), deg(v.b_theta_deg), mm(v.b_z_mm), mm(v.success_tolerance_mm), v.timeout_s,
                                   v.grasp, _lighting(v.lighting), _obstacles(v.obstacles),
                                   None if v.grasp_yaw_deg is None else deg(v.grasp_yaw_deg), _board_motion(v.board_motion)),
        source=source,
    )
