"""Hull geometry of the judging (SPEC §7): footprints as oriented rectangles, their overlap
and distances to each other and to round islands.

A footprint is an array ``(..., 5)`` of x, y, heading, length, beam, centred on the position
and aligned with the heading (the USV's yaw, a vessel's ``heading`` column); a zero length and
beam is a point. :func:`footprint`, :func:`rect_corners`, :func:`rects_overlap`,
:func:`segment_distance`, :func:`rect_edge_distance`, :func:`rect_rect_distance` and
:func:`rect_circle_distance` broadcast over leading axes (vessels, islands): the readable
definition, which the tests check on hand-built cases. The per-step judging of
:class:`usv_sim.encounter.EncounterLog` runs the scalar forms (``_rect_rect_distance_1``,
``_rect_circle_distance_1``) compiled in :mod:`usv_sim._judge`, with the same operations.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['footprint', 'rect_corners', 'rects_overlap', 'segment_distance',
           'rect_edge_distance', 'rect_rect_distance', 'rect_circle_distance']

_TINY = 1e-300
_CORNER_SIGNS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


def footprint(x, y, heading, length, beam) -> np.ndarray:
    """Stack pose and hull into footprints ``(..., 5)`` (arguments broadcast)."""
    return np.stack(np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in
                                          (x, y, heading, length, beam))), axis=-1)


def rect_corners(rect) -> np.ndarray:
    """Corners ``(..., 4, 2)`` [m] of footprints ``(..., 5)``, counter-clockwise from the
    front-left one (front-left, rear-left, rear-right, front-right)."""
    r = np.asarray(rect, dtype=float)
    c, s = np.cos(r[..., 2:3]), np.sin(r[..., 2:3])
    a = _CORNER_SIGNS[:, 0] * (0.5 * r[..., 3:4])  # along the heading
    b = _CORNER_SIGNS[:, 1] * (0.5 * r[..., 4:5])  # across, to the left
    return np.stack([r[..., 0:1] + a * c - b * s, r[..., 1:2] + a * s + b * c], axis=-1)


def _frames(a, b):
    """Centre of b in a's frame (ta), of a in b's frame (tb), |cos|, |sin| of the relative
    heading, and the half sizes."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    ca, sa = np.cos(a[..., 2]), np.sin(a[..., 2])
    cb, sb = np.cos(b[..., 2]), np.sin(b[..., 2])
    ta = (dx * ca + dy * sa, dy * ca - dx * sa)
    tb = (-(dx * cb + dy * sb), dx * sb - dy * cb)
    cphi, sphi = ca * cb + sa * sb, ca * sb - sa * cb  # cos, sin of (heading b - heading a)
    return (ta, tb, cphi, sphi, 0.5 * a[..., 3], 0.5 * a[..., 4], 0.5 * b[..., 3],
            0.5 * b[..., 4])


def _apart(ta, tb, c, s, la, ba, lb, bb):
    c, s = np.abs(c), np.abs(s)
    return ((np.abs(ta[0]) > la + lb * c + bb * s) | (np.abs(ta[1]) > ba + lb * s + bb * c)
            | (np.abs(tb[0]) > lb + la * c + ba * s) | (np.abs(tb[1]) > bb + la * s + ba * c))


def rects_overlap(a, b) -> np.ndarray:
    """Whether footprints a and b ``(..., 5)`` overlap (touching counts), by the separating
    axis theorem: they are apart iff their projections on one of the four axes (along and
    across each heading; taken from the heading, so a degenerate footprint, a segment or a
    point, still has them) are disjoint."""
    return ~_apart(*_frames(a, b))


def _point_segment_distance(p, a, b) -> np.ndarray:
    """Distance from points p to segments a-b (all ``(..., 2)``); a-b may be a point."""
    ab, ap = b - a, p - a
    t = np.clip(np.sum(ap * ab, -1) / np.maximum(np.sum(ab * ab, -1), _TINY), 0.0, 1.0)
    q = ap - t[..., None] * ab
    return np.hypot(q[..., 0], q[..., 1])


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segment_distance(p1, p2, q1, q2) -> np.ndarray:
    """Distance [m] between segments p1-p2 and q1-q2 (points ``(..., 2)``; broadcasts): 0
    where they cross, else the least distance of an endpoint to the other segment."""
    p1, p2, q1, q2 = (np.asarray(v, dtype=float) for v in (p1, p2, q1, q2))
    d = np.minimum(np.minimum(_point_segment_distance(p1, q1, q2),
                              _point_segment_distance(p2, q1, q2)),
                   np.minimum(_point_segment_distance(q1, p1, p2),
                              _point_segment_distance(q2, p1, p2)))
    r, s = p2 - p1, q2 - q1
    crossing = ((_cross(r, q1 - p1) * _cross(r, q2 - p1) < 0)
                & (_cross(s, p1 - q1) * _cross(s, p2 - q1) < 0))
    return np.where(crossing, 0.0, d)


def rect_edge_distance(a, b) -> np.ndarray:
    """Least segment-segment distance over the 4 x 4 edge pairs of footprints a and b (the
    definition :func:`rect_rect_distance` computes faster; 0 if edges cross, but not for a
    footprint wholly inside the other)."""
    ca, cb = rect_corners(a), rect_corners(b)
    ca, cb = np.broadcast_arrays(ca, cb)
    ea, eb = np.roll(ca, -1, axis=-2), np.roll(cb, -1, axis=-2)  # edge k: corner k to k+1
    d = segment_distance(ca[..., :, None, :], ea[..., :, None, :], cb[..., None, :, :],
                         eb[..., None, :, :])
    return d.min(axis=(-2, -1))


def _corners_to_rect(t, c, s, la, ba, lb, bb):
    """Least distance of a's corners to rectangle b, with a's centre t in b's frame and
    (c, s) the cos, sin of heading a - heading b."""
    ua, va = (la * c)[..., None], (la * s)[..., None]  # a's half-length axis in b's frame
    wa, za = (-ba * s)[..., None], (ba * c)[..., None]  # a's half-beam axis in b's frame
    px = t[0][..., None] + _CORNER_SIGNS[:, 0] * ua + _CORNER_SIGNS[:, 1] * wa
    py = t[1][..., None] + _CORNER_SIGNS[:, 0] * va + _CORNER_SIGNS[:, 1] * za
    ex = np.maximum(np.abs(px) - lb[..., None], 0.0)
    ey = np.maximum(np.abs(py) - bb[..., None], 0.0)
    return np.hypot(ex, ey).min(-1)


def rect_rect_distance(a, b) -> np.ndarray:
    """Distance [m] between footprints a and b ``(..., 5)``: 0 where they overlap, else the
    least segment-segment distance over their edges (:func:`rect_edge_distance`). Edges of
    disjoint convex polygons do not cross and their closest pair includes a corner, so that
    is the least distance of a corner of either to the other rectangle, computed here in
    the rectangles' frames."""
    f = _frames(a, b)
    ta, tb, c, s, la, ba, lb, bb = f
    # corners of a in b's frame (relative heading -phi), corners of b in a's frame (+phi)
    d = np.minimum(_corners_to_rect(tb, c, -s, la, ba, lb, bb),
                   _corners_to_rect(ta, c, s, lb, bb, la, ba))
    return np.where(_apart(*f), d, 0.0)


def rect_circle_distance(rect, circles) -> np.ndarray:
    """Clearance [m] from footprints ``(..., 5)`` to circles ``(..., 3)`` (x, y, radius):
    distance from each circle's centre to the rectangle minus the radius, clipped at 0
    (0 = touching or overlapping)."""
    r, k = np.asarray(rect, dtype=float), np.asarray(circles, dtype=float)
    dx, dy = k[..., 0] - r[..., 0], k[..., 1] - r[..., 1]
    c, s = np.cos(r[..., 2]), np.sin(r[..., 2])
    ex = np.maximum(np.abs(dx * c + dy * s) - 0.5 * r[..., 3], 0.0)
    ey = np.maximum(np.abs(dy * c - dx * s) - 0.5 * r[..., 4], 0.0)
    return np.maximum(np.hypot(ex, ey) - k[..., 2], 0.0)



def _rect_rect_distance_1(ax, ay, ah, al, ab, bx, by, bh, bl, bb) -> float:
    """:func:`rect_rect_distance` of one pair, in plain floats (a few us, against tens for
    numpy's per-call overhead on a handful of vessels); footprints as x, y, heading, length,
    beam."""
    dx, dy = bx - ax, by - ay
    ca, sa, cb, sb = math.cos(ah), math.sin(ah), math.cos(bh), math.sin(bh)
    la, ba, lb, bb = 0.5 * al, 0.5 * ab, 0.5 * bl, 0.5 * bb
    tax, tay = dx * ca + dy * sa, dy * ca - dx * sa  # b's centre in a's frame
    tbx, tby = -(dx * cb + dy * sb), dx * sb - dy * cb  # a's centre in b's frame
    c, s = ca * cb + sa * sb, ca * sb - sa * cb  # cos, sin of heading b - heading a
    ac, as_ = abs(c), abs(s)
    if (abs(tax) <= la + lb * ac + bb * as_ and abs(tay) <= ba + lb * as_ + bb * ac
            and abs(tbx) <= lb + la * ac + ba * as_ and abs(tby) <= bb + la * as_ + ba * ac):
        return 0.0  # no separating axis
    best = math.inf
    for tx, ty, cc, ss, l1, b1, l2, b2 in ((tbx, tby, c, -s, la, ba, lb, bb),
                                           (tax, tay, c, s, lb, bb, la, ba)):
        ux, uy, wx, wy = l1 * cc, l1 * ss, -b1 * ss, b1 * cc  # half axes in the other frame
        for px, py in ((tx + ux + wx, ty + uy + wy), (tx - ux + wx, ty - uy + wy),
                       (tx - ux - wx, ty - uy - wy), (tx + ux - wx, ty + uy - wy)):
            ex, ey = abs(px) - l2, abs(py) - b2
            d = math.hypot(ex if ex > 0.0 else 0.0, ey if ey > 0.0 else 0.0)
            if d < best:
                best = d
    return best


def _rect_circle_distance_1(x, y, c, s, half_length, half_beam, cx, cy, radius) -> float:
    """:func:`rect_circle_distance` of one footprint (c, s = cos, sin of its heading) and
    one circle, in plain floats."""
    dx, dy = cx - x, cy - y
    ex, ey = abs(dx * c + dy * s) - half_length, abs(dy * c - dx * s) - half_beam
    d = math.hypot(ex if ex > 0.0 else 0.0, ey if ey > 0.0 else 0.0) - radius
    return d if d > 0.0 else 0.0
