"""The board with the socket's holes cut out, as disjoint convex collision parts.

Board frame (metres, radians): origin at the centre of the board's top face; the board spans
x in [-sx/2, sx/2], y in [-sy/2, sy/2], z in [-thickness, 0].

Decomposition: each hole gets an axis-aligned window (its outline's bounding box plus
`WINDOW_MARGIN`, clipped to the board, and split half-way between neighbouring holes so that
windows never overlap). The board outside the windows is a few full-thickness Boxes. Inside a
window, the window minus the hole outline (its convex pieces, for a lobed hole) is cut into convex pieces
(`subtract_convex`) from the top face down to the hole floor, and one Box filling the whole
window lies under the floor (absent for a through hole): a Box floor keeps the pin-on-floor
contact box-exact. Posts stand on that floor.

With `Socket.chamfer` c > 0, each window is cut by the hole pieces grown by c instead, and
`geometry.chamfer` fills the board between the grown pieces and the true ones, floor to
bevel; posts get bevelled tops.

With `Socket.lock` set, the board's hole is a circle of radius lock radius + `lock_clearance`
around the lock axis, `lock.lock_depth` deep; the keyway itself belongs to `lock.lock_parts`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insertionctl.geometry.chamfer import bevelled_post, chamfer_parts, grown
from insertionctl.geometry.compound import hole_pieces, post_outlines
from insertionctl.geometry.lock import lock_depth
from insertionctl.geometry.outline import DEFAULT_SEGMENTS, hole_outline, subtract_convex, transform
from insertionctl.geometry.primitives import Part, extrude
from insertionctl.geometry.walls import solid_parts
from insertionctl.spec.task import Board, Profile, Socket

WINDOW_MARGIN = 0.003  # m of board around each hole's bounding box that its window takes
_MIN_SIZE = 1e-12  # m; strips thinner than this are not parts

Rect = tuple[float, float, float, float]  # x_min, y_min, x_max, y_max (m)


@dataclass(frozen=True)
class BoardHole:
    """One hole as the board sees it, in the board frame (m)."""

    pieces: list[np.ndarray]  # convex outlines whose union is the hole (they may overlap)
    depth: float
    posts: list[tuple[np.ndarray, float]]  # (outline, height above the floor) of each post

    @property
    def outline(self) -> np.ndarray:
        """All the pieces' vertices: what the hole's bounding box is made from."""
        return np.vstack(self.pieces)


def board_holes(board: Board, socket: Socket, lock_clearance: float = 0.0002,
                segments: int | None = None) -> list[BoardHole]:
    """Every hole in the board, its outlines circumscribing the true shape; curves with
    `segments` edges a circle (default: each hole's own)."""
    if socket.lock is not None:
        d = 2.0 * (socket.lock.radius + lock_clearance)
        outline = hole_outline(Profile("circle", d, d), segments or DEFAULT_SEGMENTS) + np.asarray(socket.position)
        return [BoardHole([outline], lock_depth(board, socket), [])]
    holes = []
    for hole in socket.holes:
        centre = transform([hole.offset], socket.position, socket.yaw)[0]
        yaw = socket.yaw + hole.yaw
        holes.append(BoardHole([transform(p, centre, yaw) for p in hole_pieces(hole, segments)], hole.depth,
                               [(transform(p, centre, yaw), post.height)
                                for p, post in zip(post_outlines(hole, segments), hole.posts)]))
    return holes


def _overlap(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def hole_windows(board: Board, outlines: list[np.ndarray], margin: float = WINDOW_MARGIN) -> list[Rect]:
    """Disjoint axis-aligned windows (board frame, m), one per hole outline."""
    sx, sy = board.size[0] / 2.0, board.size[1] / 2.0
    boxes = [(*o.min(axis=0), *o.max(axis=0)) for o in outlines]
    windows = [[max(b[0] - margin, -sx), max(b[1] - margin, -sy), min(b[2] + margin, sx), min(b[3] + margin, sy)]
               for b in boxes]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            if not _overlap(windows[i], windows[j]):
                continue
            bi, bj = boxes[i], boxes[j]
            # Split along the axis where the two holes are furthest apart, at the middle of the gap.
            gaps = [(bj[k] - bi[k + 2], k, i, j) for k in (0, 1)] + [(bi[k] - bj[k + 2], k, j, i) for k in (0, 1)]
            gap, axis, lo, hi = max(gaps)
            if gap <= 0.0:
                raise ValueError("hole bounding boxes overlap; the windowed decomposition cannot separate them")
            mid = (boxes[lo][axis + 2] + boxes[hi][axis]) / 2.0
            windows[lo][axis + 2] = min(windows[lo][axis + 2], mid)
            windows[hi][axis] = max(windows[hi][axis], mid)
    return [tuple(map(float, w)) for w in windows]


def rect_minus_rects(outer: Rect, holes: list[Rect]) -> list[Rect]:
    """Disjoint rectangles covering `outer` minus disjoint rectangles `holes` inside it.

    Vertical slabs between consecutive hole x-edges; in each, the free y-intervals; a free
    interval that continues unchanged from the previous slab extends that rectangle instead of
    starting a new one.
    """
    xs = sorted({outer[0], outer[2], *(h[0] for h in holes), *(h[2] for h in holes)})
    done: list[Rect] = []
    running: dict[tuple[float, float], float] = {}  # free (y_min, y_max) -> x where it started
    for xa, xb in zip(xs[:-1], xs[1:]):
        covered = sorted((h[1], h[3]) for h in holes if h[0] <= xa and h[2] >= xb)
        free, y = [], outer[1]
        for y0, y1 in covered + [(outer[3], outer[3])]:
            if y0 - y > _MIN_SIZE:
                free.append((y, y0))
            y = y1
        for key in [k for k in running if k not in free]:
            done.append((running.pop(key), key[0], xa, key[1]))
        for key in free:
            running.setdefault(key, xa)
    done += [(x0, y0, outer[2], y1) for (y0, y1), x0 in running.items()]
    return [r for r in done if r[2] - r[0] > _MIN_SIZE]


def _rect_polygon(r: Rect) -> np.ndarray:
    return np.array([[r[0], r[1]], [r[2], r[1]], [r[2], r[3]], [r[0], r[3]]])


def socket_parts(board: Board, socket: Socket, lock_clearance: float = 0.0002,
                 segments: int | None = None) -> list[Part]:
    """Collision parts of the board with its holes, in the board frame (m).

    `lock_clearance` (m): radial gap between a lock cylinder and the board's hole for it.
    `segments`: edges of a full circle in the hole outlines (default: each hole's own).
    """
    sx, sy, t = board.size
    holes = board_holes(board, socket, lock_clearance, segments)
    windows = hole_windows(board, [hole.outline for hole in holes])
    outer = (-sx / 2.0, -sy / 2.0, sx / 2.0, sy / 2.0)
    parts: list[Part] = [extrude(_rect_polygon(r), -t, 0.0) for r in rect_minus_rects(outer, windows)]
    # the keyway of a lock is the lock cylinder's, which has no bevel
    c = socket.chamfer if socket.lock is None else 0.0
    for k, (hole, window) in enumerate(zip(holes, windows)):
        floor = -min(hole.depth, t)
        if c > 0.0:
            cut = [grown(p, c) for p in hole.pieces]
            others = [p for other in holes[:k] + holes[k + 1:] for p in other.pieces]
            parts += chamfer_parts(hole.pieces, others, c, floor)
        else:
            cut = hole.pieces
        parts += [extrude(piece, floor, 0.0) for piece in subtract_convex([_rect_polygon(window)], cut)]
        if hole.depth < t:
            parts.append(extrude(_rect_polygon(window), -t, floor))
        for outline, height in hole.posts:
            if c > 0.0:  # a mesh of its own, on a static base, whatever its size
                parts.append(bevelled_post(outline, floor, floor + height, c))
            else:  # a tongue thinner than the margin is a wall
                parts += solid_parts(outline, floor, floor + height)
    return parts
