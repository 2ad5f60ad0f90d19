"""The last resort: a manoeuvre when no plan keeps clear (SPEC §7, COLREG Rule 17(b)).

ROS-free. When a replan finds no plan at all (not with the roles, not relaxed, not the
escape or least-risk one) and the plan in force no longer keeps clear of the vessels' red
zones, flying the plan in force runs the USV on into them: on workspace 2 (planner seed 3) a
300 m vessel turned at a waypoint of its route onto the USV in the channel between two
islands, six replans found nothing, and the USV held its 5 m/s course into a collision.
:func:`emergency_path` picks, from a fan of constant-course, constant-speed manoeuvres (the
course :data:`COURSES_DEG` off the USV's heading, each at :data:`SPEEDS`, and a full stop), the
one that keeps the USV furthest out of every vessel's ship domain over :data:`HORIZON_S`
(the vessels at constant velocity, the planner's prediction; the symmetric domains' red
ellipse as the yardstick) without running onto an island's safety margin or out of the
bounds. Beyond :data:`ENOUGH` (twice the domain, the green zone's edge) more room counts for
nothing, and among manoeuvres that keep as much the one with the smallest course change to
starboard is taken (a turn to port costs :data:`PORT_COST`, Rule 17(c) and the field's
pricing, SPEC §8). The hull is turned at the rate of the planner's turn radius and changes
speed at :data:`ACCEL` (about what CyberShip II brakes and speeds up at full scale).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from usv_interfaces_py.domain import (V_A, V_B, V_C, V_COS, V_SIN, V_VX, V_VY, V_X, V_Y,
                                      pack_vessels)

__all__ = ['Manoeuvre', 'emergency_path', 'keeps_clear', 'COURSES_DEG', 'SPEEDS', 'HORIZON_S',
           'STEP_S', 'ENOUGH', 'PORT_COST', 'ACCEL']

#: [deg] course changes tried, starboard positive (clockwise)
COURSES_DEG = (0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0, 60.0, -60.0, 90.0, -90.0,
               120.0, -120.0, 150.0, -150.0, 180.0)
#: [m/s] speeds tried with each course (a full stop is tried once, on the present course)
SPEEDS = (2.5, 5.0)
#: [s] how far ahead a manoeuvre is judged (and flown, until the next replan replaces it)
HORIZON_S = 300.0
#: [s] the judged and published spacing of the manoeuvre's rows
STEP_S = 5.0
#: the squared normalised distance into a red ellipse beyond which more room counts for
#: nothing (2^2: the green zone's edge at green_scale 2)
ENOUGH = 4.0
#: what a turn to port costs against the same room to starboard, in units of ``ENOUGH``
PORT_COST = 0.05
#: [m/s^2] the speed change of the manoeuvre (full scale)
ACCEL = 0.15


class Manoeuvre(NamedTuple):
    """The chosen manoeuvre: ``course_change_deg`` (starboard positive), ``speed`` [m/s],
    ``room`` (the smallest squared normalised distance into any vessel's red ellipse over
    the horizon: below 1 it enters a red zone) and ``rows`` ``(t, x, y, heading, speed)``."""

    course_change_deg: float
    speed: float
    room: float
    rows: np.ndarray

    def describe(self) -> str:
        if self.speed == 0.0:
            what = 'stops'
        else:
            turn = ('holds its course' if self.course_change_deg == 0.0 else
                    f'turns {abs(self.course_change_deg):g} deg to '
                    + ('starboard' if self.course_change_deg > 0 else 'port'))
            what = f'{turn} at {self.speed:g} m/s'
        return (f'emergency manoeuvre: no plan keeps clear; the USV {what} '
                f'(room {math.sqrt(max(self.room, 0.0)):.2f} x the red zone over '
                f'{HORIZON_S:g} s)')


def _trajectory(x: float, y: float, yaw: float, u: float, course: float, speed: float,
                rate: float, n: int) -> np.ndarray:
    """Rows ``(t, x, y, heading, speed)`` every :data:`STEP_S` from t = 0: the heading turns
    towards ``course`` at ``rate`` [rad/s] x the speed, the speed towards ``speed`` at
    :data:`ACCEL`."""
    rows = np.empty((n + 1, 5))
    h, v = yaw, max(u, 0.0)
    rows[0] = (0.0, x, y, h, v)
    for k in range(1, n + 1):
        dv = speed - v
        v_new = v + math.copysign(min(abs(dv), ACCEL * STEP_S), dv)
        mean_v = 0.5 * (v + v_new)
        err = math.atan2(math.sin(course - h), math.cos(course - h))
        turn = math.copysign(min(abs(err), rate * mean_v * STEP_S), err)
        h_mid = h + 0.5 * turn
        x += mean_v * STEP_S * math.cos(h_mid)
        y += mean_v * STEP_S * math.sin(h_mid)
        h, v = h + turn, v_new
        rows[k] = (k * STEP_S, x, y, h, v)
    return rows


def _room(rows: np.ndarray, packed: np.ndarray, dt0: float) -> np.ndarray:
    """Per row, the smallest squared normalised distance into any packed vessel's ellipse
    (``zone_at``'s ``q``: below 1 inside a red zone); the rows' times are ``dt0`` [s] after
    the vessels' positions."""
    if packed.shape[0] == 0:
        return np.full(len(rows), math.inf)
    t = rows[:, 0:1] + dt0
    dx = rows[:, 1:2] - (packed[:, V_X] + packed[:, V_VX] * t)
    dy = rows[:, 2:3] - (packed[:, V_Y] + packed[:, V_VY] * t)
    along = (dx * packed[:, V_COS] + dy * packed[:, V_SIN] - packed[:, V_C]) / packed[:, V_A]
    across = (-dx * packed[:, V_SIN] + dy * packed[:, V_COS]) / packed[:, V_B]
    return np.min(along * along + across * across, axis=1)


def _packed(scenario) -> np.ndarray:
    """The scenario's vessels (no planner pseudo-vessel), each with its symmetric domain."""
    return pack_vessels([replace(v, role='') for v in scenario.vessels if v.id >= 0],
                        scenario.ship_domain)


def keeps_clear(scenario, rows: np.ndarray, vessels_s: float) -> bool:
    """Whether the rows ``(t [s], x, y, ...)`` keep out of every vessel's red zone (its
    symmetric domain, the vessels at constant velocity from their positions at ``vessels_s``
    [s]) and off the islands' safety margins and inside the bounds."""
    rows = np.asarray(rows, dtype=np.float64)
    if len(rows) == 0:
        return True
    q = _room(rows, _packed(scenario), -float(vessels_s))
    return bool(np.all(q > 1.0)) and not _grounds(rows, scenario)


def _grounds(rows: np.ndarray, scenario, margin_m: float = 0.0) -> bool:
    """Whether the rows come onto an island's safety margin (plus ``margin_m`` [m]) or leave
    the bounds."""
    sd = scenario.ship_domain.usv_safety_distance + float(margin_m)
    for ox, oy, r in scenario.static_obstacles:
        if np.any(np.hypot(rows[:, 1] - ox, rows[:, 2] - oy) <= r + sd):
            return True
    x_min, x_max, y_min, y_max = scenario.bounds
    return bool(np.any((rows[:, 1] < x_min) | (rows[:, 1] > x_max)
                       | (rows[:, 2] < y_min) | (rows[:, 2] > y_max)))


def emergency_path(scenario, state, now_s: float, vessels_s: float, *,
                   turn_radius_m: float) -> Manoeuvre | None:
    """The manoeuvre (module docstring) of the USV in ``state`` ``[x, y, yaw, u, ...]`` at
    ``now_s`` [s] among ``scenario``'s vessels (their positions at ``vessels_s`` [s], their
    symmetric domains) and islands, its rows stamped from ``now_s``; None when the scenario
    has no vessel or the state is not finite."""
    st = np.asarray(state, dtype=np.float64).reshape(-1)
    if not scenario.vessels or st.size < 4 or not np.all(np.isfinite(st[:4])):
        return None
    x, y, yaw, u = (float(q) for q in st[:4])
    packed = _packed(scenario)
    if packed.shape[0] == 0:
        return None
    rate = 1.0 / max(float(turn_radius_m), 1.0)  # [rad per m run]
    n = int(round(HORIZON_S / STEP_S))
    dt0 = float(now_s) - float(vessels_s)
    best, best_key = None, -math.inf
    for change in COURSES_DEG:
        for speed in (0.0, *SPEEDS) if change == 0.0 else SPEEDS:
            rows = _trajectory(x, y, yaw, u, yaw - math.radians(change), speed, rate, n)
            q = np.minimum(_room(rows, packed, dt0)[1:], ENOUGH)
            room = float(np.min(q))
            # the least room first; from inside a red zone, how soon it is left
            cost = 0.01 * abs(change) / 180.0 + (PORT_COST if change < 0 else 0.0)
            key = room + 0.25 * float(np.mean(q)) - ENOUGH * cost
            if _grounds(rows, scenario):  # only when every manoeuvre does
                key -= 2.0 * ENOUGH
            if key > best_key:
                best_key, best = key, Manoeuvre(change, speed, room, rows)
    if best is None:
        return None
    rows = best.rows.copy()
    rows[:, 0] += float(now_s)
    return best._replace(rows=rows)
