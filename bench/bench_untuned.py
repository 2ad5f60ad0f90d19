"""Benchmark: the closed loop on random worlds nobody tuned for (SPEC §6 envelope).

Run: .venv/bin/python bench/bench_untuned.py [--world-seeds 0-39] [--out out/untuned]
     [--run] [--seeds 0-1] [--workers 2] [--scheduler local|serial|ADDRESS] [--retries 1]

Writes one scenario file per world seed to ``--out`` (``untuned_NNNN.yaml``; each is read back
with ``usv_interfaces_py.scenario.load_scenario``), and with ``--run`` flies the closed loop
over them with :func:`bench_closed_loop.closed_loop` (the planner node's defaults; ``--seeds``
are the planner's seeds) and prints the safe-arrival table, a per-category count and one line
per unsafe run with the simulator's events (kind, time, USV position, vessel id or island
index). The runs go through ``usv_tools.batch`` as bench_closed_loop's do (a dask
LocalCluster by default; a run that still fails after its retries is listed, exit code 1).

The envelope (everything drawn from ``numpy.random.default_rng(world_seed)``):

* workspace: square, side uniform in 6-14 km rounded to 100 m, ``grid_resolution`` 100 m
  (the grid suits CyberShip II at 1:70, SPEC §6);
* start and goal: uniform in the bounds at least ``EDGE_MARGIN`` inside, start-goal distance
  at least max(3 km, 0.4 x side); start heading uniform in [0, 360) deg; start speed 5 m/s (as
  every existing file); the "cruise speed" the encounters are timed for is 2.5 or 5 m/s (half
  each), the two variants of the encounter suite;
* islands: count uniform in 0-20, radius uniform 150-400 m, centre uniform; an island is
  redrawn (up to ``ISLAND_TRIES`` times, then the world keeps fewer) unless every passage
  edge to edge (island-island and island-bounds) is >= 440 m (5 hull lengths) and start and
  goal are >= ``START_CLEARANCE`` from its edge;
* vessels: count uniform in 0-10, length uniform 50-300 m, beam = length / 6, speed uniform
  2-8 m/s (see the kinds), kind drawn from ``KINDS``: timed encounters meet a USV that flies
  the straight start-goal line at the cruise speed at a meeting point M at a uniform fraction
  0.15-0.85 of the line (start = M - v t_m (cos h, sin h), as scripts/make_scenarios.py does):
  head-on (reciprocal +- 15 deg), crossing from starboard / port (30-150 deg off the USV's
  course), overtaking (the USV overtakes: course +- 10 deg, speed 2 m/s to cruise - 0.3),
  overtaken (course +- 10 deg, speed cruise + 1.5 to 8 m/s); untimed traffic: uniform
  position in the bounds, uniform heading, speed 2-8 m/s. A vessel is redrawn (up to
  ``VESSEL_TRIES`` times, else left out) if it starts out of bounds, with its hull within
  ``HULL_ISLAND_CLEARANCE`` of an island, or with the USV's start inside its domain plus the
  planner's margin and 100 m; a timed vessel also if its approach (start to M) or M itself
  passes within ``HULL_ISLAND_CLEARANCE`` (hull) of an island.
* vessels sail straight, but an island on their way is rounded with a ``route``
  (the format supports it; the simulator's traffic follows it, the planner sees only the
  tracks: position and velocity): the leg that would reach an island within
  ``ROUTE_HORIZON_S`` is replaced by three waypoints around the island's far side of the
  line (``_detour``); if the route still touches an island the vessel is redrawn.

Everything else (ship domain, weights, optimizer) is ``config/workspace1.yaml``'s.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'bench'))

import bench_closed_loop  # noqa: E402
from bench_closed_loop import (COUNTS, closed_loop, parse_seeds, print_failures,  # noqa: E402
                               run_batch, _closest_hull)
from usv_interfaces_py.domain import ship_domain_axes  # noqa: E402
from usv_interfaces_py.scenario import load_scenario  # noqa: E402
from usv_planner.parameters import default  # noqa: E402
from usv_tools import batch  # noqa: E402

RES = 100.0
SIDE_KM = (6.0, 14.0)
EDGE_MARGIN = 500.0          # [m] start / goal inside the bounds
START_CLEARANCE = 500.0      # [m] start / goal to any island edge
MIN_PASSAGE = 440.0          # [m] 5 hull lengths, island-island and island-bounds, edge to edge
ISLANDS = (0, 20)
ISLAND_R = (150.0, 400.0)
ISLAND_TRIES = 300
VESSELS = (0, 10)
V_LENGTH = (50.0, 300.0)
V_SPEED = (2.0, 8.0)
CRUISE = (2.5, 5.0)
START_SPEED = 5.0
VESSEL_TRIES = 60
HULL_ISLAND_CLEARANCE = 100.0  # [m] a vessel's hull to an island edge (start, approach, route)
PLANNER_MARGIN = 100.0       # [m] what the planner adds (half hull + tracking allowance)
ROUTE_HORIZON_S = 6000.0     # [s] how far ahead a vessel's way is kept off the islands
KINDS = (('head-on', 0.15), ('crossing from starboard', 0.2), ('crossing from port', 0.2),
         ('overtaking (USV overtakes)', 0.1), ('overtaken (USV is overtaken)', 0.1),
         ('untimed traffic', 0.25))
FAIL_KINDS = ('collision', 'grounding', 'margin', 'red_zone')


def _workspace_text() -> tuple[str, str, str]:
    """ship_domain, weights and optimizer blocks of config/workspace1.yaml, verbatim."""
    lines = (ROOT / 'config' / 'workspace1.yaml').read_text().splitlines()
    blocks, cur = {}, None
    for ln in lines:
        if ln and not ln[0].isspace() and not ln.startswith('#'):
            cur = ln.split(':')[0]
            blocks[cur] = [ln]
        elif cur is not None and ln.startswith(' '):
            blocks[cur].append(ln)
    return tuple('\n'.join(blocks[k]) for k in ('ship_domain', 'weights', 'optimizer'))


def _seg_dist(a, b, c) -> float:
    """Distance from point c to segment ab."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    L2 = dx * dx + dy * dy
    f = 0.0 if L2 == 0 else max(0.0, min(1.0, ((c[0] - ax) * dx + (c[1] - ay) * dy) / L2))
    return math.hypot(ax + f * dx - c[0], ay + f * dy - c[1])


def _domain_reach(speed: float, length: float, beam: float) -> float:
    fore, stern, side = ship_domain_axes(speed, length, beam, 60.0, 150.0, 500.0, 50.0, 0.5)
    return max(fore, stern, side) + PLANNER_MARGIN


def _first_hit(p, d, length, islands, clear):
    """The first island (index, along-distance) that the ray p + s d (s in [0, length])
    brings within ``clear`` of its edge, or None."""
    best = None
    for i, (cx, cy, r) in enumerate(islands):
        R = r + clear
        wx, wy = cx - p[0], cy - p[1]
        along = wx * d[0] + wy * d[1]
        off = wx * d[1] - wy * d[0]          # signed: > 0 centre to the right of the ray
        if abs(off) >= R:
            continue
        s_in = along - math.sqrt(R * R - off * off)
        if s_in > length or along + math.sqrt(R * R - off * off) < 0:
            continue
        if best is None or s_in < best[1]:
            best = (i, max(s_in, 0.0), off)
    return best


def _detour(p, d, dist, islands, clear):
    """Waypoints that take a vessel from p along d for ``dist`` metres around every island on
    the way (three waypoints per island, on the side of the line away from its centre)."""
    route = []
    left = dist
    for _ in range(12):
        hit = _first_hit(p, d, left, islands, clear)
        if hit is None:
            return route
        i, _, off = hit
        cx, cy, r = islands[i]
        R = r + clear
        rd = 1.5 * R                          # corner waypoints: >= R / sqrt(2) x 1.5 off
        n = (-d[1], d[0]) if off > 0 else (d[1], -d[0])  # away from the centre
        # along-track coordinate of the centre on the ray
        a = (cx - p[0]) * d[0] + (cy - p[1]) * d[1]
        base = (p[0] + a * d[0], p[1] + a * d[1])   # foot of the centre on the line
        back = min(rd, a)                    # never behind p
        w1 = (base[0] - back * d[0], base[1] - back * d[1])
        w2 = (cx + n[0] * rd, cy + n[1] * rd)
        w3 = (base[0] + rd * d[0], base[1] + rd * d[1])
        w4 = (w3[0] + d[0] * 1000.0, w3[1] + d[1] * 1000.0)  # so the last leg keeps d
        route += [w1, w2, w3, w4]
        left -= math.hypot(w4[0] - p[0], w4[1] - p[1])
        p = w4
        if left <= 0:
            return route
    return None


def _path_clear(pts, islands, clear) -> bool:
    for a, b in zip(pts[:-1], pts[1:]):
        for cx, cy, r in islands:
            if _seg_dist(a, b, (cx, cy)) < r + clear:
                return False
    return True


def generate(world_seed: int) -> dict:
    """One random world (a dict with the scenario fields and a description per vessel)."""
    rng = np.random.default_rng(world_seed)
    side = round(rng.uniform(*SIDE_KM) * 10) * 100.0
    lo, hi = EDGE_MARGIN, side - EDGE_MARGIN
    min_d = max(3000.0, 0.4 * side)
    while True:
        start = tuple(np.round(rng.uniform(lo, hi, 2), -1))
        goal = tuple(np.round(rng.uniform(lo, hi, 2), -1))
        D = math.hypot(goal[0] - start[0], goal[1] - start[1])
        if D >= min_d:
            break
    heading0 = float(round(rng.uniform(0, 360)))
    cruise = float(rng.choice(CRUISE))
    n_isl = int(rng.integers(ISLANDS[0], ISLANDS[1] + 1))
    islands = []
    for _ in range(n_isl):
        for _ in range(ISLAND_TRIES):
            r = round(float(rng.uniform(*ISLAND_R)), -1)
            cx, cy = (round(float(v), -1) for v in rng.uniform(0, side, 2))
            if min(cx - r, side - cx - r, cy - r, side - cy - r) < MIN_PASSAGE:
                continue
            if any(math.hypot(cx - x, cy - y) - r - q < MIN_PASSAGE for x, y, q in islands):
                continue
            if any(math.hypot(cx - p[0], cy - p[1]) - r < START_CLEARANCE for p in (start, goal)):
                continue
            islands.append((cx, cy, r))
            break
    psi = math.atan2(goal[1] - start[1], goal[0] - start[0])
    u = (math.cos(psi), math.sin(psi))
    vessels = []
    n_ves = int(rng.integers(VESSELS[0], VESSELS[1] + 1))
    names, probs = zip(*KINDS)
    for vid in range(1, n_ves + 1):
        kind = str(rng.choice(names, p=np.array(probs) / sum(probs)))
        for _ in range(VESSEL_TRIES):
            L = round(float(rng.uniform(*V_LENGTH)))
            B = round(L / 6.0, 1)
            v = round(float(rng.uniform(*V_SPEED)), 1)
            meet = t_m = None
            if kind == 'untimed traffic':
                x, y = (float(q) for q in rng.uniform(0, side, 2))
                h = float(rng.uniform(-math.pi, math.pi))
            else:
                f = float(rng.uniform(0.15, 0.85))
                meet = (start[0] + f * D * u[0], start[1] + f * D * u[1])
                t_m = f * D / cruise
                if kind == 'head-on':
                    h = psi + math.pi + math.radians(rng.uniform(-15, 15))
                elif kind == 'crossing from starboard':
                    h = psi + math.radians(rng.uniform(30, 150))
                elif kind == 'crossing from port':
                    h = psi - math.radians(rng.uniform(30, 150))
                elif kind.startswith('overtaking'):
                    h = psi + math.radians(rng.uniform(-10, 10))
                    v = round(float(rng.uniform(2.0, max(2.0, cruise - 0.3))), 1)
                else:
                    h = psi + math.radians(rng.uniform(-10, 10))
                    v = round(float(rng.uniform(cruise + 1.5, 8.0)), 1)
                x = meet[0] - v * t_m * math.cos(h)
                y = meet[1] - v * t_m * math.sin(h)
            x, y = round(x, 1), round(y, 1)
            if not (0 <= x <= side and 0 <= y <= side):
                continue
            clear = L / 2 + HULL_ISLAND_CLEARANCE
            if any(math.hypot(x - cx, y - cy) < r + clear for cx, cy, r in islands):
                continue
            if math.hypot(x - start[0], y - start[1]) < _domain_reach(v, L, B) + 100.0:
                continue
            d = (math.cos(h), math.sin(h))
            route = []
            if meet is not None:
                if not _path_clear([(x, y), meet], islands, clear):
                    continue
                # the timing of the approach (start to M) is exact: detour only after M
                rest = _detour(meet, d, v * ROUTE_HORIZON_S - v * t_m, islands, clear)
                if rest is None:
                    continue
                if rest:
                    route = [(round(meet[0], 1), round(meet[1], 1))] + rest
            else:
                rest = _detour((x, y), d, v * ROUTE_HORIZON_S, islands, clear)
                if rest is None:
                    continue
                route = rest
            route = [(round(a, 1), round(c, 1)) for a, c in route]
            if route and not _path_clear([(x, y)] + route, islands, clear * 0.999):
                continue
            hd = math.degrees(math.atan2(d[1], d[0]))
            vessels.append(dict(id=vid, x=x, y=y, heading_deg=round(hd, 1), speed=v, length=L,
                                beam=B, route=route, kind=kind,
                                meet=None if meet is None else (round(meet[0]), round(meet[1])),
                                t_m=None if t_m is None else round(t_m, 1)))
            break
    return dict(name=f'untuned_{world_seed:04d}', world_seed=world_seed, side=side, start=start,
                goal=goal, heading_deg=heading0, cruise=cruise, islands=islands,
                islands_asked=n_isl, vessels=vessels, vessels_asked=n_ves, D=D)


def render(w: dict) -> str:
    sd, wt, opt = _workspace_text()
    s = w['side']
    out = [f'# Untuned world {w["world_seed"]} (bench/bench_untuned.py; random within SPEC §6).',
           f'# {s / 1000:g} km square on 100 m cells; start-goal {w["D"]:.0f} m; start heading '
           f'{w["heading_deg"]:g} deg; encounters timed for a USV cruising at {w["cruise"]:g} '
           'm/s on the straight start-goal line.',
           f'# islands {len(w["islands"])} (asked {w["islands_asked"]}), vessels '
           f'{len(w["vessels"])} (asked {w["vessels_asked"]}).']
    for v in w['vessels']:
        tm = (f', meets the USV at {v["meet"]} at t_m = {v["t_m"]} s' if v['meet'] else '')
        rt = f', route of {len(v["route"])} waypoints round islands' if v['route'] else ''
        out.append(f'#   vessel {v["id"]}: {v["kind"]}, {v["length"]} m, {v["speed"]} m/s'
                   f'{tm}{rt}')
    out += [f'name: {w["name"]}',
            f'bounds: {{x_min: 0.0, x_max: {s:.1f}, y_min: 0.0, y_max: {s:.1f}}}',
            f'grid_resolution: {RES:.1f}',
            f'start: {{x: {w["start"][0]:.1f}, y: {w["start"][1]:.1f}, heading_deg: '
            f'{w["heading_deg"]:.1f}, speed: {START_SPEED:.1f}}}',
            f'goal: {{x: {w["goal"][0]:.1f}, y: {w["goal"][1]:.1f}}}',
            'vessel_params: cybership2.yaml']
    if w['islands']:
        out.append('static_obstacles:')
        out += [f'  - [{x:.1f}, {y:.1f}, {r:.1f}]' for x, y, r in w['islands']]
    else:
        out.append('static_obstacles: []')
    if w['vessels']:
        out.append('vessels:')
        for v in w['vessels']:
            route = ''
            if v['route']:
                route = ', route: [' + ', '.join(f'[{a:.1f}, {c:.1f}]' for a, c in v['route']) + ']'
            out.append(f'  - {{id: {v["id"]}, x: {v["x"]:.1f}, y: {v["y"]:.1f}, heading_deg: '
                       f'{v["heading_deg"]:.1f}, speed: {v["speed"]:.1f}, length: '
                       f'{v["length"]:.1f}, beam: {v["beam"]:.1f}{route}}}   # {v["kind"]}')
    else:
        out.append('vessels: []')
    out += [sd, wt, opt]
    return '\n'.join(out) + '\n'


def write_worlds(seeds, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ws in seeds:
        w = generate(ws)
        p = out_dir / f'{w["name"]}.yaml'
        p.write_text(render(w))
        sc = load_scenario(p)  # validates
        assert len(sc.vessels) == len(w['vessels']) and len(sc.static_obstacles) == len(
            w['islands']), p
        (out_dir / f'{w["name"]}.json').write_text(json.dumps(w, indent=1))
        paths.append(p)
    return paths


def default_opts(time_limit: float, time_margin: float = default('time_margin'),
                 colregs: bool = default('colregs')) -> dict:
    """bench_closed_loop's defaults (the planner node's: usv_planner.parameters)."""
    return dict(algorithm=default('algorithm'), iterations=default('iterations'),
                period=default('replan_period'), commit_horizon=default('commit_horizon'),
                replace_margin=default('replace_margin'), deviation=default('deviation_limit'),
                margin=None, turn_radius=None, escape_scale=default('escape_scale'),
                time_limit=time_limit, tracker_noise=(0.0, 0.0), time_margin=time_margin,
                colregs=colregs)


def time_limit_for(path: Path, base: float) -> float:
    """``base`` or, on long trips, usv_demo's automatic limit (twice the straight start-goal
    line at 2.5 m/s)."""
    sc = load_scenario(path)
    D = math.hypot(sc.goal[0] - sc.start[0], sc.goal[1] - sc.start[1])
    return max(base, 2.0 * D / 2.5)


def _job(args):
    t0 = time.perf_counter()
    s = closed_loop(*args)
    s['wall_s'] = time.perf_counter() - t0
    s['time_limit_s'] = args[2]['time_limit']
    return s


def categories(s: dict) -> list[str]:
    out = [c for c in COUNTS if s[c]]
    if not s['reached_goal']:
        out.append('time limit (goal not reached)')
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--world-seeds', nargs='+', default=['0-39'], help='e.g. 0-39 or 3,7')
    ap.add_argument('--out', default='out/untuned')
    ap.add_argument('--run', action='store_true', help='fly the closed loop over the worlds')
    ap.add_argument('--seeds', nargs='+', default=['0-1'], help="planner seeds")
    ap.add_argument('--time-limit', type=float, default=4000.0,
                    help='[s of sim time] at least; longer trips get usv_demo\'s automatic '
                    'limit (2 D / 2.5 m/s)')
    ap.add_argument('--time-margin', type=float, default=default('time_margin'),
                    help='[s] the planner\'s schedule-slip margin (Replanner time_margin_s)')
    ap.add_argument('--colregs', choices=('on', 'off'), default='on',
                    help='plan with COLREG roles (on, the planner node\'s default) or the '
                         'paper\'s symmetric domains (off)')
    batch.add_arguments(ap)
    ap.add_argument('--json', default=None, help='write every run summary here (JSON lines: '
                    'as the runs end, then rewritten in job order)')
    a = ap.parse_args(argv)
    if why := batch.check_arguments(a):
        ap.error(why)
    out = Path(a.out) if Path(a.out).is_absolute() else ROOT / a.out
    wseeds = parse_seeds(a.world_seeds)
    paths = write_worlds(wseeds, out)
    print(f'wrote {len(paths)} worlds to {out}', file=sys.stderr)
    print('| world | side [km] | start-goal [m] | cruise [m/s] | islands | vessels (kinds) |')
    print('|---|---|---|---|---|---|')
    for p in paths:
        w = json.loads(p.with_suffix('.json').read_text())
        kinds = Counter(v['kind'].split(' (')[0] for v in w['vessels'])
        print(f'| {w["world_seed"]} | {w["side"] / 1000:g} | {w["D"]:.0f} | {w["cruise"]:g} | '
              f'{len(w["islands"])} | {len(w["vessels"])} '
              f'({", ".join(f"{k} {n}" for k, n in sorted(kinds.items()))}) |')
    print()
    if not a.run:
        return 0
    seeds = parse_seeds(a.seeds)
    jobs = [(str(p), seed, default_opts(time_limit_for(p, a.time_limit), a.time_margin,
                                        a.colregs == 'on'))
            for p in paths for seed in seeds]
    print(f'{len(jobs)} runs ({len(paths)} worlds x {len(seeds)} planner seeds); '
          f'{default_opts(a.time_limit)}', file=sys.stderr)
    t0 = time.perf_counter()
    try:
        # a remote worker cannot import bench_closed_loop (bench/ is no package): ship it
        results, failures = run_batch(_job, jobs, a, by_value=[bench_closed_loop])
    except batch.BatchError as exc:
        print(f'bench_untuned: error: {exc}', file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    print('| world | seed | safe | reached | time [s] | collisions | groundings | '
          'margin intrusions | red-zone entries | closest hull [m] | replans | kept | '
          'no plan | escapes |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    for s in results:
        print(f'| {s["scenario"]} | {s["seed"]} | {"yes" if s["safe"] else "no"} | '
              f'{"yes" if s["reached_goal"] else "no"} | {s["travel_time_s"]:.0f} | '
              + ' | '.join(str(s[c]) for c in COUNTS)
              + f' | {_closest_hull(s):.0f} | {s["replans"]} | {s["kept"]} | {s["no_plan"]} | '
                f'{s["escapes"]} |')
    print()
    n = len(results)
    safe = sum(s['safe'] for s in results)
    print(f'**{safe}/{n} safe arrivals** ({len(paths)} worlds x {len(seeds)} planner seeds; '
          f'{sum(s["reached_goal"] for s in results)}/{n} reached the goal; {wall:.0f} s wall)')
    print()
    print('| failure category | unsafe runs with it | total count |')
    print('|---|---|---|')
    for c in COUNTS:
        print(f'| {c} | {sum(1 for s in results if s[c])} | {sum(s[c] for s in results)} |')
    print(f'| goal not reached (time limit) | {sum(1 for s in results if not s["reached_goal"])}'
          f' | - |')
    lats = [s['latency_median_s'] for s in results]
    if lats:
        print(f'\nreplan latency median of medians {statistics.median(lats):.3f} s, worst p95 '
              f'{max(s["latency_p95_s"] for s in results):.3f} s')
    print(f'plans the simulator node would refuse: {sum(s.get("refused", 0) for s in results)}')
    print()
    bench_closed_loop.print_colregs_table(results)
    print('\nUnsafe runs (world, planner seed, what, events: kind @ t [s] (x, y) id):')
    for s in results:
        if s['safe']:
            continue
        ev = '; '.join(f'{e["kind"]} @ {e["t_s"]:.1f} ({e["x"]:.0f}, {e["y"]:.0f}) '
                       f'{"island" if e["kind"] in ("margin", "grounding") else "vessel"} '
                       f'{e["id"]}' for e in s['events'][:12])
        cpa = ', '.join(f'V{k} {c["hull_m"]:.0f} m @ {c["hull_t_s"] or 0:.0f} s'
                        for k, c in s['cpa'].items())
        print(f'- {s["scenario"]} seed {s["seed"]}: {", ".join(categories(s))}; '
              + (f'reached at {s["travel_time_s"]:.0f} s' if s['reached_goal']
                 else f'not reached by {s["time_limit_s"]:.0f} s')
              + f'; events: {ev or "none"}; hull CPA: {cpa or "-"}')
    print_failures(failures, a.retries)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
