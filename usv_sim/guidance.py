"""Line-of-sight path following with a PID heading autopilot and a propeller speed controller.

Reference: Fossen (2011), Handbook of Marine Craft Hydrodynamics and Motion Control, §10.3
(lookahead-based LOS steering, chi_d = alpha_k - atan(e / Delta), the intercept angle
capped at ``max_intercept_deg``) and §12 (PID autopilot, its derivative term on the yaw rate
less the fillet's: :class:`GuidanceGains`).

The path is the planner's rows ``(t [s], x [m], y [m], heading [rad], speed [m/s])`` in the
ENU ``map`` frame. The speed reference of a segment is its planned speed, segment length /
stamp difference, so the vessel stops (zero-length segment: it waits at the point until the
next stamp) and sprints when the plan says so. Speed control: feedforward of the steady
propeller speed for the reference (:func:`usv_sim.energy.steady_propeller_speed`) plus PI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .cybership2 import ActuatorCommand
from .energy import steady_propeller_speed, top_speed
from usv_interfaces_py.vessel import VesselParams

__all__ = ['GuidanceGains', 'LOSGuidance', 'wrap_angle']


#: [m/s] full scale: a stopping vessel runs its propellers full astern down to this surge
#: speed, then with thrust in proportion to the speed left, ahead if it is backing (thrust
#: goes with n^2, so n goes with sqrt(u)): it stops instead of backing away.
BRAKE_SPEED = 2.0


def wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi] [rad]."""
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(frozen=True)
class GuidanceGains:
    """Gains at full scale (``params.scale_lambda``); times scale with sqrt(lambda).

    lookahead_m [m] LOS lookahead Delta; accept_m [m] waypoint acceptance radius; kp [-]
    rudder [rad] per heading error [rad]; td [s] derivative time; ti [s] integral time;
    ku [rev/s per m/s] and tu [s] speed PI. rudder_speed [m/s]: above this surge speed the
    autopilot's rudder limit shrinks in proportion, ``delta_max * rudder_speed / u``
    (:meth:`LOSGuidance.rudder_limit`). rate_feedforward [-] and max_intercept_deg [deg]:
    below.
    """

    # Tuned with bench/bench_tracking.py: lookahead 120 m, kp 1.5, td 12 s held a +-40 m limit
    # cycle on a straight line at 2.5 m/s; these hold it within 3.4 m and track the turns of
    # that bench 15 % closer (the turns themselves stay 29-60 m off: the hull's limits).
    lookahead_m: float = 150.0
    accept_m: float = 60.0
    kp: float = 6.0
    td: float = 8.0
    ti: float = 120.0
    ku: float = 1.0
    tu: float = 20.0
    # The hull turns on very little rudder and sheds speed in a hard turn: at 5 m/s, 2 deg of
    # rudder settles at 87 % of the yaw rate of 35 deg, and 35 deg slows it to 1.1 m/s, where
    # the rudder can no longer check the swing. With the full 35 deg at any speed a 20 deg
    # heading error or a 60 m cross-track error at 5 m/s grew into a +-60 deg, +-110 m weave
    # that never decayed (bench_tracking.py section 7); with the limit it settles within
    # 2 deg, and the planner's fillets are tracked as closely as before (section 6).
    rudder_speed: float = 2.0
    # A turn ended far past its new course (bench_tracking.py section 8: a 90 deg port turn
    # 34 deg past at 2.5 m/s, every turn of 27 deg or more beyond the COLREG judge's 15 deg
    # for a stand-on's port turn): the derivative term held the swing back along the fillet,
    # the hull slid wide of the arc at its drift angle, and the LOS law then asked up to
    # atan(75 / 150) = 27 deg across the new course to regain the line. Two changes fixed it
    # (section 8: 11-14 deg; the largest distance to a flyable path 74.5 -> 61.0 m, section
    # 6), where a heading reference model and a drift-angle (course) compensation made every
    # section worse (the hull's drift grows with the rudder: compensated, it fed the turn):
    #: the derivative term acts on the yaw rate less this x the path's (``u_ref`` x the
    #: curvature of the fillet the ship is on; 0 at a corner between longer legs), not on
    #: the yaw rate itself (0: the plain ``-td r``; 1 swung a tight S at 7.5 m/s 94 m wide)
    rate_feedforward: float = 0.8
    #: [deg] the LOS law's intercept angle (between the course it asks and the path's, from
    #: the cross-track error) is at most this (inf: ``atan(e / lookahead_m)`` uncapped)
    max_intercept_deg: float = 10.0

    def __post_init__(self) -> None:
        if not self.rudder_speed > 0:  # inf: the hull's full rudder at every speed
            raise ValueError(f'rudder_speed = {self.rudder_speed!r}: must be > 0 [m/s]')
        if not 0.0 <= self.rate_feedforward <= 1.0:
            raise ValueError(f'rate_feedforward = {self.rate_feedforward!r}: must be in '
                             '[0, 1]')
        if not self.max_intercept_deg > 0.0:  # inf: uncapped
            raise ValueError(f'max_intercept_deg = {self.max_intercept_deg!r}: must be > 0 '
                             '[deg]')


class LOSGuidance:
    """LOS guidance + autopilot producing :class:`ActuatorCommand` s for CyberShip II."""

    def __init__(self, params: VesselParams, *, scale: float | None = None,
                 gains: GuidanceGains = GuidanceGains()):
        self.params = params
        self.scale = params.scale_lambda if scale is None else float(scale)
        s = self.scale / params.scale_lambda
        self._len = s  # lengths scale with s, times with sqrt(s)
        self._tim = math.sqrt(s)
        self.gains = gains
        self._n_max = params.n_max / math.sqrt(self.scale)
        self._n_min = params.n_min / math.sqrt(self.scale)
        self._u_top = top_speed(params, self.scale)
        self._delta_max = params.delta_max
        self._rudder_speed = gains.rudder_speed * math.sqrt(s)  # speeds scale with sqrt(s)
        self._max_intercept = math.radians(gains.max_intercept_deg)  # [rad]
        self.rows = np.zeros((0, 5))
        self.segment = 0
        self.cross_track_error = 0.0  # [m], positive = vessel left of the path
        self.u_ref = 0.0
        #: [rad/s] the path's yaw rate at the current segment (``rate_feedforward``)
        self.r_ref = 0.0
        self.psi_ref: float | None = None
        self._i_psi = 0.0
        self._i_u = 0.0
        self._ff_cache: dict[float, float] = {}
        self._ff_exact: dict[float, float] = {}

    # ------------------------------------------------------------------------------------
    def set_path(self, rows: np.ndarray, position: tuple[float, float] | None = None,
                 t: float | None = None) -> None:
        """Follow ``rows`` (k, 5), already validated; start at the stop that holds at time
        ``t`` [s] if given and there is one (the plan says: wait now, wherever the braking
        ends), else at the segment nearest ``position`` (x, y) [m] if given, else the
        first."""
        self.rows = np.array(rows, dtype=float).reshape(-1, 5)
        self.segment = 0
        if t is not None and self.rows.shape[0] > 1:
            r = self.rows
            held = np.flatnonzero((r[:-1, 0] <= t) & (t < r[1:, 0])
                                  & (np.hypot(r[1:, 1] - r[:-1, 1], r[1:, 2] - r[:-1, 2]) < 1e-6))
            if held.size:
                self.segment = int(held[0])
                return
        if position is not None and self.rows.shape[0] > 1:
            p = np.asarray(position, dtype=float)
            best = math.inf
            for i in range(self.rows.shape[0] - 1):
                d = _dist_to_segment(p, self.rows[i, 1:3], self.rows[i + 1, 1:3])
                if d < best - 1e-9:
                    best, self.segment = d, i

    @property
    def finished(self) -> bool:
        return self.segment >= self.rows.shape[0] - 1

    def _feedforward(self, u_ref: float) -> float:
        # a first cache by the exact u_ref spares round(u_ref, 6) (slow) on every step; it
        # holds what the rounded-key cache gave, so the values are the same
        ff = self._ff_exact.get(u_ref)
        if ff is not None:
            return ff
        key = round(u_ref, 6)
        if key not in self._ff_cache:
            self._ff_cache[key] = steady_propeller_speed(self.params, min(u_ref, self._u_top),
                                                         self.scale)
        ff = self._ff_exact[u_ref] = self._ff_cache[key]
        return ff

    def command(self, t: float, eta: np.ndarray, nu: np.ndarray, dt: float) -> ActuatorCommand:
        """Actuator command at time t [s] for ENU pose ``eta`` and body velocity ``nu``;
        dt [s] is the control period (for the integrators)."""
        x, y, yaw = float(eta[0]), float(eta[1]), float(eta[2])
        u, r = float(nu[0]), float(nu[2])
        self.r_ref = 0.0
        psi_d, u_ref = self._reference(t, x, y, yaw)
        self.psi_ref, self.u_ref = psi_d, u_ref
        return self._autopilot(psi_d, u_ref, yaw, u, r - self.r_ref, dt)

    def _reference(self, t: float, x: float, y: float, yaw: float) -> tuple[float, float]:
        rows = self.rows
        g = self.gains
        accept = g.accept_m * self._len
        while not self.finished:
            i = self.segment
            p0, p1 = rows[i, 1:3], rows[i + 1, 1:3]
            seg = p1 - p0
            length = math.hypot(seg[0], seg[1])
            if length < 1e-6:  # a stop: wait here until the next stamp
                if t >= rows[i + 1, 0]:
                    self.segment += 1
                    continue
                self.cross_track_error = 0.0
                psi = rows[i, 3] if self.psi_ref is None else self.psi_ref
                return psi, 0.0
            along = ((x - p0[0]) * seg[0] + (y - p0[1]) * seg[1]) / length
            # the acceptance radius serves the waypoints in between; the plan's last point
            # (the goal region) is only passed by going past it
            last = i + 2 == rows.shape[0]
            if along >= length or (not last and math.hypot(p1[0] - x, p1[1] - y) < accept):
                self.segment += 1
                continue
            alpha = math.atan2(seg[1], seg[0])
            e = (-(x - p0[0]) * seg[1] + (y - p0[1]) * seg[0]) / length
            self.cross_track_error = e
            dt_plan = rows[i + 1, 0] - rows[i, 0]
            u_ref = length / dt_plan if dt_plan > 0 else rows[i + 1, 4]
            if g.rate_feedforward and i + 2 < rows.shape[0]:
                self.r_ref = g.rate_feedforward * u_ref * _curvature(rows, i, alpha, length,
                                                                     accept)
            cut = math.atan(e / (g.lookahead_m * self._len))
            cap = self._max_intercept
            return wrap_angle(alpha - min(max(cut, -cap), cap)), u_ref
        self.cross_track_error = 0.0
        psi = self.psi_ref if self.psi_ref is not None else yaw
        return psi, 0.0

    def rudder_limit(self, u: float) -> float:
        """The autopilot's rudder limit [rad] at surge speed ``u`` [m/s]: the hull's
        ``delta_max`` up to ``gains.rudder_speed``, shrinking as ``rudder_speed / u`` above
        it (GuidanceGains)."""
        u = abs(u)
        if u <= self._rudder_speed:
            return self._delta_max
        return self._delta_max * self._rudder_speed / u

    def _autopilot(self, psi_d: float, u_ref: float, yaw: float, u: float, r: float,
                   dt: float) -> ActuatorCommand:
        """Rudder and propeller command; ``r`` [rad/s] the yaw rate the derivative term acts
        on (less the path's with ``rate_feedforward``)."""
        g = self.gains
        err = wrap_angle(psi_d - yaw)
        ti, td, tu = g.ti * self._tim, g.td * self._tim, g.tu * self._tim
        delta_unsat = g.kp * (err + self._i_psi / ti - td * r)
        limit = self.rudder_limit(u)
        if abs(delta_unsat) < limit or err * delta_unsat < 0:  # anti-windup
            self._i_psi += err * dt
        delta = min(max(delta_unsat, -limit), limit)
        ku = g.ku / self._len  # [rev/s per m/s] scales like 1/lambda
        eu = u_ref - u
        if u_ref <= 0.0:
            # stopping: full astern down to BRAKE_SPEED, then thrust in proportion to the speed
            # left (ahead if backing); no integrator, so it cannot wind up and back away
            self._i_u = 0.0
            f = math.sqrt(min(1.0, abs(u) / (BRAKE_SPEED * self._tim)))
            n = self._n_min * f if u > 0 else self._n_max * f
            return ActuatorCommand(n, n, delta, delta, 0.0)
        ff = self._feedforward(u_ref)
        n_unsat = ff + ku * (eu + self._i_u / tu)
        if self._n_min < n_unsat < self._n_max or eu * n_unsat < 0:
            self._i_u += eu * dt
        n = min(max(n_unsat, self._n_min), self._n_max)
        return ActuatorCommand(n, n, delta, delta, 0.0)


def _curvature(rows: np.ndarray, i: int, alpha: float, length: float, arc_m: float
               ) -> float:
    """[rad/m] The plan's curvature at segment ``i`` (heading ``alpha``, ``length`` [m]):
    its heading change to the next segment over the mean of their lengths, where both are
    samples of an arc (a fillet: at most ``arc_m`` long, the acceptance radius); 0 at a
    corner between longer legs (a point turn: no yaw rate to feed forward), before a stop,
    or where the plan ends."""
    q0, q1 = rows[i + 1, 1:3], rows[i + 2, 1:3]
    nxt = math.hypot(q1[0] - q0[0], q1[1] - q0[1])
    if nxt < 1e-6 or length > arc_m or nxt > arc_m:
        return 0.0
    turn = wrap_angle(math.atan2(q1[1] - q0[1], q1[0] - q0[0]) - alpha)
    return turn / (0.5 * (length + nxt))


def _dist_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    f = 0.0 if L2 == 0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.hypot(*(a + f * ab - p)))
