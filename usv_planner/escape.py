"""Escape plans and the lead-in: planning for a USV whose own position is already forbidden.

ROS-free. A USV inside an island's safety margin gets a plan with that island shrunk to just
outside it (radii on a half-cell ladder so the static-grid cache keeps serving), one inside a
vessel's red zone a plan with the domains sized at ``escape_scale`` of their t_sample, r_min
and dislimit, and one up to :data:`OUTSIDE_CELLS` cells outside the planning bounds a plan
from the grid point inside with a lead-in row from its position. :func:`escape_for` decides
and says why; :class:`usv_planner.replanner.Replanner` applies it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from usv_interfaces_py.domain import pack_vessels, zone_at
from usv_interfaces_py.grid import Grid
from usv_interfaces_py.scenario import SPEED_MODES, Scenario


__all__ = ['OUTSIDE_CELLS', 'start_conflict', 'start_blocked', 'red_vessels', 'grid_node',
           'escape_scenario', 'escape_for', 'into_bounds', 'lead_in']

#: how far outside the planning bounds [grid cells] the USV may be and still be planned for
#: (from the nearest point inside): a ship that overshoots a goal near the edge
OUTSIDE_CELLS = 20


def start_conflict(scenario: Scenario) -> str | None:
    """Why the start cannot be planned from: inside a static obstacle's radius + the USV's
    safety distance (eq. 11), or None."""
    x, y = scenario.start[0], scenario.start[1]
    sd = scenario.ship_domain.usv_safety_distance
    for i, (ox, oy, r) in enumerate(scenario.static_obstacles):
        if math.hypot(x - ox, y - oy) <= r + sd:
            return (f'USV position ({x:.1f}, {y:.1f}) is inside static obstacle {i} at '
                    f'({ox:.1f}, {oy:.1f}) radius {r:.1f} m (+ safety distance {sd:g} m)')
    return None


def grid_node(scenario: Scenario, x: float, y: float) -> tuple[float, float]:
    """The grid node nearest (x, y) (as :meth:`Problem.node_of` picks it) [m]."""
    return Grid.of(scenario).snap(x, y)


def red_vessels(scenario: Scenario, x: float, y: float) -> list[int]:
    """Ids of the vessels whose red zone holds (x, y) at the scenario's time 0."""
    if not scenario.vessels:
        return []
    d = scenario.ship_domain
    tags = np.array([1.0, 0.0, 0.0])
    # one vessel at a time: its planning domain may be more than one row (a COLREG role)
    return [int(v.id) for v in scenario.vessels
            if zone_at(float(x), float(y), 0.0, pack_vessels([v], d), tags, d.blue_scale ** 2,
                       d.green_scale ** 2)[0]]


def start_blocked(scenario: Scenario) -> tuple[bool, list[int]]:
    """(inside a static obstacle's margin, ids of the vessels whose red zone holds it) for the
    start of ``scenario``: its position or its grid node within radius + safety distance of
    an obstacle (eq. 11); its grid node inside a domain at the replan time (eq. 12-15)."""
    x, y = scenario.start[0], scenario.start[1]
    nx, ny = grid_node(scenario, x, y)
    sd = scenario.ship_domain.usv_safety_distance
    static = any(min(math.hypot(x - ox, y - oy), math.hypot(nx - ox, ny - oy)) <= r + sd
                 for ox, oy, r in scenario.static_obstacles)
    return static, red_vessels(scenario, nx, ny)


def escape_scenario(scenario: Scenario, escape_scale: float, *, static: bool = True,
                    vessels: bool = True) -> Scenario:
    """``scenario`` with escape margins for what blocks its start: with ``static`` the
    obstacles whose margin holds the USV (or its grid node) shrink until it is outside (to
    the half cell below; the other obstacles keep theirs); with ``vessels`` every vessel's
    domain is sized with t_sample, r_min and dislimit times ``escape_scale``, and moves
    inside a red zone that lead out of it are allowed (``optimizer.escape_outward``)."""
    if static:
        x, y = scenario.start[0], scenario.start[1]
        nx, ny = grid_node(scenario, x, y)
        sd = scenario.ship_domain.usv_safety_distance
        obs = np.array(scenario.static_obstacles, dtype=np.float64).reshape(-1, 3)
        step = 0.5 * scenario.grid_resolution  # radii on a half-cell ladder: the static
        for row in obs:                        # grid cache then serves the next replans
            ox, oy, r = row
            near = min(math.hypot(x - ox, y - oy), math.hypot(nx - ox, ny - oy))
            if near <= r + sd:
                row[2] = max(step * math.floor((near - sd - 1e-3) / step), 1e-3)
        scenario = replace(scenario, static_obstacles=np.ascontiguousarray(obs))
    if vessels:
        d, f = scenario.ship_domain, escape_scale
        scenario = replace(scenario, ship_domain=replace(
            d, t_sample=d.t_sample * f, r_min=d.r_min * f, dislimit=d.dislimit * f))
        # a USV still inside a (smaller) red zone may move in it when the move leads out
        scenario = scenario.with_optimizer(escape_outward=True)
    return scenario


def escape_for(scenario: Scenario, escape_scale: float) -> tuple[Scenario, str | None]:
    """(the scenario to plan on, the escape warning or None): escape margins replace what
    blocks the start, when ``escape_scale`` > 0."""
    if escape_scale <= 0:
        return scenario, None
    in_static, in_red = start_blocked(scenario)
    if not (in_static or in_red):
        return scenario, None
    why = []
    if in_static:
        why.append((start_conflict(scenario) or "the USV's grid point is inside a static "
                    'obstacle (radius + safety distance)') + ': that obstacle shrunk to just '
                   'outside it')
    if in_red:
        why.append("the USV's grid point is inside the ship domain (red zone) of vessel "
                   f'{", ".join(map(str, in_red))}: domains sized at {escape_scale:g} of '
                   't_sample/r_min/dislimit')
    note = 'escape plan (' + '; '.join(why) + ')'
    return escape_scenario(scenario, escape_scale, static=in_static,
                           vessels=bool(in_red)), note


def into_bounds(state, bounds, resolution: float):
    """(state, None), or (state moved half a cell inside the bounds, original state) when the
    USV is outside the bounds by at most :data:`OUTSIDE_CELLS` cells."""
    st = np.asarray(state, dtype=np.float64).reshape(-1)
    if st.size < 3 or not np.all(np.isfinite(st[:2])):
        return state, None
    x_min, x_max, y_min, y_max = bounds
    x, y = float(st[0]), float(st[1])
    if x_min <= x <= x_max and y_min <= y <= y_max:
        return state, None
    reach = OUTSIDE_CELLS * resolution
    if not (x_min - reach <= x <= x_max + reach and y_min - reach <= y <= y_max + reach):
        return state, None
    inside = st.copy()
    inside[0] = min(max(x, x_min + 0.5 * resolution), x_max - 0.5 * resolution)
    inside[1] = min(max(y, y_min + 0.5 * resolution), y_max - 0.5 * resolution)
    return inside, st


def lead_in(scenario: Scenario, outside, now_s: float) -> tuple[Scenario, tuple, float, str]:
    """From a USV at ``outside`` (x, y, ...) beyond the bounds: (the scenario started at the
    grid point inside with the vessels predicted for the USV's arrival there, the lead-in
    row (t, x, y, heading, speed) at the USV, the time of the new start [s], a warning)."""
    x, y = float(outside[0]), float(outside[1])
    ix, iy = grid_node(scenario, scenario.start[0], scenario.start[1])
    speed = max(scenario.start[3], SPEED_MODES[1])
    heading = math.atan2(iy - y, ix - x)
    dt = math.hypot(ix - x, iy - y) / speed
    row = (float(now_s), x, y, heading, speed)
    moved = replace(scenario, start=(ix, iy, heading, speed), vessels=tuple(
        replace(v, x=v.x + v.speed * math.cos(v.heading) * dt,
                y=v.y + v.speed * math.sin(v.heading) * dt) for v in scenario.vessels))
    warning = (f'USV position ({x:.1f}, {y:.1f}) is outside the planning bounds '
               f'{list(scenario.bounds)}: planned from the grid point ({ix:.0f}, {iy:.0f}) '
               f'inside, {math.hypot(ix - x, iy - y):.0f} m away')
    return moved, row, float(now_s) + dt, warning
