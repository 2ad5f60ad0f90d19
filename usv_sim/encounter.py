"""Encounter accounting of a simulated run: zones, contacts, Sum P_i C_i, smoothness, stops.

The ship-domain geometry is the one of :mod:`usv_interfaces_py.domain`, shared with the
planner: :func:`domain_axes` and :func:`zone_of` call its ``domain_axes``, ``pack_vessels``
and ``zone_at`` (eq. 12-15: an ellipse along the vessel's heading reaching SD_fore ahead and
SD_stern astern, side extent clamp(V t, r_min, Dislimit), each plus half the vessel's length
or beam and the USV's safety distance; blue and green zones are the domain scaled by
``blue_scale`` and ``green_scale``), so the simulator scores a run exactly as the planner
predicts it.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from usv_interfaces_py import domain as _domain
from usv_interfaces_py.domain import pack_vessels, zone_at

__all__ = ['WHITE', 'GREEN', 'BLUE', 'RED', 'domain_axes', 'zone_of', 'EncounterLog']

WHITE, GREEN, BLUE, RED = 0, 1, 2, 3
_ZONE_TAGS = np.array([float(RED), float(BLUE), float(GREEN)])
STOP_SPEED = 0.1  # [m/s] below this the USV counts as stopped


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


class EncounterLog:
    """Per-step accounting of one run.

    ``update(dt, t, x, y, yaw, speed, vessels, energy_J)`` after each step of dt [s] with the
    USV's ENU pose [m, rad], its speed over ground [m/s], the vessels' true states (rows of
    id, x, y, vx, vy, heading, speed, length, beam; see :mod:`usv_sim.traffic`) and the
    electrical energy used so far [J]. Accounting stops once the goal is reached.
    """

    def __init__(self, *, domain, static_obstacles: np.ndarray, goal: Sequence[float],
                 vessel_ids: Sequence[int], goal_tolerance_m: float, start_xy=None,
                 start_yaw: float | None = None):
        self.domain = domain
        self.static = np.asarray(static_obstacles, dtype=float).reshape(-1, 3)
        self.goal = (float(goal[0]), float(goal[1]))
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.p_zone = {WHITE: 0.0, GREEN: domain.p_green, BLUE: domain.p_blue,
                       RED: domain.p_red}
        self.ids = [int(i) for i in vessel_ids]
        self.zone = {i: WHITE for i in self.ids}
        self.zone_time_s = {i: np.zeros(4) for i in self.ids}
        self.min_distance_m = {i: math.inf for i in self.ids}
        self.red_zone_entries = 0
        self.static_contacts = 0
        self._in_contact = np.zeros(len(self.static), dtype=bool)
        self.sum_PiCi = 0.0
        self.stop_time_s = 0.0
        self.abs_dyaw_deg = 0.0
        self.distance_m = 0.0
        self.time_s = 0.0
        self.energy_J = 0.0
        self.reached_goal = False
        self.travel_time_s: float | None = None
        self._xy = None if start_xy is None else (float(start_xy[0]), float(start_xy[1]))
        self._yaw = start_yaw

    @property
    def delta_teta(self) -> float:
        """eq. 16 for a continuous trajectory: (1/45) sum |delta heading| [deg]."""
        return self.abs_dyaw_deg / 45.0

    def update(self, dt: float, t: float, x: float, y: float, yaw: float, speed: float,
               vessels: np.ndarray, energy_J: float) -> None:
        if self.reached_goal:
            return
        self.time_s = float(t)
        self.energy_J = float(energy_J)
        if self._xy is not None:
            self.distance_m += math.hypot(x - self._xy[0], y - self._xy[1])
        self._xy = (x, y)
        if self._yaw is not None:
            d = math.atan2(math.sin(yaw - self._yaw), math.cos(yaw - self._yaw))
            self.abs_dyaw_deg += abs(math.degrees(d))
        self._yaw = yaw
        if speed < STOP_SPEED:
            self.stop_time_s += dt
        for row in np.atleast_2d(vessels):
            if row.size == 0:
                continue
            vid = int(row[0])
            dx, dy = x - row[1], y - row[2]
            self.min_distance_m[vid] = min(self.min_distance_m[vid], math.hypot(dx, dy))
            zone = zone_of(dx, dy, row[5], row[6], row[7], row[8], self.domain)
            if zone == RED and self.zone[vid] != RED:
                self.red_zone_entries += 1
            self.zone[vid] = zone
            self.zone_time_s[vid][zone] += dt
            self.sum_PiCi += self.p_zone[zone] * dt  # eq. 18: P_i C_i
        if len(self.static):
            d = np.hypot(self.static[:, 0] - x, self.static[:, 1] - y)
            inside = d <= self.static[:, 2] + self.domain.usv_safety_distance  # eq. 11
            self.static_contacts += int(np.count_nonzero(inside & ~self._in_contact))
            self._in_contact = inside
        if math.hypot(x - self.goal[0], y - self.goal[1]) <= self.goal_tolerance_m:
            self.reached_goal = True
            self.travel_time_s = float(t)

    def summary(self) -> dict:
        """The run's figures (see the keys); distances [m], times [s], energy [J]."""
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
        }
