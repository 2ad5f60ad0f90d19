"""An independent evaluator of the paper's objective (issue #10: a cross-check of the kernels).

Written from the paper's equations (§4.2-4.8, eq. 12-20) and the team's readings (SPEC §5,
the README's "Our readings of the paper", the docstrings of ``usv_interfaces_py/domain.py``
and ``usv_interfaces_py/scenario.py``), not from the kernels: it takes the raw ``Scenario``
and a path's rows ``(t [s], x [m], y [m], heading [rad], speed [m/s])`` and recomputes every
term with plain Python and numpy. It imports nothing from ``usv_planner`` and nothing from
``usv_interfaces_py.domain``: the ship domain is re-derived from eq. 12-14 here, the islands'
rings from #10 item 5, the normalisation from the straight start-goal line. None of the
kernels' precomputed inputs (packed vessels, zone-rate tables, ``obj_w``, S1/S2) are used.

The one input taken as given is the vessel model's energy table (``power_W[mode]`` [W],
``accel_J[from, to]`` [J]), which the tests compute with ``usv_sim.energy.speed_mode_energy``
from the scenario's vessel-parameter file, as the planner does.

Readings written down here (each from SPEC §5 / README):

* a step ``k`` goes from row ``k-1`` to row ``k`` at the speed of row ``k``; a stop (speed 0)
  keeps its position and lasts ``optimizer.stop_duration``; a move lasts its length / speed;
* energy = sum over steps of power[mode] dt + accel[previous mode, mode] + turn_energy[mode]
  |delta heading| [deg] (#10 item 2), row 0's speed being the start's mode;
* time = arrival time (F2); DeltaTeta (eq. 16) = (1/45) sum |theta_k - theta_{k-1}| [deg],
  wrapped to [0, 180], over consecutive rows (row 0 carries the start heading);
* stop time (eq. 19) = the time spent in stop steps [s];
* Sigma P_i C_i (eq. 18): every vessel moves at constant velocity from its scenario pose at
  t = 0; its domain is an ellipse aligned with its heading reaching ``fore`` ahead and
  ``stern`` astern of its centre and ``side`` abeam (eq. 12-14, side = clamp(side_ratio V t,
  r_min, Dislimit); plus half its length (fore/stern) or beam (side) and the USV's safety
  distance on every axis; plus V * time_margin_s fore and stern); red = inside (p_red), blue =
  inside the ellipse scaled by blue_scale about its centre, green by green_scale. A step is
  sampled at fractions j/substeps (j = 1..substeps), each sample standing for dt/substeps [s];
  vessels' probabilities add up; islands (optimizer.island_zones): an island of radius R is
  blue out to R + blue_scale SD and green out to R + green_scale SD (SD =
  usv_safety_distance), the islands' P at a point is the largest ring met (not a sum), and a
  stop samples its point for the whole step;
* OF = W1 S1 E + W2 S2 T + W3 SumPC + W4 DeltaTeta + W_collision SumPC + W_stop stop time
  (eq. 17 + eq. 20 read as a sum), S1 = 1/(2 E_ref), S2 = 1/(2 T_ref), T_ref = |goal - start|
  / 5 m/s with the scenario's start and goal, E_ref = power at 5 m/s x T_ref.
"""

from __future__ import annotations

import math

import numpy as np

#: The paper's speed modes [m/s] (§3): stop, decelerate, normal, accelerate; the order of
#: the energy table's rows and columns.
PAPER_SPEED_MODES = (0.0, 2.5, 5.0, 7.5)
#: The normal speed [m/s] of the straight reference line (S1, S2).
NORMAL_SPEED = 5.0
#: A sample closer than this to a zone's boundary (relative, or metres for the islands) is
#: counted in ``near_boundary``: there the two sides may round differently.
_TIE = 1e-9


def vessel_domain_extents(speed: float, length: float, beam: float, domain
                          ) -> tuple[float, float, float]:
    """(fore, stern, side) [m] of a vessel's domain from eq. 12-14 and SPEC §5's readings."""
    t = domain.t_sample
    vt = speed * t
    # eq. 13
    if vt < domain.dislimit:
        r_fore = vt
    else:
        r_fore = 2.0 * domain.dislimit - vt
    # eq. 12
    sd_fore = r_fore if r_fore >= domain.r_min else domain.r_min
    # eq. 14 (literal: no r_min floor below Dislimit)
    sd_stern = vt if vt < domain.dislimit else domain.r_min
    # the unstated side extent: clamp(side_ratio V t, r_min, Dislimit)
    side = domain.side_ratio * vt
    if side < domain.r_min:
        side = domain.r_min
    if side > domain.dislimit:
        side = domain.dislimit
    sd = domain.usv_safety_distance
    slip = speed * domain.time_margin_s  # planning-only schedule-slip margin, fore and aft
    return (sd_fore + length / 2.0 + sd + slip,
            sd_stern + length / 2.0 + sd + slip,
            side + beam / 2.0 + sd)


def role_ellipses(vessel, extents, domain):
    """The planning domain of a vessel with a COLREG ``role`` as ellipses ``(fore, stern,
    side, starboard_shift)`` [m], re-derived from SPEC §8 and the docstring of
    ``usv_interfaces_py/colregs.py`` (not its code): no role, the symmetric domain; a held
    stand-on vessel, its hull plus the safety distance (and margin) only; otherwise the
    symmetric domain and one more ellipse moving with the vessel -- give-way crossing: from
    its centre to 5 x t_sample x its speed (at most 3.5 m/s) beyond its fore extent; stand-on
    acting: 5 x t_sample x its speed (not capped) astern; head-on: the symmetric ellipse
    widened by half its side extent, its centre moved half a side extent to starboard (its
    port edge stays, its starboard edge moves out by one side extent); head-on wide: the same
    port edge, the starboard edge at twice the side extent or 1,100 m, whichever is wider."""
    fore, stern, side = extents
    role = getattr(vessel, 'role', '')
    if role == 'stand_on_hold':
        sd = domain.usv_safety_distance
        return [(vessel.length / 2.0 + sd, vessel.length / 2.0 + sd, vessel.beam / 2.0 + sd,
                 0.0)]
    out = [(fore, stern, side, 0.0)]
    if role == 'crossing_give_way':  # the speed capped at 3.5 m/s
        out.append((fore + min(vessel.speed, 3.5) * 5.0 * domain.t_sample, 0.0, side, 0.0))
    elif role == 'stand_on_act':  # not capped
        out.append((0.0, stern + vessel.speed * 5.0 * domain.t_sample, side, 0.0))
    elif role == 'head_on':
        out.append((fore, stern, 1.5 * side, 0.5 * side))
    elif role == 'head_on_wide':  # port edge at -side, starboard edge at max(2 side, 1.1 km)
        edge = max(2.0 * side, 1100.0)
        out.append((fore, stern, (edge + side) / 2.0, (edge - side) / 2.0))
    return out


def _vessel_zone(px, py, t, vessel, extents, domain, counter):
    """P of one vessel's zone at point (px, py) [m] and time t [s]; counts the zone met.
    ``extents`` (fore, stern, side[, starboard_shift]) [m]."""
    fore, stern, side = extents[:3]
    shift = extents[3] if len(extents) > 3 else 0.0
    ch, sh = math.cos(vessel.heading), math.sin(vessel.heading)
    vx, vy = vessel.x + vessel.speed * ch * t, vessel.y + vessel.speed * sh * t
    rel_x, rel_y = px - vx, py - vy
    along = rel_x * ch + rel_y * sh  # [m] ahead of the vessel's centre
    across = -rel_x * sh + rel_y * ch + shift  # [m] to the port side of the ellipse's centre
    centre = (fore - stern) / 2.0  # the ellipse's centre, ahead of the vessel
    half_len = (fore + stern) / 2.0  # semi-axis along track
    for zone, scale, p in (('red', 1.0, domain.p_red), ('blue', domain.blue_scale, domain.p_blue),
                           ('green', domain.green_scale, domain.p_green)):
        lhs = ((along - centre) / (scale * half_len)) ** 2 + (across / (scale * side)) ** 2
        if abs(lhs - 1.0) < _TIE:
            counter['near_boundary'] += 1
        if lhs <= 1.0:
            counter['vessel_' + zone] += 1
            return p
    return 0.0


def _island_zone(px, py, islands, domain, counter):
    """The islands' P at (px, py) [m]: the largest ring met (#10 item 5)."""
    sd = domain.usv_safety_distance
    best = 0.0
    met = 0
    for ox, oy, r in islands:
        dist = math.hypot(px - ox, py - oy)
        counter['min_island_clearance_m'] = min(counter['min_island_clearance_m'], dist - r)
        for edge in (r + domain.blue_scale * sd, r + domain.green_scale * sd):
            if abs(dist - edge) < _TIE * max(1.0, edge):
                counter['near_boundary'] += 1
        if dist <= r + domain.blue_scale * sd:
            best = max(best, domain.p_blue)
            met += 1
        elif dist <= r + domain.green_scale * sd:
            best = max(best, domain.p_green)
            met += 1
    if met > 1:
        counter['island_overlap'] += 1
    if best == domain.p_blue and best > 0.0:
        counter['island_blue'] += 1
    elif best > 0.0:
        counter['island_green'] += 1
    return best


def _mode_of(speed: float) -> int:
    for i, s in enumerate(PAPER_SPEED_MODES):
        if abs(speed - s) <= 1e-12:
            return i
    raise ValueError(f'speed {speed!r} m/s is none of the speed modes {PAPER_SPEED_MODES}')


def objective_from_equations(scenario, rows, power_W, accel_J) -> dict:
    """Every term of the objective of the path ``rows`` in ``scenario``, from the equations.

    ``rows`` is ``(n + 1, 5)``: t [s], x [m], y [m], heading [rad], speed [m/s]; row 0 is the
    start. Of the time column only row 0's is used (the start time; the vessels are at their
    scenario poses at t = 0): each step's time is recomputed from its length and speed
    (``times`` in the result, for the caller to compare with the path's stamps).

    Returns a dict with the ``PlanResult`` names (``objective``, ``energy_J``,
    ``travel_time_s``, ``sum_PiCi``, ``delta_teta``, ``stop_time_s``, ``distance_m``) and the
    parts: ``pici_vessels`` (and ``pici_per_vessel``), ``pici_islands``, ``times``, ``e_ref``,
    ``t_ref``, ``s1``, ``s2``, ``cf`` (eq. 17), ``penalty`` (eq. 20), ``red`` (a sample in a
    vessel's red zone), and ``samples``: counts of samples per zone (``vessel_red/blue/green``,
    ``island_blue/green``), of samples in two or more vessels' zones (``vessel_overlap``, where
    the sum reading matters) or islands' rings (``island_overlap``, where the largest-ring
    reading matters), ``near_boundary`` and ``min_island_clearance_m``.
    """
    rows = np.asarray(rows, dtype=np.float64)
    power_W = np.asarray(power_W, dtype=np.float64)
    accel_J = np.asarray(accel_J, dtype=np.float64)
    dom = scenario.ship_domain
    opt = scenario.optimizer
    w = scenario.weights
    substeps = int(opt.substeps)
    turn_J = [float(q) for q in opt.turn_energy]
    islands = [tuple(float(q) for q in o) for o in np.asarray(scenario.static_obstacles)
               .reshape(-1, 3)] if opt.island_zones else []
    vessels = list(scenario.vessels)
    extents = [role_ellipses(v, vessel_domain_extents(v.speed, v.length, v.beam, dom), dom)
               for v in vessels]
    counter = {'vessel_red': 0, 'vessel_blue': 0, 'vessel_green': 0, 'island_blue': 0,
               'island_green': 0, 'island_overlap': 0, 'vessel_overlap': 0,
               'near_boundary': 0, 'min_island_clearance_m': math.inf}

    energy = 0.0
    pc_vessel = [0.0] * len(vessels)
    pc_islands = 0.0
    turn_deg_total = 0.0
    stop_time = 0.0
    distance = 0.0
    t = float(rows[0, 0])
    times = [t]
    prev_mode = _mode_of(rows[0, 4])
    for k in range(1, len(rows)):
        x0, y0, h0 = rows[k - 1, 1], rows[k - 1, 2], rows[k - 1, 3]
        x1, y1, h1, v = rows[k, 1], rows[k, 2], rows[k, 3], rows[k, 4]
        mode = _mode_of(v)
        length = math.hypot(x1 - x0, y1 - y0)
        if mode == 0:
            if length != 0.0:
                raise ValueError(f'row {k}: a stop that moves {length} m')
            dt = float(opt.stop_duration)
            stop_time += dt
        else:
            dt = length / v
            distance += length
        # heading change [deg], wrapped to [0, 180]
        dh = math.degrees(abs(math.atan2(math.sin(h1 - h0), math.cos(h1 - h0))))
        turn_deg_total += dh
        # energy (eq. 4-9 through the vessel model, + speed change, + turn)
        energy += power_W[mode] * dt + accel_J[prev_mode, mode] + turn_J[mode] * dh
        # eq. 18: vessels, sampled at fractions j / substeps of the step
        for j in range(1, substeps + 1):
            f = j / substeps
            sx, sy, st = x0 + f * (x1 - x0), y0 + f * (y1 - y0), t + f * dt
            met = 0
            for i, (vessel, ellipses) in enumerate(zip(vessels, extents)):
                for ext in ellipses:  # a role's extension prices its zones too
                    p = _vessel_zone(sx, sy, st, vessel, ext, dom, counter)
                    pc_vessel[i] += p * dt / substeps  # vessels' probabilities add up
                    met += p > 0.0
            if met > 1:
                counter['vessel_overlap'] += 1
        # eq. 18: islands' rings
        if islands:
            if mode == 0:
                pc_islands += _island_zone(x0, y0, islands, dom, counter) * dt
            else:
                for j in range(1, substeps + 1):
                    f = j / substeps
                    pc_islands += _island_zone(x0 + f * (x1 - x0), y0 + f * (y1 - y0), islands,
                                               dom, counter) * dt / substeps
        t += dt
        times.append(t)
        prev_mode = mode

    travel_time = t - float(rows[0, 0])
    pc_vessels = sum(pc_vessel)
    pici = pc_vessels + pc_islands
    delta_teta = turn_deg_total / 45.0  # eq. 16
    sx, sy = scenario.start[0], scenario.start[1]
    gx, gy = scenario.goal
    t_ref = math.hypot(gx - sx, gy - sy) / NORMAL_SPEED
    e_ref = power_W[_mode_of(NORMAL_SPEED)] * t_ref
    s1, s2 = 1.0 / (2.0 * e_ref), 1.0 / (2.0 * t_ref)
    cf = w.energy * s1 * energy + w.time * s2 * travel_time + w.collision * pici \
        + w.delta_teta * delta_teta  # eq. 17, S3 = S4 = 1
    penalty = w.penalty_collision * pici + w.penalty_stop * stop_time  # eq. 20 as a sum
    return {
        'objective': cf + penalty, 'energy_J': energy, 'travel_time_s': travel_time,
        'sum_PiCi': pici, 'delta_teta': delta_teta, 'stop_time_s': stop_time,
        'distance_m': distance, 'pici_vessels': pc_vessels,
        'pici_per_vessel': pc_vessel, 'pici_islands': pc_islands,
        'times': np.array(times), 'e_ref': e_ref, 't_ref': t_ref, 's1': s1, 's2': s2,
        'cf': cf, 'penalty': penalty, 'red': counter['vessel_red'] > 0, 'samples': counter,
    }
