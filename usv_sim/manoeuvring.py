"""Turning performance of CyberShip II and whether a planning grid suits it (SPEC §6-7).

The steady turning radius comes from the simulator itself (:class:`usv_sim.cybership2.
CyberShip2`): the ship runs straight at ``speed`` [m/s] with the propeller speed that holds
that speed (:func:`usv_sim.energy.steady_propeller_speed`), both rudders are then put over to
``rudder`` [rad] (rate limited by the model) with the propellers unchanged, and once the yaw
rate has settled the radius is R = U / |r| [m] (U = sqrt(u^2 + v^2) [m/s], r [rad/s]). The
ship loses speed in the turn (at 1:70 from 5 m/s to about 2.7 m/s), so R is the radius of the
steady circle it ends on; the transient (advance) is larger. All values are full scale
(Froude scale ``params.scale_lambda``): lengths [m], speeds [m/s], times [s].

Why a grid must suit the ship: a grid path is flown through waypoints by a LOS autopilot
(Fossen 2011, §10.3; MSS ``LOSchi.m`` refuses legs shorter than the acceptance radius), and it
is published as a curvature-bounded path by :mod:`usv_planner.smoothing` (fillets whose
radius is bounded by the legs, falling back to the grid corner where a fillet breaks
clearance, as Nav2 Smac's smoother falls back to the collision-free path). If the grid's
sharpest turn sequence is tighter than the ship can fly, neither helps; SPEC §6 asks for a
grid radius of about twice the vessel's steady radius at cruise.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .cybership2 import CyberShip2
from .energy import steady_propeller_speed
from usv_interfaces_py.vessel import VesselParams

__all__ = ['steady_turn_radius', 'GRID16_DIRECTIONS', 'GRID16_RADIUS_FACTOR',
           'grid16_radius_factor', 'grid_turn_radius', 'check_grid_suits_vessel',
           'GRID_RADIUS_RATIO', 'GRID_RADIUS_TOLERANCE']

#: Required ratio grid turn radius / vessel steady turn radius at cruise (SPEC §6: "at least
#: about twice").
GRID_RADIUS_RATIO = 2.0
#: Relative tolerance on that requirement ("about"): 5 %.
GRID_RADIUS_TOLERANCE = 0.05


def _grid16_directions() -> np.ndarray:
    """The 16-grid's moves (dx, dy) [cells], ordered by angle CCW from +x: every (dx, dy)
    with |dx|, |dy| <= 2 and gcd(|dx|, |dy|) = 1, i.e. the 8 neighbours and the 8 knight
    moves (the same set and order as ``usv_planner.grid.DIRS``, rebuilt here so that
    ``usv_sim`` does not import the planner)."""
    moves = [(dx, dy) for dx in range(-2, 3) for dy in range(-2, 3)
             if (dx, dy) != (0, 0) and math.gcd(abs(dx), abs(dy)) == 1]
    moves.sort(key=lambda d: math.atan2(d[1], d[0]) % (2 * math.pi))
    return np.array(moves, dtype=np.int64)


#: (16, 2) moves of the 16-connected grid [cells], CCW from +x.
GRID16_DIRECTIONS = _grid16_directions()


def grid16_radius_factor(directions: np.ndarray = GRID16_DIRECTIONS) -> float:
    """Radius [cells] implied by the sharpest turn sequence of a grid with these moves.

    Derivation: a grid path may turn from a direction to an angularly adjacent one at every
    node. Turning by dtheta [rad] over a step of length L [cells] is a mean curvature of
    dtheta / L, i.e. a radius L / dtheta; a run of such turns alternates between the two
    directions' step lengths, and the tighter bound is set by the shorter step. So for each
    pair of adjacent directions R = min(L_a, L_b) / angle(a, b), and the grid's radius is the
    minimum over pairs. For the 16-grid: axis (L = 1) to knight (L = sqrt 5) is atan(1/2) =
    26.57 deg apart, R = 1 / atan(1/2) = 2.157 cells; diagonal (sqrt 2) to knight is 18.43 deg
    apart, R = sqrt 2 / atan(1/3) = 4.40 cells; the minimum is 2.157 cells.
    """
    d = np.asarray(directions, dtype=float)
    ang = np.arctan2(d[:, 1], d[:, 0]) % (2 * math.pi)
    order = np.argsort(ang)
    d, ang = d[order], ang[order]
    length = np.hypot(d[:, 0], d[:, 1])
    nxt = np.roll(np.arange(len(d)), -1)
    between = (ang[nxt] - ang) % (2 * math.pi)
    return float(np.min(np.minimum(length, length[nxt]) / between))


#: Radius [cells] of the 16-grid's sharpest turn sequence, 1 / atan(1/2) ~= 2.157.
GRID16_RADIUS_FACTOR = grid16_radius_factor()


def grid_turn_radius(grid_resolution: float) -> float:
    """Radius [m] of the sharpest turn sequence of a 16-grid with cells of
    ``grid_resolution`` [m]."""
    return GRID16_RADIUS_FACTOR * float(grid_resolution)


@lru_cache(maxsize=256)
def _steady_turn_radius(params: VesselParams, speed: float, rudder: float) -> float:
    lam = params.scale_lambda
    tim = math.sqrt(lam / 70.0)  # times scale with sqrt(lambda); tuned at 1:70
    dt = 0.2 * tim
    chunk = 150  # steps per convergence check: 30 s at 1:70
    t_max = 2400.0 * tim
    n = steady_propeller_speed(params, speed)
    ship = CyberShip2(params, log_capacity=0)
    ship.set_state((0.0, 0.0, 0.0), (speed, 0.0, 0.0), (n, n, 0.0, 0.0, 0.0))
    cmd = np.array([n, n, rudder, rudder, 0.0])
    prev = math.inf
    radius = math.inf
    while ship.time < t_max:
        ship.run(chunk, dt, cmd)
        u, v, r = ship.nu
        if not math.isfinite(r):
            break
        radius = math.hypot(u, v) / abs(r) if abs(r) > 1e-12 else math.inf
        if ship.time > 60.0 * tim and abs(radius - prev) <= 1e-5 * radius:
            return radius
        prev = radius
    raise ValueError(f'speed = {speed!r} m/s, rudder = {rudder!r} rad: the turn did not settle '
                     f'in {t_max:.0f} s (last radius estimate {radius:.4g} m)')


def steady_turn_radius(params: VesselParams, speed: float, *, rudder: float | None = None
                       ) -> float:
    """Steady turning radius [m] at approach speed ``speed`` [m/s] with both rudders at
    ``rudder`` [rad] (default ``params.delta_max``; the sign is ignored), full scale.

    Simulated at dt = 0.2 s (x sqrt(lambda/70)) until U/|r| changes by less than 1e-5
    between 30 s checks; cached per (params, speed, rudder).

    Raises:
        ValueError: speed not > 0, rudder zero or beyond the limit, or a speed the
            propellers cannot hold (:class:`usv_sim.energy.EnergyModelError`).
    """
    s = float(speed)
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f'speed = {speed!r}: need a finite speed > 0 [m/s]')
    d = params.delta_max if rudder is None else abs(float(rudder))
    if not (0 < d <= params.delta_max * (1 + 1e-12)):
        raise ValueError(f'rudder = {rudder!r}: need 0 < |rudder| <= delta_max = '
                         f'{params.delta_max:.4g} rad')
    return _steady_turn_radius(params, s, d)


def check_grid_suits_vessel(grid_resolution: float, params: VesselParams,
                            cruise_speed: float = 5.0) -> str | None:
    """None when the 16-grid's turn radius at ``grid_resolution`` [m] is at least
    :data:`GRID_RADIUS_RATIO` x the vessel's steady full-rudder radius at ``cruise_speed``
    [m/s] (within :data:`GRID_RADIUS_TOLERANCE`), else one line saying why and which
    resolution would suit."""
    res = float(grid_resolution)
    if not (math.isfinite(res) and res > 0):
        return f'grid_resolution {grid_resolution!r}: must be a finite number > 0 [m]'
    r_grid = grid_turn_radius(res)
    r_ship = steady_turn_radius(params, cruise_speed)
    need = GRID_RADIUS_RATIO * r_ship
    if r_grid >= need * (1 - GRID_RADIUS_TOLERANCE):
        return None
    return (f'grid_resolution {res:g} m implies turns of {r_grid:.1f} m radius (16-grid\'s '
            f'sharpest: {GRID16_RADIUS_FACTOR:.2f} cells); CyberShip II at '
            f'1:{params.scale_lambda:g} turns on {r_ship:.1f} m at {cruise_speed:g} m/s: need '
            f'a radius >= {GRID_RADIUS_RATIO:g} x {r_ship:.1f} m, i.e. grid_resolution >= '
            f'{need / GRID16_RADIUS_FACTOR:.1f} m')
