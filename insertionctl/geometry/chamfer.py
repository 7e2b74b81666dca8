"""Entry chamfers: each hole's top edge bevelled at 45 degrees, `c` wide and `c` deep, and
the top edge of each post standing in a hole.

A convex hole piece grown outwards by c (every edge moved out along its normal, corners
mitred) bounds the bevel at the top face; the piece itself bounds it at depth c. Between the
two, every edge gets one `Wedge`: the wall under that edge, floor to bevel, and its share of
the bevel, as one convex part. Neighbouring wedges meet on the corner bisectors, so the bevel
has no gaps, and the wall has no seam or ledge where the bevel ends, on which friction could
hold a pin (docs/decisions/0005-entry-chamfers.md).
Where an edge's bevel would reach into another hole piece (a lobe joined to its profile, a
neighbouring hole), the edge keeps a square top instead: a prism over the bevel's footprint
minus those pieces.
"""

from __future__ import annotations

import numpy as np

from insertionctl.geometry.outline import halfplanes, inradius, intersect_convex, polygon_area, subtract_convex
from insertionctl.geometry.primitives import BevelledPrism, Part, Wedge, extrude

_AREA = 1e-12  # m^2; overlaps smaller than this are shared edges, not overlaps


def grown(poly, c: float) -> np.ndarray:
    """Convex CCW `poly` with every edge moved outwards by `c` (m), vertex for vertex."""
    p = np.asarray(poly, dtype=float)
    n, _ = halfplanes(p)
    before = np.roll(n, 1, axis=0)  # normal of the edge ending at each vertex
    return p + c * (before + n) / (1.0 + np.einsum("ij,ij->i", before, n))[:, None]


# How far past the bevel a wedge may reach over the board's top (m), where no other hole is
# in the way: a wedge only as wide as the bevel is a tall sliver, on which Bullet's contact
# query against a pin on a link found overlaps that were not there (decision 0005).
REACH = 0.0003
_STEPS = 12  # bisection steps on a wedge's reach


def _hits(foot, rivals) -> list[np.ndarray]:
    return [q for q in rivals if len(x := intersect_convex(foot, q)) >= 3 and polygon_area(x) > _AREA]


def chamfer_parts(pieces: list[np.ndarray], others: list[np.ndarray], c: float, floor: float,
                  z_top: float = 0.0) -> list[Part]:
    """The board within c of the convex `pieces` of one hole, from `floor` up to `z_top` (m),
    bevelled. `others`: every other hole piece near them (the hole's own pieces are checked too)."""
    parts: list[Part] = []
    for k, piece in enumerate(pieces):
        piece = np.asarray(piece, dtype=float)
        mitre = grown(piece, 1.0) - piece  # a vertex's path as its edges move out by 1 m
        rivals = [np.asarray(q, dtype=float) for q in pieces[:k] + pieces[k + 1:] + list(others)]
        for i in range(len(piece)):
            j = (i + 1) % len(piece)
            inner = (tuple(piece[i]), tuple(piece[j]))

            def wedge(width: float) -> Wedge:
                outer = (tuple(piece[i] + width * mitre[i]), tuple(piece[j] + width * mitre[j]))
                return Wedge(inner, outer, floor, ((0.0, z_top - c), (c / width, z_top), (1.0, z_top)))

            foot = wedge(c).footprint()
            hit = _hits(foot, rivals)
            if hit:
                parts += [extrude(f, floor, z_top) for f in subtract_convex([foot], hit)]
                continue
            lo, hi = c, c + REACH
            if not _hits(wedge(hi).footprint(), rivals):
                lo = hi
            else:
                for _ in range(_STEPS):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if not _hits(wedge(mid).footprint(), rivals) else (lo, mid)
            parts.append(wedge(lo))
    return parts


def bevelled_post(outline, z_low: float, z_high: float, c: float) -> Part:
    """A post from `z_low` to `z_high` (m) with its top edge bevelled by c, or by less where
    the post is too slender for c: at most 0.4 of its inradius, and never so much that an
    edge of the top turns over."""
    outline = np.asarray(outline, dtype=float)
    b = min(c, 0.4 * inradius(outline), 0.5 * (z_high - z_low))
    edges = np.roll(outline, -1, axis=0) - outline
    while b > 1e-6:
        top = grown(outline, -b)
        if np.all(np.einsum("ij,ij->i", np.roll(top, -1, axis=0) - top, edges) > 0.0):
            return BevelledPrism(tuple(map(tuple, outline)), tuple(map(tuple, top)), z_low, z_high - b, z_high)
        b *= 0.5
    return extrude(outline, z_low, z_high)
