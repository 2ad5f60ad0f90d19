#!/usr/bin/env python3
"""Write the ship-scale scenario files (SPEC §6 "Scale"): workspaces, encounter suite, test data.

    PYTHONPATH=. python scripts/make_scenarios.py            # writes every file, prints the table
    PYTHONPATH=. python scripts/make_scenarios.py --check    # only checks, writes nothing

Deterministic (no randomness). Every vessel is put on a collision course with the USV: if the
USV flew the straight start-goal line at a constant cruise speed V_usv from the start, it would
be at the meeting point M at t_m = |M - start| / V_usv; the vessel's start is computed
backwards, P0 = M - v_vessel * t_m * (cos h, sin h), and the script asserts that the two
centres are < 1 m apart at t_m. It also asserts the layout rules of the brief: island radii,
passage widths (edge to edge, between islands and between an island and the bounds), start and
goal clearance from islands, and that each vessel's approach (t in [0, t_m]) keeps its hull at
least ``TRACK_CLEARANCE`` m off every island edge.

Routes round islands (SPEC §8: a vessel sailing through an island is a scenario bug): a vessel
whose straight track, over the whole run (t in [0, ``T_RUN``], inside the bounds), would come
within ``TRACK_CLEARANCE`` of an island (hull half-length included) gets a route that leaves
its line *after* the meeting point (at least ``AFTER_MEET_M`` past it), goes round the island
on the side away from the island's centre, or the side the ship names (``round_sides``, to keep
out of the USV's own way round it) (45 deg off the line, parallel to it abeam of the island at
``TRACK_CLEARANCE + ROUTE_SLACK`` off its edge, 45 deg back) and rejoins the line, once per
island in the way (two detours that would overlap are joined abeam to abeam), then goes on
along the line (a last leg of ``REJOIN_LEG_M``). The meeting point and its time are unchanged
(the route is the straight line up to there; the script asserts the vessel is still < 1 m from
the USV at t_m).
Then it asserts (:func:`check_track_clear`) that every vessel's track (the route polyline,
extended along its last leg, as far as it sails in ``T_RUN`` and while inside the bounds) keeps
its hull ``TRACK_CLEARANCE`` off every island edge. The test data (``test/data``, the recorded
bags' scenarios) are exempt and unchanged: their tracks are only reported.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

RES = 100.0                      # [m per cell]
START_SPEED = 5.0                # [m/s]
PLANNER_MARGIN = 100.0           # [m] what the planner adds (half hull + tracking allowance)
TRACK_CLEARANCE = 100.0          # [m] vessel hull to island edge, over the whole run
T_RUN = 4000.0                   # [s] how long a vessel's track is checked (bench time limit)
ROUTE_SLACK = 50.0               # [m] a route round an island passes this beyond the clearance
REJOIN_LEG_M = 200.0             # [m] a route's last leg: along the line after rejoining it
AFTER_MEET_M = 100.0             # [m] a route leaves the vessel's line at least this past M
MIN_PASSAGE = 600.0              # [m] edge to edge, workspaces
SHIP_DOMAIN = [('t_sample', '60.0', '[s] eq. 13-14'),
               ('r_min', '150.0', '[m]'),
               ('dislimit', '500.0', '[m]'),
               ('blue_scale', '1.5', ''),
               ('green_scale', '2.0', ''),
               ('p_red', '1.0', ''),
               ('p_blue', '0.5e-4', ''),
               ('p_green', '0.25e-4', ''),
               ('usv_safety_distance', '50.0', '[m] SD of eq. 10-11'),
               ('side_ratio', '0.5', 'side = clamp(0.5 V t, r_min, Dislimit): longer ahead')]
WEIGHTS = ('{energy: 0.3, time: 0.2, collision: 1.0, delta_teta: 0.1, penalty_collision: 1.0, '
           'penalty_stop: 0.01}')
# A stop step waits stop_duration [s]; at 10 m cells 2 s was one normal step's time (10 m at
# 5 m/s). With 100 m cells a step takes 20 s, so the stop keeps that ratio (and 15 stops can
# wait 300 s, about the time a 5 m/s vessel's domain takes to pass a point).
STOP_DURATION = 20.0
GOAL_TOLERANCE = 75.0  # [m] < one cell: the grid point nearest the goal (one on the grid: itself)


@dataclass
class Ship:
    """A vessel placed on a collision course: it is at ``meet`` when the USV is."""

    id: int
    kind: str                 # comment: head-on, crossing from starboard, ...
    meet: tuple[float, float]  # meeting point on the USV's straight line [m]
    heading_deg: float
    speed: float              # [m/s]
    length: float             # [m]
    beam: float               # [m]
    # filled in by place()
    t_meet: float = 0.0
    x: float = 0.0
    y: float = 0.0
    # island index -> 'port' or 'starboard': which way the route goes round it after M
    # (default: away from the island's centre)
    round_sides: dict[int, str] = field(default_factory=dict)
    route: list[tuple[float, float]] = field(default_factory=list)  # waypoints [m]
    route_note: str = ''


@dataclass
class World:
    name: str
    path: str                 # relative to ROOT
    header: list[str]         # comment lines (without '# ')
    bounds: tuple[float, float, float, float]
    start: tuple[float, float]
    goal: tuple[float, float]
    islands: list[tuple[float, float, float]]
    ships: list[Ship]
    usv_speed: float = 5.0    # the cruise speed the vessels are timed for [m/s]
    optimizer: str = ''       # optimizer block (YAML text)
    vessel_params: str = 'cybership2.yaml'
    vessel_params_comment: str = ''
    passage_rule: bool = True  # check MIN_PASSAGE between every pair of islands
    radius_rule: tuple[float, float] | None = (150.0, 400.0)
    start_clearance: float = 800.0
    edge_margin: float = 500.0  # start and goal at least this far inside the bounds [m]
    strait: tuple[int, int] | None = None  # islands that form a strait >= MIN_PASSAGE wide
    route_rule: bool = True   # routes round islands and the whole-run track check
    notes: list[str] = field(default_factory=list)


def usv_at(w: World, t: float) -> tuple[float, float]:
    (sx, sy), (gx, gy) = w.start, w.goal
    d = math.hypot(gx - sx, gy - sy)
    s = w.usv_speed * t
    return sx + (gx - sx) * s / d, sy + (gy - sy) * s / d


def ship_at(s: Ship, t: float) -> tuple[float, float]:
    h = math.radians(s.heading_deg)
    return s.x + s.speed * t * math.cos(h), s.y + s.speed * t * math.sin(h)


def place(w: World) -> None:
    """Compute each vessel's start backwards from its meeting point and check the claim."""
    (sx, sy), (gx, gy) = w.start, w.goal
    for s in w.ships:
        if s.t_meet < 0:  # placed directly (test data scaled from the 1 km files)
            continue
        mx, my = s.meet
        # the meeting point must be on the straight start-goal line
        cross = (gx - sx) * (my - sy) - (gy - sy) * (mx - sx)
        assert abs(cross) / math.hypot(gx - sx, gy - sy) < 1e-6, (w.name, s.id, 'meet off line')
        s.t_meet = math.hypot(mx - sx, my - sy) / w.usv_speed
        h = math.radians(s.heading_deg)
        s.x = round(mx - s.speed * s.t_meet * math.cos(h), 1)
        s.y = round(my - s.speed * s.t_meet * math.sin(h), 1)
        if w.route_rule:
            route_round_islands(w, s)
        ux, uy = usv_at(w, s.t_meet)
        vx, vy = route_at(s, s.t_meet)
        miss = math.hypot(ux - vx, uy - vy)
        assert miss < 1.0, (w.name, s.id, f'misses by {miss:.2f} m')


def _line_frame(s: Ship):
    """The vessel's straight line: start, unit direction, unit left normal."""
    h = math.radians(s.heading_deg)
    return (s.x, s.y), (math.cos(h), math.sin(h)), (-math.sin(h), math.cos(h))


def route_round_islands(w: World, s: Ship) -> None:
    """Give ``s`` a route round every island its straight line (past the meeting point, as
    far as it sails in ``T_RUN``) passes within the clearance of (module docstring)."""
    (px, py), (dx, dy), (nx, ny) = _line_frame(s)
    s_meet = s.speed * s.t_meet
    s_end = s.speed * T_RUN
    need = s.length / 2 + TRACK_CLEARANCE + ROUTE_SLACK  # centre line to island edge
    detours = []
    for i, (cx, cy, r) in enumerate(w.islands):
        a = (cx - px) * dx + (cy - py) * dy  # along the line
        c = (cx - px) * nx + (cy - py) * ny  # left of it
        R = r + need
        hit = r + need - ROUTE_SLACK  # the line comes within TRACK_CLEARANCE
        if abs(c) >= hit:
            continue
        half = math.sqrt(hit * hit - c * c)
        if a + half < s_meet or a - half > s_end:
            continue  # wholly before the meeting (the approach check covers it) or beyond the run
        detours.append((a, c, R, i))
    route = []
    notes = []
    last_end = -math.inf
    for a, c, R, i in sorted(detours):
        # the side it deviates to: away from the centre (on the line: starboard) unless the
        # ship says which (to keep the route out of the USV's way round the island)
        side = {'port': 1.0, 'starboard': -1.0}.get(s.round_sides.get(i, ''),
                                                    -1.0 if c >= 0 else 1.0)
        lat = c + side * R  # passes R from the centre
        o = abs(lat)
        wps = [(a - R - o, 0.0), (a - R, lat), (a + R, lat), (a + R + o, 0.0)]
        if route and wps[0][0] < last_end:
            # it would leave the line before the previous detour rejoins it: go from the
            # previous one's abeam leg straight to this one's (both islands stay R away, as
            # long as the abeam legs do not overlap along the line)
            assert wps[1][0] >= route[-2][0], (w.name, s.id, f'island {i}: too close to the '
                                               'previous island for a route round both')
            route = route[:-1]
            wps = wps[1:]
        assert wps[0][0] >= s_meet + AFTER_MEET_M, (
            w.name, s.id, f'island {i}: its detour would leave the line '
            f'{s_meet + AFTER_MEET_M - wps[0][0]:.0f} m before {AFTER_MEET_M:g} m past the '
            'meeting point')
        last_end = wps[-1][0]
        route += wps
        notes.append(f'island {i} ({abs(lat):.0f} m to {"port" if lat > 0 else "starboard"} '
                     'of its line)')
    if route:  # a last leg along the line: the route goes on along it (usv_sim.traffic)
        route.append((route[-1][0] + REJOIN_LEG_M, 0.0))
    s.route = [(round(px + al * dx + la * nx, 1), round(py + al * dy + la * ny, 1))
               for al, la in route]
    if notes:
        s.route_note = ('route: leaves its line after the meeting to go round ' +
                        ', '.join(notes) + ', then rejoins it')


def polyline(s: Ship) -> list[tuple[float, float]]:
    """Start, route waypoints and a point far along the last leg (as usv_sim.traffic)."""
    pts = [(s.x, s.y)] + [p for p in s.route]
    if len(pts) >= 2:
        (ax, ay), (bx, by) = pts[-2], pts[-1]
        L = math.hypot(bx - ax, by - ay)
        d = ((bx - ax) / L, (by - ay) / L)
    else:
        h = math.radians(s.heading_deg)
        d = (math.cos(h), math.sin(h))
    far = 1.0e6
    return pts + [(pts[-1][0] + d[0] * far, pts[-1][1] + d[1] * far)]


def truncate(pts, length: float) -> list[tuple[float, float]]:
    """The polyline ``pts`` cut at arc length ``length`` [m]."""
    out = [pts[0]]
    left = length
    for a, b in zip(pts, pts[1:]):
        L = math.hypot(b[0] - a[0], b[1] - a[1])
        if L >= left:
            f = left / L if L > 0 else 0.0
            out.append((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))
            return out
        out.append(b)
        left -= L
    return out


def route_at(s: Ship, t: float) -> tuple[float, float]:
    """Where the vessel is at t [s] on its route (at its speed)."""
    return truncate(polyline(s), s.speed * t)[-1]


def clip_segment(a, b, bounds):
    """The part of segment a-b inside ``bounds`` (x0, x1, y0, y1), or None (Liang-Barsky)."""
    x0, x1, y0, y1 = bounds
    dx, dy = b[0] - a[0], b[1] - a[1]
    lo, hi = 0.0, 1.0
    for p, q in ((-dx, a[0] - x0), (dx, x1 - a[0]), (-dy, a[1] - y0), (dy, y1 - a[1])):
        if p == 0:
            if q < 0:
                return None
            continue
        t = q / p
        if p < 0:
            lo = max(lo, t)
        else:
            hi = min(hi, t)
        if lo > hi:
            return None
    return (a[0] + lo * dx, a[1] + lo * dy), (a[0] + hi * dx, a[1] + hi * dy)


def track_clearance(pts, length: float, islands, bounds) -> tuple[float, int | None]:
    """(smallest hull-to-island-edge distance [m], that island) along the polyline ``pts``
    while inside ``bounds``, for a hull ``length`` [m] long (its half-length counts)."""
    best, which = math.inf, None
    for a, b in zip(pts, pts[1:]):
        seg = clip_segment(a, b, bounds)
        if seg is None:
            continue
        for i, isl in enumerate(islands):
            d = segment_edge_distance(seg[0], seg[1], isl) - length / 2
            if d < best:
                best, which = d, i
    return best, which


def check_track_clear(name: str, vid: int, pts, length: float, islands, bounds) -> float:
    """Assert the track ``pts`` keeps the hull ``TRACK_CLEARANCE`` off every island edge
    (inside ``bounds``); return the clearance [m]."""
    clear, i = track_clearance(pts, length, islands, bounds)
    assert clear >= TRACK_CLEARANCE, (name, vid, f'track comes within {clear:.0f} m of island '
                                      f'{i} (hull to edge; need {TRACK_CLEARANCE:g} m)')
    return clear


def run_track(s: Ship) -> list[tuple[float, float]]:
    """The vessel's track over the run: its route polyline as far as it sails in T_RUN."""
    return truncate(polyline(s), s.speed * T_RUN)


def edge_distance(p: tuple[float, float], isl: tuple[float, float, float]) -> float:
    return math.hypot(p[0] - isl[0], p[1] - isl[1]) - isl[2]


def segment_edge_distance(a, b, isl) -> float:
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    f = 0.0 if L2 == 0 else max(0.0, min(1.0, ((isl[0] - ax) * dx + (isl[1] - ay) * dy) / L2))
    return math.hypot(ax + f * dx - isl[0], ay + f * dy - isl[1]) - isl[2]


def check(w: World) -> list[str]:
    """Assert the layout rules; return lines describing passages and track clearances."""
    x0, x1, y0, y1 = w.bounds
    info = []
    for label, p in (('start', w.start), ('goal', w.goal)):
        m = w.edge_margin
        assert x0 + m <= p[0] <= x1 - m and y0 + m <= p[1] <= y1 - m, (w.name, label)
        for i, isl in enumerate(w.islands):
            d = edge_distance(p, isl)
            assert d >= w.start_clearance, (w.name, label, i, d)
    if w.radius_rule:
        for i, (_, _, r) in enumerate(w.islands):
            assert w.radius_rule[0] <= r <= w.radius_rule[1], (w.name, i, r)
    if w.passage_rule:
        gaps = []
        for i, a in enumerate(w.islands):
            for j in range(i + 1, len(w.islands)):
                b = w.islands[j]
                gaps.append((math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2], i, j))
            for side, g in (('x_min', a[0] - a[2] - x0), ('x_max', x1 - a[0] - a[2]),
                            ('y_min', a[1] - a[2] - y0), ('y_max', y1 - a[1] - a[2])):
                gaps.append((g, i, side))
        gaps.sort()
        for g, i, j in gaps:
            assert g >= MIN_PASSAGE, (w.name, 'passage', i, j, round(g))
        info.append('narrowest passages: ' + ', '.join(
            f'{i}-{j} {g:.0f} m' for g, i, j in gaps[:3]))
    # the straight start-goal line is blocked by at least one island (workspaces)
    blocked = [i for i, isl in enumerate(w.islands)
               if segment_edge_distance(w.start, w.goal, isl) < 0]
    if w.passage_rule:
        assert blocked, (w.name, 'the straight line is not blocked')
    if blocked:
        info.append(f'islands on the straight line: {blocked}')
    if w.strait:
        a, b = (w.islands[i] for i in w.strait)
        width = math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2]
        assert width >= MIN_PASSAGE, (w.name, 'strait', width)
        info.append(f'strait {width:.0f} m wide')
    for s in w.ships:
        if s.t_meet < 0:  # test data: reported only
            if w.islands:
                run_clear = track_clearance(run_track(s), s.length, w.islands, w.bounds)[0]
                info.append(f'vessel {s.id}: over {T_RUN:g} s its track clears islands by '
                            f'{run_clear:.0f} m (hull; test data, not checked)')
            continue
        clear = min((segment_edge_distance((s.x, s.y), s.meet, isl) - s.length / 2
                     for isl in w.islands), default=math.inf)
        assert clear >= TRACK_CLEARANCE, (w.name, s.id, 'approach too close to an island',
                                          round(clear))
        # the whole run (t in [0, T_RUN], inside the bounds), along its route
        if w.route_rule:
            run_clear = check_track_clear(w.name, s.id, run_track(s), s.length, w.islands,
                                          w.bounds)
        else:
            run_clear = track_clearance(run_track(s), s.length, w.islands, w.bounds)[0]
        s_note = (f'; over {T_RUN:g} s by {run_clear:.0f} m'
                  + (f' ({len(s.route)} route waypoints)' if s.route else ''))
        if w.islands:
            info.append(f'vessel {s.id}: approach clears islands by {clear:.0f} m (hull)'
                        f'{s_note}')
        # the USV must not start inside a vessel's planning domain (red + margin)
        ux, uy = w.start
        d0 = math.hypot(ux - s.x, uy - s.y)
        assert d0 > domain_reach(s, w) , (w.name, s.id, 'USV starts in the domain', round(d0))
    return info


def domain_reach(s: Ship, w: World) -> float:
    """Largest red-domain extent [m] from the vessel's centre, with the planner's margin."""
    vt = s.speed * 60.0
    fore = max(vt if vt < 500 else 1000 - vt, 150.0)
    side = min(max(vt, 150.0), 500.0)
    return max(fore + s.length / 2, side + s.beam / 2) + 50.0 + PLANNER_MARGIN


def fmt(v: float) -> str:
    return f'{v:.1f}'


def render(w: World) -> str:
    x0, x1, y0, y1 = w.bounds
    out = [f'# {line}' if line else '#' for line in w.header]
    out.append('#')
    out.append('# Generated by scripts/make_scenarios.py (edit that, not this file).')
    if any(s.t_meet >= 0 for s in w.ships):
        out.append('# Timing: each vessel is at its meeting point M when a USV flying the '
                   'straight start-goal')
        out.append(f'# line at {w.usv_speed:g} m/s from the start is: t_m = |M - start| / V_usv, '
                   f'vessel start = M - v t_m (cos h,')
        out.append('# sin h); the script asserts the centres are < 1 m apart at t_m.')
    for s in w.ships:
        if s.t_meet < 0:
            continue
        out.append(f'#   vessel {s.id}: {s.kind};')
        out.append(f'#     {s.length:g} m, {s.speed:g} m/s, heading {s.heading_deg:g} deg, meets '
                   f'the USV at ({s.meet[0]:g}, {s.meet[1]:g}) at t_m = {s.t_meet:.1f} s')
        if s.route_note:
            out.append(f'#     {s.route_note}')
    for n in w.notes:
        out.append(f'# {n}')
    out.append(f'name: {w.name}')
    out.append(f'bounds: {{x_min: {fmt(x0)}, x_max: {fmt(x1)}, y_min: {fmt(y0)}, '
               f'y_max: {fmt(y1)}}}   # [m], ENU map frame')
    out.append(f'grid_resolution: {fmt(RES)}                                   # [m per cell]')
    out.append(f'start: {{x: {fmt(w.start[0])}, y: {fmt(w.start[1])}, heading_deg: 0.0, '
               f'speed: {fmt(START_SPEED)}}}   # [m], [deg CCW from +x], [m/s]')
    out.append(f'goal: {{x: {fmt(w.goal[0])}, y: {fmt(w.goal[1])}}}')
    out.append(f'vessel_params: {w.vessel_params}{w.vessel_params_comment}')
    if w.islands:
        out.append('static_obstacles:            # [x, y, radius] in metres')
        for x, y, r in w.islands:
            out.append(f'  - [{fmt(x)}, {fmt(y)}, {fmt(r)}]')
    else:
        out.append('static_obstacles: []        # open water')
    out.append('vessels:                     # x, y [m], heading [deg], speed [m/s], '
               'length, beam [m]')
    for s in w.ships:
        out.append(f'  - {{id: {s.id}, x: {fmt(s.x)}, y: {fmt(s.y)}, heading_deg: '
                   f'{fmt(s.heading_deg)}, speed: {fmt(s.speed)}, length: {fmt(s.length)}, '
                   f'beam: {fmt(s.beam)}' + (', route: [' + ', '.join(
                       f'[{fmt(x)}, {fmt(y)}]' for x, y in s.route) + ']' if s.route else '')
                   + f'}}   # {s.kind}')
    out.append('ship_domain:                 # eq. 12-15 and §4.4, sized for ships (SPEC §6)')
    for k, v, c in SHIP_DOMAIN:
        pad = ' ' * max(1, 27 - len(f'  {k}: {v}'))
        out.append(f'  {k}: {v}' + (f'{pad}# {c}' if c else ''))
    out.append(f'weights: {WEIGHTS}')
    out.append(w.optimizer.rstrip())
    return '\n'.join(out) + '\n'


def paper_optimizer(population: int) -> str:
    return f"""optimizer:                   # §4.1, §5, §6.1
  population: {population}
  iterations: 10000
  alpha: 1.0
  beta_start: 1.0
  beta_end: 2.0
  evaporation: 0.5
  q: 0.5
  tau0: 0.5
  n_deposit: 3
  n_q: 3
  n_best: 3
  stop_duration: {STOP_DURATION}        # [s] one stop = one 100 m step at 5 m/s (was 2 s at 10 m)
  goal_tolerance: {GOAL_TOLERANCE}        # [m] plans end at the grid point nearest the goal (arrival is
                              # judged within one hull length; a plan that ended sqrt(5) cells
                              # short left the ship stopped in the way of an overtaking vessel)
"""


# --------------------------------------------------------------------------------------------
# Workspaces (paper §6.1, Tables 1-2), 10 km square, start (500, 5000), goal (9500, 5000)

WS_HEADER_COMMON = [
    'Ship scale (SPEC §6): CyberShip II at 1:70 is 87.9 m x 20.3 m and turns on >= 106 m, so the',
    'world is ~10 km square on 100 m cells (the paper\'s ~100 x 100 points); islands 150-400 m in',
    'radius, every passage between islands (and island to bounds) >= 600 m edge to edge (the',
    'planner adds ~100 m to each island: half the hull plus a tracking allowance), start and goal',
    '>= 800 m from any island edge. The paper does not publish its obstacle positions; this',
    'layout is ours (today\'s 1 km layout x 10, islands moved off the vessels\' lanes).',
]


def workspace1() -> World:
    w = World(
        name='workspace1', path='config/workspace1.yaml',
        header=['Workspace 1 (paper §6.1, Table 1): 9 static obstacles, 4 moving vessels, '
                'population 30.'] + WS_HEADER_COMMON +
               ['The straight start-goal line is blocked by island 4 (0-based); vessels: '
                'head-on (1), crossing', 'from starboard (2), crossing from port (3), a slow '
                'vessel ahead to overtake (4).'],
        bounds=(0.0, 10000.0, 0.0, 10000.0), start=(500.0, 5000.0), goal=(9500.0, 5000.0),
        islands=[(2000.0, 5600.0, 400.0), (3000.0, 4200.0, 400.0), (4400.0, 6600.0, 300.0),
                 (4400.0, 3600.0, 300.0), (6000.0, 5150.0, 400.0), (6800.0, 3000.0, 400.0),
                 (7200.0, 6800.0, 400.0), (8300.0, 4100.0, 400.0), (8800.0, 6000.0, 300.0)],
        ships=[
            # V1 and V4 go round island 4 on its north side: the USV's way round it is south
            Ship(1, 'head-on, from the goal side, beyond the blocking island',
                 (7600.0, 5000.0), 180.0, 2.5, 250.0, 42.0, round_sides={4: 'starboard'}),
            Ship(2, 'crossing from starboard (from the south, heading north)',
                 (3800.0, 5000.0), 90.0, 4.5, 120.0, 20.0),
            Ship(3, 'crossing from port (from the north, heading south)',
                 (5000.0, 5000.0), -90.0, 3.5, 150.0, 25.0),
            Ship(4, 'slower vessel ahead on the line, to overtake',
                 (2700.0, 5000.0), 0.0, 2.0, 60.0, 10.0, round_sides={4: 'port'}),
        ],
        optimizer=paper_optimizer(30))
    return w


def workspace2() -> World:
    w = World(
        name='workspace2', path='config/workspace2.yaml',
        header=['Workspace 2 (paper Table 2): 15 static obstacles, 7 moving vessels, '
                'population 50.'] + WS_HEADER_COMMON +
               ['The straight line is blocked by island 5 (0-based; island 2 with the planner '
                'margin). '
                'Vessels: head-on (1), '
                'nearly head-on (6),', 'crossing from starboard (2, 5), crossing from port '
                '(3, 7) and one to overtake (4).'],
        bounds=(0.0, 10000.0, 0.0, 10000.0), start=(500.0, 5000.0), goal=(9500.0, 5000.0),
        islands=[(1800.0, 4300.0, 350.0), (2500.0, 6000.0, 400.0), (3300.0, 4600.0, 300.0),
                 (4000.0, 3200.0, 400.0), (4200.0, 6500.0, 400.0), (5200.0, 5200.0, 400.0),
                 (5600.0, 2500.0, 400.0), (5600.0, 7500.0, 400.0), (6500.0, 4200.0, 350.0),
                 (7200.0, 5800.0, 400.0), (7800.0, 3000.0, 350.0), (8200.0, 7000.0, 300.0),
                 (8600.0, 4200.0, 350.0), (3000.0, 2300.0, 300.0), (1500.0, 7500.0, 400.0)],
        ships=[
            Ship(1, 'head-on, from the goal side', (7700.0, 5000.0), 180.0, 2.0, 300.0, 50.0),
            Ship(2, 'crossing from starboard (from the south-south-west)',
                 (2800.0, 5000.0), 80.0, 4.0, 100.0, 17.0),
            Ship(3, 'crossing from port (from the north-north-east)',
                 (6000.0, 5000.0), -100.0, 4.0, 180.0, 30.0),
            Ship(4, 'slower vessel ahead on the line, to overtake',
                 (2200.0, 5000.0), 0.0, 2.0, 70.0, 12.0),
            Ship(5, 'crossing from starboard (from the south-east)',
                 (6900.0, 5000.0), 135.0, 3.0, 150.0, 25.0),
            # V6 goes round island 1 on its north side: round the south side its route turned
            # back across the USV's way a few hundred seconds after the meeting
            Ship(6, 'nearly head-on, 25 deg off reciprocal (on the starboard bow)',
                 (4200.0, 5000.0), 155.0, 2.5, 120.0, 20.0, round_sides={1: 'starboard'}),
            Ship(7, 'crossing from port (from the north-west)',
                 (4600.0, 5000.0), -45.0, 3.5, 90.0, 15.0),
        ],
        optimizer=paper_optimizer(50))
    return w


# --------------------------------------------------------------------------------------------
# Encounter suite: open water 6 km x 4 km (61 x 41 points), the USV's line y = 2000

ENC_BOUNDS = (0.0, 6000.0, 0.0, 4000.0)
ENC_Y = 2000.0


def _enc(case: str, v_usv: float, header: list[str], ships: list[Ship],
         start_x: float = 500.0, islands=(), notes=()) -> World:
    tag = 'v2p5' if v_usv == 2.5 else 'v5'
    name = f'{case}_{tag}'
    return World(
        name=name, path=f'config/encounters/{name}.yaml',
        header=[f'Encounter suite: {case}, timed for a USV cruising at {v_usv:g} m/s.'] + header +
               ['Open water unless stated; 6 km x 4 km on 100 m cells. The start speed is 5 m/s in '
                'every file;', 'the timing assumes the USV cruises at the speed in the file name.'],
        bounds=ENC_BOUNDS, start=(start_x, ENC_Y), goal=(5500.0, ENC_Y),
        islands=list(islands), ships=ships, usv_speed=v_usv, optimizer=paper_optimizer(30),
        passage_rule=False, radius_rule=None, start_clearance=500.0, notes=list(notes),
        strait=(0, 1) if islands else None)


def encounters() -> list[World]:
    out = []
    for v in (2.5, 5.0):
        fast = v == 5.0
        mx = 3000.0 if fast else 2000.0  # meeting points ~500-600 s after the start
        out.append(_enc('headon', v, ['A vessel comes down the USV\'s line from the goal.'],
                        [Ship(1, 'head-on', (mx, ENC_Y), 180.0, 5.0, 200.0, 33.0)]))
        out.append(_enc('crossing_starboard', v, [
            'A vessel crosses from the USV\'s right (from the south, heading north).'],
            [Ship(1, 'crossing from starboard', (mx, ENC_Y), 90.0, 4.0, 150.0, 25.0)]))
        out.append(_enc('crossing_port', v, [
            'A vessel crosses from the USV\'s left (from the north, heading south).'],
            [Ship(1, 'crossing from port', (mx, ENC_Y), -90.0, 3.0, 100.0, 17.0)]))
        # overtaking: 1000 m gap closing at 2.5 m/s (v5), 600 m closing at 0.5 m/s (v2p5)
        out.append(_enc('overtaking', v, [
            'The USV overtakes a slow vessel ahead on its line.'],
            [Ship(1, 'slower vessel ahead, to overtake', (2500.0 if fast else 3500.0, ENC_Y),
                  0.0, 2.5 if fast else 2.0, 80.0, 14.0)]))
        # overtaken: the USV starts at x = 1500 so the fast vessel starts inside the bounds,
        # 3000 m (v5) / 1960 m (v2p5) behind it
        out.append(_enc('overtaken', v, [
            'A fast vessel comes up from behind on the USV\'s line.'],
            [Ship(1, 'overtaking the USV from behind', (3500.0 if fast else 2200.0, ENC_Y),
                  0.0, 7.5 if fast else 7.0, 120.0, 20.0)], start_x=1500.0))
        out.append(_enc('fast_crosser', v, [
            'A fast ferry crosses from starboard at 8 m/s.'],
            [Ship(1, 'fast crossing from starboard', (2000.0 if fast else 1500.0, ENC_Y), 90.0,
                  8.0, 60.0, 10.0)]))
        d = 300.0 if fast else 150.0  # 60 s apart at the USV's speed
        out.append(_enc('three_ships', v, [
            'Head-on plus two crossers, converging on the USV\'s line within 120 s: the',
            'starboard crosser 60 s before the head-on vessel, the port crosser 60 s after.'],
            [Ship(1, 'head-on', (mx, ENC_Y), 180.0, 3.0, 250.0, 42.0),
             Ship(2, 'crossing from starboard', (mx - d, ENC_Y), 90.0, 5.0, 100.0, 17.0),
             Ship(3, 'crossing from port', (mx + d, ENC_Y), -90.0, 4.0, 150.0, 25.0)]))
        out.append(_enc('strait', v, [
            'Two islands (radius 900 m, reaching past the bounds) leave an 800 m strait at',
            'x = 3000 that the USV must pass through; a vessel crosses the strait from its',
            'starboard bow (from the south-east, heading 150 deg) and meets the USV in it.'],
            [Ship(1, 'crossing from starboard inside the strait', (3000.0, ENC_Y), 150.0, 3.0,
                  80.0, 14.0)],
            islands=[(3000.0, ENC_Y + 400.0 + 900.0, 900.0),
                     (3000.0, ENC_Y - 400.0 - 900.0, 900.0)]))
    return out


# --------------------------------------------------------------------------------------------
# Test data (test/data): today's 300 m / 700 m worlds x 10 on 100 m cells, same encounters


def _testdata(name: str, header: list[str], bounds, start, goal, islands, ships, opt) -> World:
    w = World(name=name, path=f'test/data/{name}.yaml', header=header, bounds=bounds,
              start=start, goal=goal, islands=islands, ships=ships, optimizer=opt,
              vessel_params_comment='   # found in the package config/',
              passage_rule=False, radius_rule=None, start_clearance=0.0, edge_margin=0.0,
              route_rule=False)
    for s in ships:
        s.t_meet = -1.0
    return w


def _direct(id_, kind, x, y, hdg, v, length, beam) -> Ship:
    s = Ship(id_, kind, (x, y), hdg, v, length, beam)
    s.x, s.y = x, y
    return s


SMALL_OPT = """optimizer: {{population: {pop}, iterations: 30, n_q: 2, n_best: 2, stop_duration: 20.0,
           goal_tolerance: 75.0}}
"""


def testdata() -> list[World]:
    out = []
    common = ['3 km x 3 km (31 x 31 points), two islands, small optimizer settings so a replan '
              'takes milliseconds.',
              'Ship scale (SPEC §6): today\'s 300 m world x 10, 100 m cells, ship-sized domain.']
    isl = [(1100.0, 2000.0, 250.0), (2000.0, 950.0, 250.0)]
    for name, line, ship in (
            ('headon', 'Head-on: a vessel comes down the start-goal line from the goal.',
             _direct(1, 'head-on', 2900.0, 1550.0, 180.0, 3.0, 150.0, 25.0)),
            ('crossing', 'Crossing: a vessel crosses the start-goal line from starboard when '
             'the USV gets there.', _direct(1, 'crossing from starboard', 1500.0, 400.0, 90.0,
                                            3.0, 120.0, 20.0)),
            ('overtaking', 'Overtaking: a slow vessel ahead on the start-goal line.',
             _direct(1, 'slow vessel ahead', 700.0, 1500.0, 0.0, 2.0, 100.0, 17.0))):
        out.append(_testdata(
            name, [f'Test encounter ({name}) for the planner\'s recorded-bag regression tests '
                   '(test/test_replay.py).', line] + common,
            (0.0, 3000.0, 0.0, 3000.0), (200.0, 1500.0), (2800.0, 1500.0), list(isl), [ship],
            SMALL_OPT.format(pop=12)))
    out.append(_testdata(
        'closed_loop',
        ['Closed-loop integration test (test/test_closed_loop.py): open water with one island '
         'off the line', 'and one vessel crossing well ahead of the USV (it is past the line '
         '~130 s before the USV gets', 'there), on 100 m cells for the 88 m CyberShip II '
         'prototype. The trip is 1.4 km (~280 s at', '5 m/s) so that it ends inside the '
         "test's 400 s sim time limit. Small optimizer settings so a", 'replan takes '
         'milliseconds.'],
        (0.0, 2000.0, 0.0, 1500.0), (300.0, 750.0), (1700.0, 750.0), [(900.0, 1250.0, 150.0)],
        [_direct(1, 'crossing well ahead', 1500.0, 300.0, 90.0, 4.0, 100.0, 17.0)],
        SMALL_OPT.format(pop=16)))
    return out


def all_worlds() -> list[World]:
    return [workspace1(), workspace2()] + encounters() + testdata()


def print_table(worlds: list[World]) -> None:
    print(f'{"scenario":<28} {"vessel":>6} {"kind":<44} {"v [m/s]":>7} {"L [m]":>6} '
          f'{"t_m [s]":>8} {"meeting point":>18} {"start":>20}')
    for w in worlds:
        for s in w.ships:
            if s.t_meet < 0:
                continue
            print(f'{w.name:<28} {s.id:>6} {s.kind[:44]:<44} {s.speed:>7.1f} {s.length:>6.0f} '
                  f'{s.t_meet:>8.1f} {str(s.meet):>18} {str((s.x, s.y)):>20}')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--check', action='store_true', help='check only, write nothing')
    args = ap.parse_args(argv)
    worlds = all_worlds()
    for w in worlds:
        place(w)
        for line in check(w):
            print(f'{w.name}: {line}')
        if not args.check:
            p = ROOT / w.path
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(render(w))
    print_table(worlds)
    if not args.check:
        print(f'wrote {len(worlds)} files')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
