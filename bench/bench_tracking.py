"""Benchmark: manoeuvring limits of the simulated USV that bound how tightly the closed loop
can follow the planner's grid plans.

Run: .venv/bin/python bench/bench_tracking.py   (deterministic, a few seconds)

The USV is CyberShip II Froude-scaled to lambda = params.scale_lambda (70: an 88 m ship, all
figures at full scale). Everything printed is measured from the model here:

1. Turning: from straight steady motion at u0 (propellers at the steady speed for u0), a
   rudder angle set directly and held for 300 s: time to turn 45 deg, then the steady u, v,
   yaw rate r, drift angle atan2(-v, u) and turning radius sqrt(u^2 + v^2) / r.
2. Counter-steer: at 5 m/s, full port rudder (set directly) until the yaw reaches a target,
   then full starboard rudder (rate limited by the model): time until the yaw rate changes
   sign and the heading overshoot beyond the target.
3. Slowing / stopping with the shipped guidance (usv_sim.simulation.Simulation): a straight
   2.5 m/s plan entered at 5 m/s (time and distance until u <= 2.75 m/s), and no plan at all
   (the guidance brakes: time and distance until |u| < 0.1 m/s, then the most negative u).
4. Path tracking with the shipped LOS guidance: 200 m straight, an arc turning right by
   `turn` deg with radius R, 400 m straight, at constant speed: the maximum distance from the
   ship to the plan polyline (sampled every 0.5 s) until 20 s of plan time before its end;
   beside it the same with the previous gains (lookahead 120 m, kp 1.5, td 12 s).
5. Straight line: a straight plan at speed s entered 5 m off to the side; the largest offset
   over the last 250 s of 700 s (a limit cycle if it does not decay), shipped vs previous.
6. The planner's flyable paths (grid turns smoothed with the planner's fillets): the largest
   distance to the path, which the planner's tracking allowance must cover.
7. A disturbance at speed: a straight plan entered 60 m off, or 20 deg off its heading, at
   speed s: the largest heading and offset over the last 250 s of 700 s, with the shipped
   autopilot and with the hull's full rudder at every speed (no ``rudder_speed`` limit).
8. Heading overshoot: a single port turn of 27-90 deg on the planner's fillet onto a line
   east: how far past east the heading swings, shipped and without the yaw-rate
   feedforward and the LOS intercept cap (``GuidanceGains``); the COLREG judge counts a
   stand-on's port turn of 15 deg.

Each section prints a markdown table (paste into the README).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from usv_interfaces_py.scenario import load_scenario
from usv_sim.cybership2 import ActuatorCommand, CyberShip2
from usv_sim.energy import steady_propeller_speed
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.guidance import GuidanceGains
from usv_sim.simulation import Simulation
from usv_planner.flight import TRACKING_ALLOWANCE_M, vessel_defaults
from usv_planner.smoothing import smooth_path

ROOT = Path(__file__).resolve().parent.parent
DT = 0.05  # [s]
TURN_SPEEDS = (2.5, 5.0)  # [m/s]
RUDDERS_DEG = (2.0, 5.0, 10.0, 20.0, 35.0)
TURN_DURATION = 300.0  # [s]
STEADY_WINDOW = 30.0  # [s] the steady state is the mean over the last STEADY_WINDOW
COUNTER_TARGETS_DEG = (10.0, 22.5, 45.0)
TRACK_SPEEDS = (2.5, 5.0)  # [m/s]
TRACK_TURNS_DEG = (22.5, 45.0)
TRACK_RADII = (100.0, 200.0, 400.0)  # [m]
END_MARGIN = 20.0  # [s] of plan time excluded at the end (the final stop)
PREVIOUS_GAINS = GuidanceGains(lookahead_m=120.0, kp=1.5, td=12.0, rudder_speed=math.inf,
                               rate_feedforward=0.0,
                               max_intercept_deg=math.inf)  # the defaults until 2026-12
#: the shipped gains without the yaw-rate feedforward and the intercept cap (section 8)
UNCAPPED_GAINS = GuidanceGains(rate_feedforward=0.0, max_intercept_deg=math.inf)
FULL_RUDDER = GuidanceGains(rudder_speed=math.inf)  # the shipped gains, no rudder limit
STRAIGHT_SPEEDS = (2.5, 5.0, 7.5)  # [m/s]


def _table(header: list[str], rows: list[list[str]]) -> None:
    print('| ' + ' | '.join(header) + ' |')
    print('|' + '|'.join('---:' for _ in header) + '|')
    for r in rows:
        print('| ' + ' | '.join(r) + ' |')
    print()


def _first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time [s] y reaches ``level`` from below (linear interpolation), nan if never."""
    idx = np.nonzero(y >= level)[0]
    if len(idx) == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    f = (level - y[i - 1]) / (y[i] - y[i - 1])
    return float(t[i - 1] + f * (t[i] - t[i - 1]))


def _fmt(x: float, spec: str = '.1f') -> str:
    return 'never' if not math.isfinite(x) else format(x, spec)


# -- 1. turning ------------------------------------------------------------------------------
def turning(params) -> list[dict]:
    n_steps = int(round(TURN_DURATION / DT))
    n_win = int(round(STEADY_WINDOW / DT))
    out = []
    for u0 in TURN_SPEEDS:
        n0 = steady_propeller_speed(params, u0)
        for d_deg in RUDDERS_DEG:
            d = math.radians(d_deg)
            ship = CyberShip2(params, log_capacity=n_steps)
            ship.set_state((0.0, 0.0, 0.0), (u0, 0.0, 0.0), (n0, n0, d, d, 0.0))
            ship.run(n_steps, DT, ActuatorCommand(n0, n0, d, d, 0.0))
            log = ship.log
            t = np.concatenate(([0.0], log[:, 0]))
            yaw = np.unwrap(np.concatenate(([0.0], log[:, 3])))
            u, v, r = (log[-n_win:, k].mean() for k in (4, 5, 6))
            out.append(dict(u0=u0, rudder=d_deg, t45=_first_crossing(t, yaw, math.radians(45)),
                            u=u, v=v, r=r, drift=math.degrees(math.atan2(-v, u)),
                            radius=math.hypot(u, v) / r if r != 0 else math.inf))
    return out


# -- 2. counter-steer ------------------------------------------------------------------------
def counter_steer(params, u0: float = 5.0) -> list[dict]:
    n0 = steady_propeller_speed(params, u0)
    dmax = params.delta_max
    out = []
    for target_deg in COUNTER_TARGETS_DEG:
        target = math.radians(target_deg)
        ship = CyberShip2(params, log_capacity=0)
        ship.set_state((0.0, 0.0, 0.0), (u0, 0.0, 0.0), (n0, n0, dmax, dmax, 0.0))
        port = ActuatorCommand(n0, n0, dmax, dmax, 0.0)
        yaw_prev, yaw = 0.0, 0.0
        while yaw < target and ship.time < TURN_DURATION:
            ship.step(DT, port)
            yaw += math.remainder(ship.eta[2] - yaw_prev, 2 * math.pi)
            yaw_prev = ship.eta[2]
        t_switch, r_switch = ship.time, ship.nu[2]
        stbd = ActuatorCommand(n0, n0, -dmax, -dmax, 0.0)
        yaw_max = yaw
        t_flip = math.nan
        while ship.time < t_switch + TURN_DURATION:
            ship.step(DT, stbd)
            yaw += math.remainder(ship.eta[2] - yaw_prev, 2 * math.pi)
            yaw_prev = ship.eta[2]
            yaw_max = max(yaw_max, yaw)
            if ship.nu[2] <= 0.0:
                t_flip = ship.time - t_switch
                break
        out.append(dict(target=target_deg, t_switch=t_switch, r_switch=math.degrees(r_switch),
                        t_flip=t_flip, overshoot=math.degrees(yaw_max - target),
                        rudder_at_flip=math.degrees(ship.state[8]), u_at_flip=ship.nu[0]))
    return out


# -- 3. slowing / stopping -------------------------------------------------------------------
def _open_water(sc, start, goal):
    return dataclasses.replace(sc, static_obstacles=np.zeros((0, 3)), vessels=(),
                               start=start, goal=goal)


def slowing(params, sc) -> dict:
    u0, s = 5.0, 2.5
    xs = np.arange(0.0, 4001.0, 100.0)
    rows = np.column_stack([xs / s, xs, np.zeros_like(xs), np.zeros_like(xs),
                            np.full_like(xs, s)])
    sim = Simulation(_open_water(sc, (0.0, 0.0, 0.0, u0), (4000.0, 0.0)), params)
    sim.set_plan(rows)
    dist, p = 0.0, sim.pose[:2].copy()
    slow = dict(t=math.nan, d=math.nan)
    while sim.time < 300.0:
        sim.step()
        q = sim.pose[:2]
        dist += math.hypot(q[0] - p[0], q[1] - p[1])
        p = q.copy()
        if sim.body_velocity[0] <= 1.1 * s:
            slow = dict(t=sim.time, d=dist)
            break

    sim = Simulation(_open_water(sc, (0.0, 0.0, 0.0, u0), (4000.0, 0.0)), params)
    dist, p = 0.0, sim.pose[:2].copy()
    stop = dict(t=math.nan, d=math.nan, u_min=math.nan)
    while sim.time < 600.0:
        sim.step()
        q = sim.pose[:2]
        dist += math.hypot(q[0] - p[0], q[1] - p[1])
        p = q.copy()
        if abs(sim.body_velocity[0]) < 0.1:
            stop = dict(t=sim.time, d=dist)
            break
    t_stop = sim.time
    u_min, drift = math.inf, 0.0
    while sim.time < t_stop + 150.0 - 1e-9:
        sim.step()
        q = sim.pose[:2]
        drift += math.hypot(q[0] - p[0], q[1] - p[1])
        p = q.copy()
        u_min = min(u_min, sim.body_velocity[0])
    stop.update(u_min=u_min, drift=drift)
    return dict(u0=u0, s=s, slow=slow, stop=stop)


# -- 4. path tracking ------------------------------------------------------------------------
def turn_plan(s: float, turn_deg: float, radius: float, lead: float = 200.0,
              tail: float = 400.0, spacing: float = 5.0) -> np.ndarray:
    """Rows (t, x, y, heading, speed): straight along +x, right-hand arc, straight."""
    turn = math.radians(turn_deg)
    k = max(1, int(math.ceil(radius * turn / spacing)))
    phi = np.linspace(0.0, turn, k + 1)  # heading = -phi; centre (lead, -radius)
    arc = np.column_stack([lead + radius * np.sin(phi), -radius + radius * np.cos(phi)])
    end = arc[-1] + tail * np.array([math.cos(-turn), math.sin(-turn)])
    pts = np.vstack([[0.0, 0.0], arc, end])
    seg = np.diff(pts, axis=0)
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))))
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    heading = np.append(heading, heading[-1])
    return np.column_stack([cum / s, pts, heading, np.full(len(pts), s)])


def polyline_distance(points: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance [m] of each point (m, 2) to the plan polyline and the plan time [s] of the
    nearest point on it (vectorised over points x segments)."""
    a, b = rows[:-1, 1:3], rows[1:, 1:3]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(axis=1), 1e-12)
    ap = points[:, None, :] - a[None, :, :]
    f = np.clip((ap * ab[None]).sum(axis=2) / l2, 0.0, 1.0)
    d = np.hypot(*(ap - f[..., None] * ab[None]).transpose(2, 0, 1))
    j = np.argmin(d, axis=1)
    i = np.arange(len(points))
    t = rows[j, 0] + f[i, j] * (rows[j + 1, 0] - rows[j, 0])
    return d[i, j], t


def _flying(params, sc, rows: np.ndarray, gains: GuidanceGains
            ) -> tuple[Simulation, np.ndarray]:
    """A simulation in open water with the ship on the plan ``rows`` at its first speed, the
    plan moved into the middle of the map (the simulator refuses plans off it): (the
    simulation, the moved rows)."""
    rows = rows.copy()
    rows[:, 1:3] += 0.5 * np.array([sc.bounds[0] + sc.bounds[1], sc.bounds[2] + sc.bounds[3]])
    sim = Simulation(_open_water(sc, (*rows[0, 1:3], rows[0, 3], rows[0, 4]),
                                 tuple(rows[-1, 1:3])), params, gains=gains)
    sim.set_plan(rows)
    return sim, rows


def max_distance_flown(params, sc, rows: np.ndarray,
                       gains: GuidanceGains = GuidanceGains()) -> float:
    """Fly the plan ``rows`` (starting on it at its first speed) in open water and return the
    ship's largest distance [m] to it, sampled every 0.5 s, until END_MARGIN s of plan time
    before its end."""
    every = int(round(0.5 / DT))
    t_end = rows[-1, 0]
    sim, rows = _flying(params, sc, rows, gains)
    xy = [sim.pose[:2].copy()]
    k = 0
    while sim.time < t_end - 1e-9:
        sim.step()
        k += 1
        if k % every == 0:
            xy.append(sim.pose[:2].copy())
    d, t_near = polyline_distance(np.array(xy), rows)
    return float(d[t_near < t_end - END_MARGIN].max())


def tracking(params, sc, gains: GuidanceGains = GuidanceGains()) -> dict:
    return {(s, turn, radius): max_distance_flown(params, sc, turn_plan(s, turn, radius), gains)
            for s in TRACK_SPEEDS for turn in TRACK_TURNS_DEG for radius in TRACK_RADII}


# -- 6. the planner's flyable paths ---------------------------------------------------------
#: grid turn sequences on 100 m cells (moves in cells after 5 straight cells, then 12 more)
GRID_SEQUENCES = {'one turn (26.6 deg)': [(2, -1)],
                  '45 deg (two turns)': [(2, -1), (1, -1)],
                  'S-turn': [(2, -1), (1, 0), (2, 1)],
                  'tight S (two knight moves)': [(2, -1), (2, 1)]}
FLY_SPEEDS = (2.5, 5.0, 7.5)  # [m/s]


def grid_sequence(moves, s: float, res: float = 100.0) -> np.ndarray:
    """A grid path (t, x, y, heading, speed) at constant speed: 5 cells east, ``moves``,
    then 12 cells on along the last move."""
    pts = [(res * i, 0.0) for i in range(6)]
    for dx, dy in moves:
        pts.append((pts[-1][0] + res * dx, pts[-1][1] + res * dy))
    d = np.subtract(pts[-1], pts[-2])
    d = d / np.hypot(*d)
    for _ in range(12):
        pts.append((pts[-1][0] + res * d[0], pts[-1][1] + res * d[1]))
    return _rows_through(pts, s)


def _rows_through(pts, s: float) -> np.ndarray:
    """Grid rows (t, x, y, heading, speed) through the points ``pts`` at constant speed
    ``s``, the first row heading along the first leg."""
    h0 = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
    rows = [(0.0, *pts[0], h0, s)]
    for a, b in zip(pts, pts[1:]):
        rows.append((rows[-1][0] + math.dist(a, b) / s, *b,
                     math.atan2(b[1] - a[1], b[0] - a[0]), s))
    return np.array(rows)


def flyable_tracking(params, sc) -> dict:
    """Max distance [m] of the ship to the planner's flyable path (the grid path smoothed
    with fillets of the default radius, usv_planner.flight.vessel_defaults) until
    END_MARGIN s before its end: what the planner's tracking allowance must cover."""
    _, radius = vessel_defaults(params)
    return {(name, s): max_distance_flown(params, sc, smooth_path(grid_sequence(moves, s),
                                                                  radius))
            for name, moves in GRID_SEQUENCES.items() for s in FLY_SPEEDS}, radius


# -- 8. heading overshoot on a single turn --------------------------------------------------
#: single port turns onto an east-going line: (turn [deg], the move in cells before it)
OVERSHOOT_TURNS = ((27, (2, -1)), (45, (1, -1)), (63, (1, -2)), (90, (0, -1)))
OVERSHOOT_SPEEDS = (2.5, 5.0)  # [m/s]


def turn_overshoot(params, sc, move, s: float, gains: GuidanceGains = GuidanceGains()
                   ) -> float:
    """[deg] The heading's largest excursion past east (to port) when the ship flies the
    flyable path of 6 grid ``move`` s then 20 cells east at ``s``: how far past its new
    course a port turn takes it (the judge counts a stand-on's port turn of 15 deg)."""
    _, radius = vessel_defaults(params)
    pts = [(0.0, 0.0)]
    for _ in range(6):
        pts.append((pts[-1][0] + 100.0 * move[0], pts[-1][1] + 100.0 * move[1]))
    for _ in range(20):
        pts.append((pts[-1][0] + 100.0, pts[-1][1]))
    sim, rows = _flying(params, sc, smooth_path(_rows_through(pts, s), radius), gains)
    most = -math.inf
    while sim.time < rows[-1, 0] - END_MARGIN:
        sim.step()
        most = max(most, math.degrees(sim.pose[2]))
    return most


# -- 5. straight line -----------------------------------------------------------------------
def straight_offset(params, sc, s: float, gains: GuidanceGains, duration: float = 700.0,
                    window: float = 250.0) -> float:
    """Largest |offset| [m] from a straight plan over the last ``window`` s, entered 5 m off."""
    return settling(params, sc, s, 5.0, 0.0, gains, duration, window)[1]


# -- 7. a disturbance at speed --------------------------------------------------------------
def settling(params, sc, s: float, y0: float, heading_deg: float, gains: GuidanceGains,
             duration: float = 700.0, window: float = 250.0) -> tuple[float, float]:
    """Largest |heading| [deg] and |offset| [m] over the last ``window`` s of a straight plan
    along +x at ``s`` entered ``y0`` m off at ``heading_deg``."""
    length = s * (duration + 200.0)
    sim = Simulation(_open_water(sc, (0.0, y0, math.radians(heading_deg), s), (1e5, 0.0)),
                     params, gains=gains)
    sim.set_plan(np.array([[0.0, 0.0, 0.0, 0.0, s], [length / s, length, 0.0, 0.0, s]]))
    yaw = off = 0.0
    while sim.time < duration:
        sim.step()
        if sim.time > duration - window:
            yaw = max(yaw, abs(math.degrees(float(sim.pose[2]))))
            off = max(off, abs(float(sim.pose[1])))
    return yaw, off


DISTURBANCES = ((60.0, 0.0), (0.0, 20.0))  # (offset [m], heading [deg]) at entry


def main() -> None:
    params = load_vessel_params()
    lam = params.scale_lambda
    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    print(f'CyberShip II at lambda = {lam:g}: length {params.length * lam:.2f} m, '
          f'n_max {params.n_max / math.sqrt(lam):.2f} rev/s, rudder +-{params.delta_max_deg:g}'
          f' deg at {params.delta_rate_deg_s / math.sqrt(lam):.2f} deg/s '
          f'(full swing {2 * params.delta_max_deg / (params.delta_rate_deg_s / math.sqrt(lam)):.0f}'
          f' s), dt {DT} s\n')

    print(f'## 1. Turning (rudder held {TURN_DURATION:.0f} s; steady = mean of the last '
          f'{STEADY_WINDOW:.0f} s)\n')
    turns = turning(params)
    _table(['u0 [m/s]', 'rudder [deg]', 't to 45 deg [s]', 'u [m/s]', 'v [m/s]', 'r [deg/s]',
            'drift [deg]', 'radius [m]'],
           [[f"{o['u0']:.1f}", f"{o['rudder']:g}", _fmt(o['t45']), f"{o['u']:.2f}",
             f"{o['v']:.2f}", f"{math.degrees(o['r']):.2f}", f"{o['drift']:.1f}",
             f"{o['radius']:.0f}"] for o in turns])

    print('## 2. Counter-steer at 5 m/s (+35 deg until the target yaw, then -35 deg rate '
          'limited)\n')
    counters = counter_steer(params)
    _table(['target [deg]', 't to target [s]', 'r at switch [deg/s]', 't to r = 0 [s]',
            'overshoot [deg]', 'rudder at r = 0 [deg]', 'u at r = 0 [m/s]'],
           [[f"{o['target']:g}", f"{o['t_switch']:.1f}", f"{o['r_switch']:.2f}",
             _fmt(o['t_flip']), f"{o['overshoot']:.1f}", f"{o['rudder_at_flip']:.1f}",
             f"{o['u_at_flip']:.2f}"] for o in counters])

    print('## 3. Slowing and stopping with the shipped guidance (start 5 m/s)\n')
    sl = slowing(params, sc)
    slow, stop = sl['slow'], sl['stop']
    _table(['manoeuvre', 'time [s]', 'distance [m]', 'min u afterwards [m/s]'],
           [[f"plan at {sl['s']:g} m/s: until u <= {1.1 * sl['s']:.2f} m/s", _fmt(slow['t']),
             _fmt(slow['d'], '.0f'), '-'],
            ['no plan (brake): until abs(u) < 0.1 m/s', _fmt(stop['t']), _fmt(stop['d'], '.0f'),
             f"{stop['u_min']:.3f} (drift {stop['drift']:.1f} m in 150 s)"]])

    print('## 4. Max distance to the plan [m] with the shipped LOS guidance '
          f'(200 m, right arc, 400 m; until {END_MARGIN:.0f} s before the plan end)\n')
    track = tracking(params, sc)
    old = tracking(params, sc, PREVIOUS_GAINS)
    g = GuidanceGains()
    print(f'shipped gains (lookahead {g.lookahead_m:g} m, kp {g.kp:g}, td {g.td:g} s) / '
          f'previous (lookahead {PREVIOUS_GAINS.lookahead_m:g} m, kp {PREVIOUS_GAINS.kp:g}, '
          f'td {PREVIOUS_GAINS.td:g} s)\n')
    _table(['speed [m/s]', 'turn [deg]'] + [f'R = {r:g} m' for r in TRACK_RADII],
           [[f'{s:g}', f'{turn:g}'] + [f'{track[s, turn, r]:.1f} / {old[s, turn, r]:.1f}'
                                       for r in TRACK_RADII]
            for s in TRACK_SPEEDS for turn in TRACK_TURNS_DEG])
    ratio = float(np.median([track[k] / old[k] for k in track]))
    print(f'median ratio shipped / previous: {ratio:.2f}\n')

    print('## 5. Straight line entered 5 m off: largest offset over the last 250 s of 700 s '
          '[m], shipped / previous\n')
    _table(['speed [m/s]', 'offset [m]'],
           [[f'{s:g}', f'{straight_offset(params, sc, s, g):.1f} / '
                       f'{straight_offset(params, sc, s, PREVIOUS_GAINS):.1f}']
            for s in STRAIGHT_SPEEDS])

    print('## 6. The planner\'s flyable paths: max distance to the path [m] (grid turns on '
          '100 m cells smoothed with the default fillet radius)\n')
    fly, radius = flyable_tracking(params, sc)
    print(f'fillet radius {radius:.1f} m (2 x the turning radius at 5 m/s); the planner\'s '
          f'tracking allowance is {TRACKING_ALLOWANCE_M:g} m (usv_planner.flight)\n')
    _table(['grid sequence'] + [f'{s:g} m/s' for s in FLY_SPEEDS],
           [[name] + [f'{fly[name, s]:.1f}' for s in FLY_SPEEDS] for name in GRID_SEQUENCES])
    vals = sorted(fly.values())
    print(f'median {float(np.median(vals)):.1f} m, max {vals[-1]:.1f} m\n')

    print('## 7. A disturbance at speed: a straight plan entered 60 m off or 20 deg off its '
          'heading; largest heading [deg] and offset [m] over the last 250 s of 700 s, shipped '
          f'(rudder limited above {g.rudder_speed:g} m/s) / full rudder at every speed\n')
    rows = []
    for sp in STRAIGHT_SPEEDS:
        row = [f'{sp:g}']
        for y0, h0 in DISTURBANCES:
            a, b = settling(params, sc, sp, y0, h0, g), settling(params, sc, sp, y0, h0,
                                                                 FULL_RUDDER)
            row += [f'{a[0]:.1f} / {b[0]:.1f}', f'{a[1]:.1f} / {b[1]:.1f}']
        rows.append(row)
    _table(['speed [m/s]', '60 m off: heading', '60 m off: offset', '20 deg off: heading',
            '20 deg off: offset'], rows)

    print('## 8. Heading overshoot: a single port turn of the flyable path onto a line; the '
          'heading\'s largest excursion past the new course [deg], shipped / without the '
          'yaw-rate feedforward and the intercept cap\n')
    _table(['speed [m/s]'] + [f'{turn} deg' for turn, _ in OVERSHOOT_TURNS],
           [[f'{sp:g}'] + [f'{turn_overshoot(params, sc, move, sp):.1f} / '
                           f'{turn_overshoot(params, sc, move, sp, UNCAPPED_GAINS):.1f}'
                           for _, move in OVERSHOOT_TURNS] for sp in OVERSHOOT_SPEEDS])

    worst = max(track, key=track.get)
    best = min(track, key=track.get)
    r5 = [o for o in turns if o['u0'] == 5.0 and o['rudder'] == RUDDERS_DEG[0]][0]
    r35 = [o for o in turns if o['u0'] == 5.0 and o['rudder'] == RUDDERS_DEG[-1]][0]
    c0 = counters[0]
    print(f'Summary: at 5 m/s {RUDDERS_DEG[0]:g} deg of rudder settles at '
          f'{math.degrees(r5["r"]):.2f} deg/s (R {r5["radius"]:.0f} m), 35 deg at '
          f'{math.degrees(r35["r"]):.2f} deg/s (R {r35["radius"]:.0f} m); counter-steer after '
          f'{c0["target"]:g} deg overshoots {c0["overshoot"]:.1f} deg in {c0["t_flip"]:.1f} s; '
          f'braking from 5 m/s takes {stop["t"]:.0f} s / {stop["d"]:.0f} m; tracking error '
          f'worst {track[worst]:.1f} m (s {worst[0]:g}, turn {worst[1]:g}, R {worst[2]:g}), '
          f'best {track[best]:.1f} m (s {best[0]:g}, turn {best[1]:g}, R {best[2]:g}).')


if __name__ == '__main__':
    main()
