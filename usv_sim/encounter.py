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
aligned with the heading; their geometry is :mod:`usv_sim.hulls` (re-exported here).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from usv_interfaces_py import domain as _domain
from usv_interfaces_py.domain import pack_vessels, zone_at

from . import _judge as _j
from .hulls import (footprint, rect_circle_distance, rect_corners, rect_edge_distance,
                    rect_rect_distance, rects_overlap, segment_distance)

__all__ = ['WHITE', 'GREEN', 'BLUE', 'RED', 'domain_axes', 'zone_of', 'footprint',
           'rect_corners', 'rects_overlap', 'segment_distance', 'rect_edge_distance',
           'rect_rect_distance', 'rect_circle_distance', 'EncounterLog']

WHITE, GREEN, BLUE, RED = 0, 1, 2, 3
_ZONE_TAGS = np.array([float(RED), float(BLUE), float(GREEN)])
STOP_SPEED = 0.1  # [m/s] below this the USV counts as stopped
MAX_EVENTS = 200  # events kept for a figure; the counts go on past it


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
