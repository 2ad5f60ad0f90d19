"""The scenario's moving vessels: constant velocity, along a route, or giving way by the rules.

Each vessel starts at (x, y) [m] with heading [rad, ENU] and speed [m/s]. Its ``behaviour``
(``usv_interfaces_py.scenario.Vessel.behaviour``) says how it moves:

* ``''`` (the default): along its route if it has one, else straight on;
* ``'straight'``: keeps its velocity (any route ignored);
* ``'route'``: sails at its speed through the route's waypoints in order, then keeps the last
  leg's velocity;
* ``'colregs'``: as ``''``, and it gives way to the USV by the rules (SPEC §8, the
  "compliant" level of reactive traffic). See :class:`_ColregsVessel`.

``straight`` and ``route`` vessels (and ``''``) are analytic in t: :meth:`Traffic.states`
gives the same numbers for any t, whatever was advanced. A ``colregs`` vessel is stateful: the
simulator calls :meth:`Traffic.advance` with the USV's state every step (a scenario without
``colregs`` vessels makes that a no-op, so its results are bit-identical to analytic traffic).

**A colregs vessel** sails its route (analytically, exactly as a ``route`` vessel would) until
it is the give-way vessel with a risk of collision. Each step it judges the USV from its own
view with :func:`usv_interfaces_py.colregs.classify` (observer = the vessel, target = the USV,
on the USV's heading) and :func:`usv_interfaces_py.colregs.cpa` (both at constant velocity,
the USV on its velocity over ground): when the range is below ``ColregParams().stage1_m``,
the predicted CPA is closer than ``ColregParams().risk_cpa_m`` with the CPA ahead (tcpa > 0)
and the kind is one of :data:`usv_interfaces_py.colregs.GIVE_WAY_KINDS` (head-on, crossing
give-way, overtaking), it alters course to starboard by :data:`ALTERATION_DEG` from its route
course (the course of the route leg it is on), turning at most :data:`TURN_RATE_DEG_S`, and
holds that course until past CPA: the range opening (tcpa <= 0) and resuming not a new risk
(steering back to its route, predicted over :data:`RESUME_HORIZON_S` with the USV at constant
velocity, it would stay at least ``risk_cpa_m`` off, or no closer than now if it is already
inside that; checked every :data:`RESUME_CHECK_S`). Then it steers back
to its route by line of sight (:data:`LOOKAHEAD_M` ahead of its closest point on the route
polyline, extended along the last leg; a vessel without a route returns to its original track
line) at the same turn-rate limit, and may give way again once the range has opened beyond
``risk_cpa_m`` (the encounter it resumed from is then over). Stand-on kinds keep course and
speed. It never alters into land: it takes the largest of :data:`ALTERATIONS_DEG` (35 deg
first) whose predicted manoeuvre (turn, hold until the CPA, steer back) keeps it
:data:`LAND_CLEARANCE_M` off the islands, none if none is (it keeps its route: event
``no_room``), and while holding it looks
:data:`LAND_HORIZON_S` ahead and takes a smaller alteration, or resumes, before land (the
line-of-sight course back is replaced by the clear course nearest to it when land is within
:data:`LAND_HORIZON_S` on it).
Speed never changes. It decides every :data:`DECISION_PERIOD_S`; from its first
alteration on, it is integrated in substeps of at most :data:`MAX_STEP_S`;
:meth:`Traffic.states` at a time other than the last advanced one dead-reckons it from there
at constant velocity. :meth:`Traffic.events` lists every
alteration and resumption (time, vessel, kind, range, tcpa, CPA, course).

:meth:`Traffic.tracks` returns what a tracker would publish: positions and velocities with
optional Gaussian noise (sigma_pos [m], sigma_vel [m/s]) from a seeded
:class:`numpy.random.Generator` passed in, for every behaviour.

:func:`with_traffic` sets the behaviours of a scenario's vessels by a traffic mode
(:data:`TRAFFIC_MODES`) for the benches and the simulator node.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import replace
from typing import Sequence

import numpy as np

from usv_interfaces_py.colregs import GIVE_WAY_KINDS, ColregParams, classify, cpa, wrap_pi
from usv_interfaces_py.tracks import VESSEL_STATE_FIELDS
from usv_interfaces_py.tracks import VesselState as S

__all__ = ['Traffic', 'TRACK_COLUMNS', 'TRAFFIC_MODES', 'with_traffic', 'ALTERATION_DEG',
           'TURN_RATE_DEG_S', 'LOOKAHEAD_M', 'MAX_STEP_S', 'DECISION_PERIOD_S']

#: Columns of :meth:`Traffic.states` and :meth:`Traffic.tracks`.
#: the columns of :meth:`Traffic.states` and :meth:`Traffic.tracks` (the contract's vessel state)
TRACK_COLUMNS = VESSEL_STATE_FIELDS

#: [deg] a give-way colregs vessel's alteration to starboard from its route course: readily
#: apparent (Rule 8; >= 30 deg, SPEC §8), between VesselNav-Bench's "partial" 20 deg and its
#: "compliant" 45 deg
ALTERATION_DEG = 35.0
#: [deg/s] a colregs vessel's turn-rate limit (a ship of 60-300 m turns at 0.5-3 deg/s; the
#: 35 deg alteration then takes 35 s)
TURN_RATE_DEG_S = 1.0
#: [m] line-of-sight lookahead of a colregs vessel returning to its route: it rejoins at
#: atan(cross-track / lookahead), 45 deg from 500 m off
LOOKAHEAD_M = 500.0
#: [s] longest integration substep of a colregs vessel
MAX_STEP_S = 1.0
#: [s] how often a colregs vessel judges the USV and sets the course it steers (at the first
#: advanced time at or after each period)
DECISION_PERIOD_S = 1.0
#: [s] a give-way colregs vessel past CPA checks this often whether it may resume, by
#: steering back to its route in a prediction over RESUME_HORIZON_S in steps of RESUME_STEP_S
#: (the USV at constant velocity)
RESUME_CHECK_S = 5.0
RESUME_HORIZON_S = 900.0
RESUME_STEP_S = 5.0
#: [deg] the alterations a give-way colregs vessel tries, largest first: the largest whose
#: predicted manoeuvre (turn, hold until the CPA predicted at constant velocity, steer back to
#: the route for RESUME_HORIZON_S) keeps it LAND_CLEARANCE_M off every island (hull to edge)
#: is taken; with none, it keeps its route (no room to give way: event ``no_room``)
ALTERATIONS_DEG = (35.0, 30.0, 25.0, 20.0, 15.0, 10.0)
#: [m] hull-to-island-edge clearance a colregs vessel keeps when it alters
LAND_CLEARANCE_M = 100.0
#: [s] while holding an alteration it looks this far ahead on its course; land within the
#: clearance there and it takes the next smaller alteration that is clear, else it resumes
LAND_HORIZON_S = 120.0
#: [deg] offsets from the line-of-sight course tried, nearest first, when land is in the way
_SCAN_DEG = (0.0,) + tuple(x for d in range(10, 181, 10) for x in (d, -d))
#: [m] how far a route's polyline is extended along its last leg for line of sight
_FAR_M = 1.0e7

#: ``passive``: behaviours as in the scenario file; ``compliant``: every vessel ``colregs``;
#: ``mixed``: vessels with odd ids ``colregs``, even ids "rogue" (as in the file, but a
#: ``colregs`` one becomes ``''``: it never gives way)
TRAFFIC_MODES = ('passive', 'compliant', 'mixed')
COLREGS = 'colregs'


def with_traffic(scenario, mode: str):
    """``scenario`` with its vessels' behaviours set by the traffic ``mode`` (one of
    :data:`TRAFFIC_MODES`; ``passive`` returns it unchanged).

    Raises:
        ValueError: an unknown mode (the message names it and the modes).
    """
    if mode not in TRAFFIC_MODES:
        raise ValueError(f'traffic mode {mode!r}: must be one of {", ".join(TRAFFIC_MODES)}')
    if mode == 'passive':
        return scenario
    vessels = []
    for v in scenario.vessels:
        if mode == 'compliant' or v.id % 2 == 1:
            b = COLREGS
        else:
            b = '' if v.behaviour == COLREGS else v.behaviour
        vessels.append(replace(v, behaviour=b))
    return replace(scenario, vessels=tuple(vessels))


class _Route:
    """Polyline start -> waypoints, traversed at constant speed, extrapolated after the end."""

    def __init__(self, x: float, y: float, heading: float, speed: float,
                 route: Sequence[Sequence[float]]):
        pts = np.array([(x, y)] + [tuple(p) for p in route], dtype=float)
        keep = [0] + [i for i in range(1, len(pts)) if np.hypot(*(pts[i] - pts[i - 1])) > 1e-9]
        self.pts = pts[keep]
        seg = np.diff(self.pts, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.speed = speed
        if len(self.seg_len):
            last = seg[-1] / self.seg_len[-1]
            self.headings = np.arctan2(seg[:, 1], seg[:, 0])
        else:
            last = np.array([math.cos(heading), math.sin(heading)])
            self.headings = np.zeros(0)
        self.last_dir = last
        self.heading0 = heading
        self._pts = [tuple(p) for p in self.pts.tolist()]
        self._seg_len = self.seg_len.tolist()
        self._cum = self.cum.tolist()
        self._headings = self.headings.tolist()
        self._last_dir = tuple(np.asarray(last, dtype=float).tolist())

    def at(self, t: float) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad]) at time t [s]."""
        # plain floats (the same arithmetic as numpy's on these arrays, without its
        # per-call cost): Simulation.step asks for every vessel at every step
        s = self.speed * max(t, 0.0)
        pts = self._pts
        if not self._seg_len:
            dx, dy = self._last_dir
            return pts[0][0] + dx * s, pts[0][1] + dy * s, self.heading0
        cum = self._cum
        if s >= cum[-1]:
            extra = s - cum[-1]
            dx, dy = self._last_dir
            return pts[-1][0] + dx * extra, pts[-1][1] + dy * extra, self._headings[-1]
        k = bisect.bisect_right(cum, s) - 1
        f = (s - cum[k]) / self._seg_len[k]
        (x0, y0), (x1, y1) = pts[k], pts[k + 1]
        return x0 + f * (x1 - x0), y0 + f * (y1 - y0), self._headings[k]


class _ColregsVessel:
    """A ``colregs`` vessel's state (module docstring): analytic along its route until its
    first alteration, then integrated (constant speed, turn-rate limited course)."""

    FOLLOW, GIVE_WAY = 'follow', 'give_way'

    def __init__(self, vessel, route: _Route, params: ColregParams, islands: np.ndarray):
        self.v = vessel
        self.route = route
        self.params = params
        self.islands = islands  # (n, 3) x, y, radius [m]
        self.no_room = False  # a no_room event is logged once per encounter
        self.line = np.vstack([route.pts, route.pts[-1] + route.last_dir * _FAR_M])
        seg = np.diff(self.line, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.seg_dir = seg / self.seg_len[:, None]
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.t = 0.0  # [s] advanced to
        self.analytic = True
        self.x = self.y = self.h = math.nan  # integrated pose (not analytic)
        self.mode = self.FOLLOW
        self.hold_course = math.nan  # [rad] while giving way
        self.route_course = math.nan  # [rad] the route course it altered from
        self.k = 0  # route segment reached (line of sight never goes back)
        self.next_check = 0.0  # [s] of the next resumption check
        self.armed = True  # may give way (after a resumption: once the range opens)
        self.next_decision = 0.0  # [s]
        self.want = math.nan  # [rad] the course it steers (integrated)
        self.events: list[dict] = []

    def pose(self, t: float) -> tuple[float, float, float]:
        if self.analytic:
            return self.route.at(t)
        d = self.v.speed * (t - self.t)  # dead reckoning off the last advanced time
        return self.x + d * math.cos(self.h), self.y + d * math.sin(self.h), self.h

    def _project(self, x: float, y: float, k: int) -> tuple[float, int]:
        """(arc length [m] of the closest point on the route line, its segment), searching
        from segment ``k`` on (line of sight never goes back along the route)."""
        best_d, best_j, best_s = math.inf, k, 0.0
        for j in range(k, len(self.seg_len)):
            ax, ay = self.line[j]
            dx, dy = self.seg_dir[j]
            f = min(max((x - ax) * dx + (y - ay) * dy, 0.0), self.seg_len[j])
            d = math.hypot(x - ax - f * dx, y - ay - f * dy)
            if d < best_d - 1e-9:
                best_d, best_j, best_s = d, j, self.cum[j] + f
        return best_s, best_j

    def _los(self, x: float, y: float, k: int | None = None) -> tuple[float, float, int]:
        """(line-of-sight course [rad] back to / along the route, the route leg's course, the
        leg) from segment ``k`` on (None: the vessel's own, which this moves on)."""
        s, j = self._project(x, y, self.k if k is None else k)
        if k is None:
            self.k = j
        leg = math.atan2(self.seg_dir[j][1], self.seg_dir[j][0])
        sa = s + LOOKAHEAD_M
        i = min(int(np.searchsorted(self.cum, sa, side='right') - 1), len(self.seg_len) - 1)
        tx, ty = self.line[i] + self.seg_dir[i] * (sa - self.cum[i])
        course = math.atan2(ty - y, tx - x)
        if not len(self.islands):
            return course, leg, j
        # land in the way (within the look-ahead): the clear course nearest to it
        reach = min(math.hypot(tx - x, ty - y), self.v.speed * LAND_HORIZON_S)
        for off in _SCAN_DEG:
            c = wrap_pi(course + math.radians(off))
            if self._clear(x, y, c, reach):
                return c, leg, j
        return course, leg, j

    def _return_min_range(self, x: float, y: float, h: float, usv: tuple) -> float:
        """Closest range [m] to the USV (at constant velocity) if the vessel steered back to
        its route from now on, over :data:`RESUME_HORIZON_S` (time 0 excluded)."""
        ux, uy, _, _, uvx, uvy = usv
        V = self.v.speed
        k = self.k
        lim = math.radians(TURN_RATE_DEG_S) * RESUME_STEP_S
        d = V * RESUME_STEP_S
        best = math.inf
        for n in range(1, int(RESUME_HORIZON_S / RESUME_STEP_S) + 1):
            want, _, k = self._los(x, y, k)
            dpsi = min(max(wrap_pi(want - h), -lim), lim)
            mid = h + 0.5 * dpsi
            x, y, h = x + d * math.cos(mid), y + d * math.sin(mid), h + dpsi
            tt = n * RESUME_STEP_S
            best = min(best, math.hypot(ux + uvx * tt - x, uy + uvy * tt - y))
        return best

    def _clear(self, x: float, y: float, course: float, dist: float) -> bool:
        """Whether ``dist`` [m] on ``course`` from (x, y) keeps the hull LAND_CLEARANCE_M off
        every island edge."""
        if not len(self.islands):
            return True
        dx, dy = math.cos(course), math.sin(course)
        keep = LAND_CLEARANCE_M + 0.5 * self.v.length
        for ox, oy, r in self.islands:
            f = min(max((ox - x) * dx + (oy - y) * dy, 0.0), dist)
            if math.hypot(x + f * dx - ox, y + f * dy - oy) < r + keep:
                return False
        return True

    def _manoeuvre_clear(self, x: float, y: float, h: float, hold: float,
                         hold_s: float) -> bool:
        """Whether the whole manoeuvre keeps the hull LAND_CLEARANCE_M off the islands: turn
        (rate-limited) to ``hold`` [rad] and hold it for ``hold_s`` [s] from (x, y, h), then
        steer back to the route for RESUME_HORIZON_S (predicted in RESUME_STEP_S steps)."""
        if not len(self.islands):
            return True
        lim = math.radians(TURN_RATE_DEG_S) * RESUME_STEP_S
        d = self.v.speed * RESUME_STEP_S
        k = self.k
        n_hold = int(math.ceil(max(hold_s, 0.0) / RESUME_STEP_S))
        for n in range(n_hold + int(RESUME_HORIZON_S / RESUME_STEP_S)):
            want = hold if n < n_hold else self._los(x, y, k)[0]
            if n >= n_hold:
                k = self._los(x, y, k)[2]
            dpsi = min(max(wrap_pi(want - h), -lim), lim)
            mid = h + 0.5 * dpsi
            if not self._clear(x, y, mid, d):
                return False
            x, y, h = x + d * math.cos(mid), y + d * math.sin(mid), h + dpsi
        return True

    def _alteration(self, x: float, y: float, h: float, course: float, hold_s: float,
                    below: float = math.inf) -> float | None:
        """The course [rad] of the largest alteration (below ``below`` deg) from ``course``
        whose manoeuvre (held ``hold_s`` [s]) is clear of land, or None."""
        for a in ALTERATIONS_DEG:
            if a < below:
                c = wrap_pi(course - math.radians(a))
                if self._manoeuvre_clear(x, y, h, c, hold_s):
                    return c
        return None

    def _decide(self, t: float, x: float, y: float, h: float, usv: tuple) -> None:
        ux, uy, uyaw, usog, uvx, uvy = usv
        p = self.params
        rng = math.hypot(ux - x, uy - y)
        if self.mode == self.FOLLOW:
            if not self.armed:  # the encounter it resumed from is over once this far apart
                self.armed = rng > p.risk_cpa_m
                if not self.armed:
                    return
            if self.no_room and rng > p.risk_cpa_m and rng >= p.stage1_m:
                self.no_room = False  # out of stage 1: a new encounter may log it again
            if rng >= p.stage1_m:
                return
        V = self.v.speed
        tcpa, dcpa = cpa(x, y, V * math.cos(h), V * math.sin(h), ux, uy, uvx, uvy)
        if self.mode == self.FOLLOW:
            if not (0.0 < tcpa < math.inf and dcpa < p.risk_cpa_m):
                return
            kind = classify(x, y, h, V, ux, uy, uyaw, usog)
            if kind not in GIVE_WAY_KINDS:
                return
            course = h if self.analytic else self._los(x, y)[1]
            hold = self._alteration(x, y, h, course, tcpa)
            if hold is None:  # no room to give way: it keeps its route
                if not self.no_room:
                    self.no_room = True
                    self._event(t, 'no_room', kind, rng, tcpa, dcpa, course)
                return
            self.route_course = course
            self.next_check = t + RESUME_CHECK_S
            if self.analytic:  # from now on integrated, from the analytic pose
                self.analytic = False
                self.x, self.y, self.h = x, y, h
            self.mode = self.GIVE_WAY
            self.hold_course = hold
            self._event(t, 'give_way', kind, rng, tcpa, dcpa, self.hold_course)
        elif not self._clear(x, y, self.hold_course, V * LAND_HORIZON_S):
            # land ahead on the held course: a smaller alteration, else back to the route
            now = math.degrees(wrap_pi(self.route_course - self.hold_course))
            hold = self._alteration(x, y, h, self.route_course, LAND_HORIZON_S, below=now)
            if hold is None:
                self.mode = self.FOLLOW
                self.armed = False
                self._event(t, 'resume', 'land', rng, tcpa, dcpa, self._los(x, y)[0])
            else:
                self.hold_course = hold
                self._event(t, 'give_way', 'land', rng, tcpa, dcpa, hold)
        elif (tcpa <= 0.0 or tcpa == math.inf) and t >= self.next_check:
            # past CPA: resume unless steering back would bring it closer than the risk
            # range (or than now, when already inside it)
            self.next_check = t + RESUME_CHECK_S
            if self._return_min_range(x, y, h, usv) >= min(p.risk_cpa_m, rng):
                self.mode = self.FOLLOW
                self.armed = False
                self._event(t, 'resume', '', rng, tcpa, dcpa, self._los(x, y)[0])

    def _event(self, t, what, kind, rng, tcpa, dcpa, course) -> None:
        self.events.append(dict(t=float(t), id=int(self.v.id), event=what, kind=kind,
                                range_m=float(rng), tcpa_s=float(tcpa), cpa_m=float(dcpa),
                                course_deg=float(math.degrees(course))))

    def advance(self, t: float, usv: tuple) -> None:
        while self.t < t:
            t0 = self.t
            t1 = t if t - t0 <= MAX_STEP_S else t0 + MAX_STEP_S
            if t0 >= self.next_decision:  # judge the USV and set the course to steer
                self.next_decision = t0 + DECISION_PERIOD_S
                x, y, h = self.route.at(t0) if self.analytic else (self.x, self.y, self.h)
                self._decide(t0, x, y, h, usv)
                if not self.analytic:
                    self.want = (self.hold_course if self.mode == self.GIVE_WAY
                                 else self._los(x, y)[0])
            if not self.analytic:
                x, y, h = self.x, self.y, self.h
                step = t1 - t0
                lim = math.radians(TURN_RATE_DEG_S) * step
                dpsi = min(max(wrap_pi(self.want - h), -lim), lim)
                mid = h + 0.5 * dpsi
                d = self.v.speed * step
                self.x, self.y, self.h = x + d * math.cos(mid), y + d * math.sin(mid), \
                    wrap_pi(h + dpsi)
            self.t = t1


class Traffic:
    """Moving vessels of a scenario (``scenario.vessels``), evaluated at any time t [s];
    ``colregs`` vessels move by :meth:`advance` (module docstring). ``colregs``: the ranges
    of their rules; ``islands``: (n, 3) x, y, radius [m] they keep clear of when they alter
    (``scenario.static_obstacles``; None = open water)."""

    def __init__(self, vessels: Sequence, *, sigma_pos: float = 0.0, sigma_vel: float = 0.0,
                 rng: np.random.Generator | None = None,
                 colregs: ColregParams = ColregParams(), islands=None):
        if not (math.isfinite(sigma_pos) and sigma_pos >= 0):
            raise ValueError(f'sigma_pos = {sigma_pos!r}: must be a finite number >= 0 [m]')
        if not (math.isfinite(sigma_vel) and sigma_vel >= 0):
            raise ValueError(f'sigma_vel = {sigma_vel!r}: must be a finite number >= 0 [m/s]')
        if (sigma_pos > 0 or sigma_vel > 0) and rng is None:
            raise ValueError('tracker noise needs a seeded numpy Generator: pass rng=')
        self.vessels = tuple(vessels)
        for v in self.vessels:
            b = getattr(v, 'behaviour', '')
            if b not in ('', 'straight', 'route', COLREGS):
                raise ValueError(f'vessel {v.id} behaviour = {b!r}: must be \'\', straight, '
                                 f'route or {COLREGS}')
        self.sigma_pos = float(sigma_pos)
        self.sigma_vel = float(sigma_vel)
        self.rng = rng
        self._routes = [_Route(v.x, v.y, v.heading, v.speed,
                               () if getattr(v, 'behaviour', '') == 'straight' else v.route)
                        for v in self.vessels]
        isl = np.zeros((0, 3)) if islands is None else np.asarray(islands, float).reshape(-1, 3)
        self._colregs = {i: _ColregsVessel(v, r, colregs, isl)
                         for i, (v, r) in enumerate(zip(self.vessels, self._routes))
                         if getattr(v, 'behaviour', '') == COLREGS}
        self.ids = np.array([v.id for v in self.vessels], dtype=np.int64)

    def __len__(self) -> int:
        return len(self.vessels)

    @property
    def reactive(self) -> bool:
        """Whether any vessel reacts to the USV (``colregs``): :meth:`advance` matters."""
        return bool(self._colregs)

    def advance(self, t: float, eta, nu) -> None:
        """Move the ``colregs`` vessels on to t [s] (from the last t advanced to; an earlier t
        does nothing) with the USV at ``eta`` = (x [m], y [m], yaw [rad]) and body velocity
        ``nu`` = (u [m/s], v [m/s], ...) held over the interval. A no-op without them."""
        if not self._colregs:
            return
        x, y, yaw = float(eta[0]), float(eta[1]), float(eta[2])
        u, w = float(nu[0]), float(nu[1])
        c, s = math.cos(yaw), math.sin(yaw)
        usv = (x, y, yaw, math.hypot(u, w), u * c - w * s, u * s + w * c)
        for cv in self._colregs.values():
            cv.advance(float(t), usv)

    def events(self) -> list[dict]:
        """Every alteration (``give_way``, with the kind) and resumption (``resume``) of the
        ``colregs`` vessels, in time order: t [s], id, event, kind, range_m, tcpa_s, cpa_m
        (at that moment, as the vessel saw it), course_deg (the course it steers then)."""
        return sorted((e for cv in self._colregs.values() for e in cv.events),
                      key=lambda e: (e['t'], e['id']))

    def states(self, t: float) -> np.ndarray:
        """True states at t [s], shape (n, 9), columns :data:`TRACK_COLUMNS`."""
        rows = []
        reactive = self._colregs
        for i, (v, route) in enumerate(zip(self.vessels, self._routes)):
            x, y, hdg = reactive[i].pose(t) if i in reactive else route.at(t)
            rows.append((v.id, x, y, v.speed * math.cos(hdg), v.speed * math.sin(hdg), hdg,
                         v.speed, v.length, v.beam))
        return np.array(rows, dtype=float).reshape(-1, len(TRACK_COLUMNS))

    def tracks(self, t: float) -> np.ndarray:
        """What a tracker publishes at t [s]: :meth:`states` with Gaussian noise on x, y
        (sigma_pos) and vx, vy (sigma_vel); heading and speed follow the noisy velocity."""
        out = self.states(t)
        if self.rng is not None and len(out):
            n = len(out)
            if self.sigma_pos > 0:
                out[:, [S.X, S.Y]] += self.rng.normal(0.0, self.sigma_pos, (n, 2))
            if self.sigma_vel > 0:
                out[:, [S.VX, S.VY]] += self.rng.normal(0.0, self.sigma_vel, (n, 2))
                out[:, S.HEADING] = np.arctan2(out[:, S.VY], out[:, S.VX])
                out[:, S.SPEED] = np.hypot(out[:, S.VX], out[:, S.VY])
        return out
