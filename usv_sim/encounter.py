"""Encounter accounting of a simulated run: zones, contacts, Sum P_i C_i, smoothness, stops,
and the hull-based judging of SPEC §7 (collisions, groundings, margin intrusions, red-zone
time, closest points of approach, ``safe``).

The ship-domain geometry is the one of :mod:`usv_interfaces_py.domain`, shared with the
planner: :func:`domain_axes` and :func:`zone_of` call its ``domain_axes``, ``pack_vessels``
and ``zone_at`` (eq. 12-15: an ellipse along the vessel's heading reaching SD_fore ahead and
SD_stern astern, side extent clamp(V t, r_min, Dislimit), each plus half the vessel's length
or beam and the USV's safety distance; blue and green zones are the domain scaled by
``blue_scale`` and ``green_scale``), so the simulator scores a run exactly as the planner
predicts it.

Hulls are judged as footprints: oriented rectangles length x beam centred on the position and
aligned with the heading (the USV's yaw, a vessel's ``heading`` column). The pure functions
:func:`footprint`, :func:`rect_corners`, :func:`rects_overlap`, :func:`segment_distance`,
:func:`rect_edge_distance`, :func:`rect_rect_distance` and :func:`rect_circle_distance` take
footprints as arrays ``(..., 5)`` of x, y, heading, length, beam and broadcast over leading
axes (vessels, islands); a zero length and beam is a point.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from usv_interfaces_py import domain as _domain
from usv_interfaces_py.domain import pack_vessels, zone_at

from . import _judge as _j

__all__ = ['WHITE', 'GREEN', 'BLUE', 'RED', 'domain_axes', 'zone_of', 'footprint',
           'rect_corners', 'rects_overlap', 'segment_distance', 'rect_edge_distance',
           'rect_rect_distance', 'rect_circle_distance', 'EncounterLog']

WHITE, GREEN, BLUE, RED = 0, 1, 2, 3
_ZONE_TAGS = np.array([float(RED), float(BLUE), float(GREEN)])
STOP_SPEED = 0.1  # [m/s] below this the USV counts as stopped
MAX_EVENTS = 200  # events kept for a figure; the counts go on past it
_TINY = 1e-300


def domain_axes(speed: float, length: float, beam: float, domain) -> tuple[float, float, float]:
    """(fore, stern, side) extents [m] of a vessel's domain (eq. 12-14, SPEC §5), measured
    from its centre: speed [m/s], length, beam [m], ``domain`` a ShipDomain."""
    return _domain.domain_axes(speed, length, beam, domain)


def zone_of(dx: float, dy: float, heading: float, speed: float, length: float, beam: float,
            domain) -> int:
    """Zone of the point (dx, dy) [m] relative to a vessel with heading [rad, ENU], speed
    [m/s], length, beam [m]: 0 white, 1 green, 2 blue, 3 red (eq. 12-15, §4.4)."""
    packed = pack_vessels([(0.0, 0.0, heading, speed, length, beam)], domain)
    return _zone(dx, dy, packed, domain)


def _zone(dx, dy, packed_one, domain) -> int:
    # zone_at sums "probabilities" over vessels; with one vessel and tags 3/2/1 it returns
    # the zone code itself.
    _, tag = zone_at(float(dx), float(dy), 0.0, packed_one, _ZONE_TAGS,
                     domain.blue_scale ** 2, domain.green_scale ** 2)
    return int(round(tag))


# --- hull footprints ---------------------------------------------------------------------
# A footprint is an array (..., 5): x, y [m], heading [rad, ENU], length, beam [m]; an
# oriented rectangle centred on (x, y) with its length along the heading. All functions
# broadcast over the leading axes (vessels, islands).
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

def _state_property(index: int, kind, doc: str):
    def get(self):
        return kind(self._S[index])

    def set_(self, value):
        self._S[index] = float(value)

    return property(get, set_, doc=doc)


class EncounterLog:
    """Per-step accounting of one run.

    ``update(dt, t, x, y, yaw, speed, vessels, energy_J)`` after each step of dt [s] with the
    USV's ENU pose [m, rad], its speed over ground [m/s], the vessels' true states (rows of
    id, x, y, vx, vy, heading, speed, length, beam; see :mod:`usv_sim.traffic`) and the
    electrical energy used so far [J]. Accounting stops once the goal is reached.

    ``usv_length``, ``usv_beam`` [m] are the USV's full-scale hull (0 = a point). The hull
    judging (SPEC §7): a collision is the USV's footprint overlapping a vessel's, a grounding
    its footprint touching an island, a margin intrusion its hull clearance to an island below
    the scenario's safety distance; each counts once per entry (a false-to-true transition,
    per vessel or island) and its time is the time with at least one such contact. Exact hull
    tests are skipped only where they cannot change a figure: an island farther than the
    USV's half-diagonal + radius + safety distance; a vessel whose hull distance is bounded
    below (centre distance minus both half-diagonals, or the last exact distance minus the
    relative motion since) above 0 and above its closest hull distance so far
    (:attr:`exact_hull_tests` counts the exact tests made).

    A step is one compiled call (:func:`usv_sim._judge.judge_step`, a few microseconds for a
    handful of vessels); its arithmetic is the former pure-Python update's, operation for
    operation, so the figures are bit-identical to it. The state lives in float64 arrays;
    the figures (``zone``, ``cpa``, ``min_distance_m``, the counts and times) are properties
    reading them.
    """

    def __init__(self, *, domain, static_obstacles: np.ndarray, goal: Sequence[float],
                 vessel_ids: Sequence[int], goal_tolerance_m: float, start_xy=None,
                 start_yaw: float | None = None, usv_length: float = 0.0,
                 usv_beam: float = 0.0):
        self.domain = domain
        self.static = np.ascontiguousarray(np.asarray(static_obstacles, dtype=float)
                                           .reshape(-1, 3))
        self.usv_length = float(usv_length)
        self.usv_beam = float(usv_beam)
        if not (self.usv_length >= 0 and self.usv_beam >= 0):
            raise ValueError(f'usv_length, usv_beam = {usv_length!r}, {usv_beam!r}: '
                             'must be >= 0 [m]')
        self._usv_half_diag = 0.5 * math.hypot(self.usv_length, self.usv_beam)
        self.p_zone = {WHITE: 0.0, GREEN: domain.p_green, BLUE: domain.p_blue,
                       RED: domain.p_red}
        self.ids = [int(i) for i in vessel_ids]
        self._ids = np.array(self.ids, dtype=np.float64)
        P = np.zeros(_j.N_P)
        P[_j.P_T_SAMPLE] = domain.t_sample
        P[_j.P_R_MIN] = domain.r_min
        P[_j.P_DISLIMIT] = domain.dislimit
        P[_j.P_USV_SD] = domain.usv_safety_distance
        P[_j.P_SIDE_RATIO] = getattr(domain, 'side_ratio', 1.0)
        P[_j.P_TIME_MARGIN] = getattr(domain, 'time_margin_s', 0.0)
        P[_j.P_BLUE2] = domain.blue_scale ** 2
        P[_j.P_GREEN2] = domain.green_scale ** 2
        P[_j.P_GREEN_SCALE] = domain.green_scale
        P[_j.P_PZ0:_j.P_PZ0 + 4] = [self.p_zone[z] for z in (WHITE, GREEN, BLUE, RED)]
        P[_j.P_USV_L] = self.usv_length
        P[_j.P_USV_B] = self.usv_beam
        P[_j.P_HALF_DIAG] = self._usv_half_diag
        P[_j.P_STOP_SPEED] = STOP_SPEED
        self._P = P
        self.goal = goal
        self.goal_tolerance_m = goal_tolerance_m
        n = len(self.ids)
        V = np.zeros((n, _j.N_V))
        V[:, [_j.V_MIN_D, _j.V_CENTRE_M, _j.V_HULL_M]] = math.inf
        V[:, [_j.V_CENTRE_T, _j.V_HULL_T]] = math.nan  # None: no sample yet
        self._V = V
        self._I = np.zeros((len(self.static), _j.N_I))
        self._vflags = np.zeros(n, dtype=np.int64)
        self._iflags = np.zeros(len(self.static), dtype=np.int64)
        S = np.zeros(_j.N_S)
        if start_xy is not None:
            S[_j.S_HAS_XY], S[_j.S_PX], S[_j.S_PY] = 1.0, float(start_xy[0]), float(start_xy[1])
        if start_yaw is not None:
            S[_j.S_HAS_YAW], S[_j.S_PYAW] = 1.0, float(start_yaw)
        self._S = S
        self.events: list[dict] = []

    time_s = _state_property(_j.S_TIME, float, 'Sim time of the last update [s].')
    energy_J = _state_property(_j.S_ENERGY, float, 'Electrical energy at the last update [J].')
    distance_m = _state_property(_j.S_DISTANCE, float, 'Distance sailed [m].')
    abs_dyaw_deg = _state_property(_j.S_ABS_DYAW, float, 'Sum of |heading change| [deg].')
    stop_time_s = _state_property(_j.S_STOP, float, 'Time below STOP_SPEED [s].')
    sum_PiCi = _state_property(_j.S_SUM_PICI, float, 'eq. 18: Sum P_i C_i [s].')
    red_zone_entries = _state_property(_j.S_RED_ENTRIES, int, 'Red-zone entries.')
    red_zone_time_s = _state_property(_j.S_RED_TIME, float, 'Time in a red zone [s].')
    collisions = _state_property(_j.S_COLLISIONS, int, 'Collisions (hull overlaps).')
    collision_time_s = _state_property(_j.S_COLLISION_TIME, float, 'Time colliding [s].')
    static_contacts = _state_property(_j.S_STATIC_CONTACTS, int, 'eq. 11 point contacts.')
    groundings = _state_property(_j.S_GROUNDINGS, int, 'Groundings.')
    grounding_time_s = _state_property(_j.S_GROUNDING_TIME, float, 'Time aground [s].')
    margin_intrusions = _state_property(_j.S_MARGINS, int, 'Margin intrusions.')
    margin_time_s = _state_property(_j.S_MARGIN_TIME, float, 'Time inside a margin [s].')
    reached_goal = _state_property(_j.S_REACHED, bool, 'The goal was reached.')
    exact_hull_tests = _state_property(_j.S_EXACT_TESTS, int,
                                       'Exact USV-vessel hull distances computed.')

    @property
    def goal(self) -> tuple[float, float]:
        return (float(self._P[_j.P_GOAL_X]), float(self._P[_j.P_GOAL_Y]))

    @goal.setter
    def goal(self, value) -> None:
        self._P[_j.P_GOAL_X], self._P[_j.P_GOAL_Y] = float(value[0]), float(value[1])

    @property
    def goal_tolerance_m(self) -> float:
        return float(self._P[_j.P_GOAL_TOL])

    @goal_tolerance_m.setter
    def goal_tolerance_m(self, value) -> None:
        self._P[_j.P_GOAL_TOL] = float(value)

    @property
    def travel_time_s(self) -> float | None:
        return float(self._S[_j.S_TRAVEL_TIME]) if self.reached_goal else None

    @property
    def zone(self) -> dict[int, int]:
        """Zone of the USV relative to each vessel at the last update (0 white .. 3 red)."""
        return {i: int(z) for i, z in zip(self.ids, self._V[:, _j.V_ZONE].tolist())}

    @property
    def zone_time_s(self) -> dict[int, np.ndarray]:
        """Time [s] in each zone (white, green, blue, red) per vessel (views of the state)."""
        return {i: self._V[k, _j.V_ZT0:_j.V_ZT3 + 1] for k, i in enumerate(self.ids)}

    @property
    def min_distance_m(self) -> dict[int, float]:
        """Closest centre-to-centre distance [m] per vessel."""
        return {i: d for i, d in zip(self.ids, self._V[:, _j.V_MIN_D].tolist())}

    @property
    def cpa(self) -> dict[int, dict]:
        """Per vessel: closest centre and hull distances [m] and their times [s] (None
        before the first update)."""
        out = {}
        for i, row in zip(self.ids, self._V.tolist()):
            ct, ht = row[_j.V_CENTRE_T], row[_j.V_HULL_T]
            out[i] = {'centre_m': row[_j.V_CENTRE_M],
                      'centre_t_s': None if math.isnan(ct) else ct,
                      'hull_m': row[_j.V_HULL_M], 'hull_t_s': None if math.isnan(ht) else ht}
        return out

    @property
    def delta_teta(self) -> float:
        """eq. 16 for a continuous trajectory: (1/45) sum |delta heading| [deg]."""
        return self.abs_dyaw_deg / 45.0

    @property
    def safe_except_goal(self) -> bool:
        """No collision, grounding, margin intrusion or red-zone entry (SPEC §7)."""
        return (self.collisions == 0 and self.groundings == 0 and self.margin_intrusions == 0
                and self.red_zone_entries == 0)

    @property
    def safe(self) -> bool:
        """:attr:`safe_except_goal` and the goal reached."""
        return bool(self.reached_goal and self.safe_except_goal)

    def _event(self, kind: str, t: float, x: float, y: float, ident: int) -> None:
        if len(self.events) < MAX_EVENTS:
            self.events.append({'kind': kind, 't_s': float(t), 'x': float(x), 'y': float(y),
                                'id': int(ident)})

    def update(self, dt: float, t: float, x: float, y: float, yaw: float, speed: float,
               vessels: np.ndarray, energy_J: float) -> None:
        if self._S[_j.S_REACHED]:
            return
        rows = vessels
        if not (type(rows) is np.ndarray and rows.dtype == np.float64 and rows.ndim == 2
                and rows.shape[1] == 9 and rows.flags.c_contiguous):
            rows = np.ascontiguousarray(np.asarray(vessels, dtype=float).reshape(-1, 9))
        if len(rows) > len(self._vflags):
            self._vflags = np.zeros(len(rows), dtype=np.int64)
        x, y, yaw, t = float(x), float(y), float(yaw), float(t)
        n = _j.judge_step(float(dt), t, x, y, yaw, float(speed), float(energy_J), rows,
                          self._ids, self._S, self._V, self.static, self._I, self._P,
                          self._vflags, self._iflags)
        if n == 0:
            return
        if n < 0:
            raise KeyError(int(rows[-1 - n, 0]))
        self._record_events(t, x, y, rows)

    def _record_events(self, t: float, x: float, y: float, rows: np.ndarray) -> None:
        """Event records of the flags of the last step, in the order the pure-Python update
        made them: per vessel (row order) red-zone entry then collision; then the islands'
        margin intrusions, then their groundings (island index order)."""
        for r, f in enumerate(self._vflags[:len(rows)].tolist()):
            if f & _j.EV_RED:
                self._event('red_zone', t, x, y, int(rows[r, 0]))
            if f & _j.EV_COLLISION:
                self._event('collision', t, x, y, int(rows[r, 0]))
        flags = self._iflags.tolist()
        for j, f in enumerate(flags):
            if f & _j.EV_MARGIN:
                self._event('margin', t, x, y, j)
        for j, f in enumerate(flags):
            if f & _j.EV_GROUNDING:
                self._event('grounding', t, x, y, j)

    def summary(self) -> dict:
        """The run's figures (see the keys); distances [m], times [s], energy [J]. ``cpa``
        per vessel id: closest centre-to-centre and hull-to-hull distances and their times;
        ``events``: the first :data:`MAX_EVENTS` entries (collision, grounding, margin,
        red_zone) with the USV's position and the vessel id or island index."""
        return {
            'reached_goal': bool(self.reached_goal),
            'travel_time_s': float(self.travel_time_s if self.reached_goal else self.time_s),
            'distance_m': float(self.distance_m),
            'energy_J': float(self.energy_J),
            'sum_PiCi': float(self.sum_PiCi),
            'delta_teta': float(self.delta_teta),
            'stop_time_s': float(self.stop_time_s),
            'red_zone_entries': int(self.red_zone_entries),
            'static_contacts': int(self.static_contacts),
            'min_distance_m': {str(k): float(v) for k, v in self.min_distance_m.items()},
            'red_zone_time_s': float(self.red_zone_time_s),
            'collisions': int(self.collisions),
            'collision_time_s': float(self.collision_time_s),
            'groundings': int(self.groundings),
            'grounding_time_s': float(self.grounding_time_s),
            'margin_intrusions': int(self.margin_intrusions),
            'margin_time_s': float(self.margin_time_s),
            'cpa': {str(k): dict(v) for k, v in self.cpa.items()},
            'events': [dict(e) for e in self.events],
            'usv_length_m': self.usv_length,
            'usv_beam_m': self.usv_beam,
            'safe': self.safe,
            'safe_except_goal': bool(self.safe_except_goal),
        }
