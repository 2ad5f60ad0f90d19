"""Cost curves of the planner and the simulator (issue #11 item 3); prints numbers, asserts nothing.

    PYTHONPATH=. .venv/bin/python bench/bench_scaling.py [--quick] [--iterations 300]
        [--repeats 5] [--sim-seconds 60] [--out docs/scaling.png]

Every planner point is a plan of a fixed ``--iterations`` (the JIT warmed first); its unit is
the colony's wall time per iteration (``PlanResult.runtime_s / iterations``: the kernel only,
not the problem build, which is timed on its own). The points of a curve and the algorithms
(ACO, the main one; ACOLS O/C, the planner node's default; PSO) are run interleaved, one
repeat of the whole curve after another, and each cell is the median over ``--repeats``.

1. Grid: workspace 1 (10 km square, its 9 islands and 4 vessels) at ``grid_resolution``
   100, 50, 25 m: 101^2, 201^2, 401^2 nodes. The physical world is kept and the cells are
   refined, so obstacles, vessels and the start-goal distance stay the same while a path
   takes 2x, 4x the steps. (Scaling the world at a fixed resolution would change the path
   length too: that is curve 4.) The one-off problem build (static masks, the geodesic
   Dijkstra, the turn-limit viability search, the rest of ``build_problem``) is timed per
   grid with the static-grid cache emptied.
2. Vessels: workspace 1 at 100 m without its vessels plus 0, 1, 2, 5, 10, 20, 50 random
   vessels (seeded, nested: each set is the first n of one list of 50) that each meet a USV
   flying the straight start-goal line at 5 m/s: a meeting point on the middle 70 % of the
   line (+- a 300 m sigma across it), a random heading, 1.5-5 m/s, 50-250 m long.
3. Population: workspace 1 at 100 m, 10, 30, 100, 300 ants (PSO: particles).
4. Path length: an 18 x 10 km world at 100 m (181 x 101 nodes, fixed for the curve) with
   workspace 1's islands tiled twice along x, no vessels; start (1000, 5000), goal 2, 4, 8,
   16 km east of it.
5. Simulator: ``usv_sim.simulation.Simulation`` in-process (no ROS), dt 0.05 s, following a
   straight start-goal plan on workspace 1 among 0, 1, 10, 30, 100 random vessels (the
   generator of curve 2): wall time per step and the real-time factor, with where a step's
   time goes (guidance + dynamics, traffic states, encounter judging; timed in a second run
   of the same steps), and what ``usv_sim/node.py`` adds
   per tick on top: its ``/obstacles/tracks`` message (``planner_tracks`` +
   ``tracks_to_cloud`` + CDR serialisation, at 10 Hz = every 2nd step) and its
   ``/diagnostics`` (one zone entry per vessel, at 1 Hz = every 20th step), amortised per
   step. DDS transport is not included.

Each curve's log-log slope (least squares of log time on log x) is printed as
``slope[curve/series] = s``; for the vessel curves, where x = 0 has no logarithm, the slope
is fitted on x >= 1, and an incremental slope on the time above the 0-vessel time (x >= 5)
tells whether the per-vessel cost itself grows. The figure (``--out``, default
``docs/scaling.png``) has one panel per curve, log-log, the slopes in the legends.
``--quick`` (about a minute) runs fewer points, iterations and repeats, for a smoke test.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_interfaces_py import convert as cv  # noqa: E402
from usv_interfaces_py.scenario import Scenario, Vessel, load_scenario, vessel_params_path  # noqa: E402
from usv_interfaces_py.vessel import load_vessel_params  # noqa: E402
from usv_planner import grid as G  # noqa: E402
from usv_planner import problem as PR  # noqa: E402
from usv_planner._kernels import viable_states  # noqa: E402
from usv_planner.optimizers import LABELS, plan  # noqa: E402
from usv_planner.problem import build_problem  # noqa: E402
from usv_sim.simulation import Simulation  # noqa: E402

try:  # the node serialises each message it publishes (rclpy does, inside publish())
    from rclpy.serialization import serialize_message
except ImportError:  # pragma: no cover - rclpy is in the project's venv
    serialize_message = None

ALGS = ('aco', 'acols_oc', 'pso')
USV_SPEED = 5.0  # [m/s] the speed the random vessels' meeting times assume
SIM_DT = 0.05  # [s] config/simulator.yaml's dt
PUBLISH_EVERY = 2  # steps between /obstacles/tracks messages (10 Hz at dt 0.05 s)
DIAG_EVERY = 20  # steps between /diagnostics messages (1 Hz)


# --- scenarios -----------------------------------------------------------------------------
def line_vessels(scenario: Scenario, n: int, seed: int = 0) -> tuple[Vessel, ...]:
    """``n`` random vessels, each meeting a USV that flies the straight start-goal line at
    :data:`USV_SPEED`; seeded, and the first ``k`` of ``line_vessels(s, n)`` are
    ``line_vessels(s, k)``. Vessels starting within 1.5 km of the USV's start are redrawn."""
    rng = np.random.default_rng(seed)
    (sx, sy), (gx, gy) = scenario.start[:2], scenario.goal
    length = math.hypot(gx - sx, gy - sy)
    ux, uy = (gx - sx) / length, (gy - sy) / length
    out: list[Vessel] = []
    while len(out) < n:
        f = rng.uniform(0.15, 0.85)
        off = rng.normal(0.0, 300.0)
        mx, my = sx + f * length * ux - off * uy, sy + f * length * uy + off * ux
        hdg = rng.uniform(-math.pi, math.pi)
        spd = rng.uniform(1.5, 5.0)
        hull = rng.uniform(50.0, 250.0)
        tm = f * length / USV_SPEED
        x0, y0 = mx - spd * tm * math.cos(hdg), my - spd * tm * math.sin(hdg)
        if math.hypot(x0 - sx, y0 - sy) < 1500.0:
            continue
        out.append(Vessel(id=len(out) + 1, x=float(x0), y=float(y0), heading=float(hdg),
                          speed=float(spd), length=float(hull), beam=float(hull / 6.0)))
    return tuple(out)


def long_world(base: Scenario, distance_m: float) -> Scenario:
    """Curve 4's world: 18 x 10 km, workspace 1's islands at x and x + 9 km, no vessels,
    start (1000, 5000) heading east, goal ``distance_m`` east of it."""
    obs = base.static_obstacles
    tiled = np.vstack([obs, obs + np.array([9000.0, 0.0, 0.0])])
    return dataclasses.replace(base, name=f'long_{distance_m / 1000:g}km',
                               bounds=(0.0, 18000.0, 0.0, 10000.0), static_obstacles=tiled,
                               vessels=(), start=(1000.0, 5000.0, 0.0, 5.0),
                               goal=(1000.0 + distance_m, 5000.0))


# --- timing --------------------------------------------------------------------------------
def time_plans(problems: list, algorithms, iterations: int, repeats: int, label: str) -> dict:
    """{alg: [[CPU ms per iteration of each repeat] per point]}, the points and algorithms
    interleaved within each repeat; plus, per point, ACO's wall ms per iteration
    ('aco_wall', its ``runtime_s``: the kernel alone), share of infeasible ants
    ('infeasible'), steps of its best path ('steps') and whether every ACO plan found a
    path ('feasible'). CPU time is this thread's (``time.thread_time``) around ``plan()``:
    the kernel plus the wrapper's allocations (O(nodes), well under 1 % of 300 iterations);
    the machine is shared, and wall time counts the other processes' time slices too."""
    out = {a: [[] for _ in problems] for a in algorithms}
    extra = {k: [[] for _ in problems] for k in ('aco_wall', 'infeasible', 'steps')}
    feasible = [True for _ in problems]
    for rep in range(repeats):
        for i, p in enumerate(problems):
            for alg in algorithms:
                t = time.thread_time()
                res = plan(p, alg, iterations=iterations, seed=rep)
                out[alg][i].append((time.thread_time() - t) / iterations * 1e3)
                if alg == 'aco':
                    extra['aco_wall'][i].append(res.runtime_s / iterations * 1e3)
                    extra['infeasible'][i].append(res.infeasible_ants / max(res.ants, 1))
                    extra['steps'][i].append(res.steps.n if res.feasible else math.nan)
                    feasible[i] = feasible[i] and res.feasible
        print(f'  {label}: repeat {rep + 1}/{repeats} done', file=sys.stderr, flush=True)
    for k, v in extra.items():
        out[k] = [med(x) for x in v]
    out['feasible'] = feasible
    return out


def time_build(scenario: Scenario, repeats: int) -> dict:
    """Median seconds of the one-off build: the static masks, the geodesic Dijkstra, the
    turn-limit viability search (each called as ``static_grid`` calls it), and the whole
    ``build_problem`` with the static-grid cache emptied."""
    parts: dict[str, list[float]] = {'masks': [], 'geodesic': [], 'viable': [], 'total': []}
    res, sd = scenario.grid_resolution, scenario.ship_domain.usv_safety_distance
    goal = np.flatnonzero(build_problem(scenario).goal_mask)  # untimed
    for _ in range(repeats):
        t = time.thread_time()
        nx, ny, free_node, free_edge, _ = G.static_masks(scenario.bounds, res,
                                                         scenario.static_obstacles, sd)
        parts['masks'].append(time.thread_time() - t)
        t = time.thread_time()
        G.geodesic_to(nx, ny, free_edge, res, goal)
        parts['geodesic'].append(time.thread_time() - t)
        offsets = (G.DIRS[:, 0] * ny + G.DIRS[:, 1]).astype(np.int64)
        goal_mask = np.zeros(nx * ny, dtype=np.bool_)
        goal_mask[goal] = True
        t = time.thread_time()
        viable_states(np.ascontiguousarray(free_edge), offsets, goal_mask)
        parts['viable'].append(time.thread_time() - t)
        PR._STATIC_CACHE.clear()
        t = time.thread_time()
        build_problem(scenario)
        parts['total'].append(time.thread_time() - t)
        PR._STATIC_CACHE.clear()
    return {k: statistics.median(v) for k, v in parts.items()}


def straight_plan(scenario: Scenario) -> np.ndarray:
    (x0, y0), (x1, y1) = scenario.start[:2], scenario.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, 20)
    return np.column_stack([f * d / USV_SPEED, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.full(20, math.atan2(y1 - y0, x1 - x0)), np.full(20, USV_SPEED)])


def node_extras(sim: Simulation, reps: int) -> tuple[float, float]:
    """Seconds of what ``usv_sim/node.py`` does beyond ``sim.step()`` that grows with the
    vessels: one ``/obstacles/tracks`` message (``_publish_state``'s tracks part) and one
    ``/diagnostics`` message (``_publish_diagnostics``: a zone entry per vessel), each built
    and serialised as the node does (medians of ``reps``)."""
    from usv_sim.node import ZONE_NAMES
    stamp = cv.ns_to_stamp(round(sim.time * 1e9))
    tr, dg = [], []
    for _ in range(reps):
        t = time.thread_time()
        msg = cv.tracks_to_cloud(sim.planner_tracks(), stamp)
        if serialize_message is not None:
            serialize_message(msg)
        tr.append(time.thread_time() - t)
        t = time.thread_time()
        enc = sim.encounters
        x, y = sim.pose[:2]
        goal_d = math.hypot(sim.scenario.goal[0] - x, sim.scenario.goal[1] - y)
        zones = {vid: ZONE_NAMES[z] for vid, z in enc.zone.items()}
        values: dict[str, object] = {
            'sim_time_s': sim.time, 'energy_J': sim.energy_J, 'power_W': sim.power_W,
            'sum_PiCi': enc.sum_PiCi, 'goal_distance_m': goal_d,
            'reached_goal': enc.reached_goal, 'red_zone_entries': enc.red_zone_entries,
            'static_contacts': enc.static_contacts, 'collisions': enc.collisions,
            'groundings': enc.groundings, 'margin_intrusions': enc.margin_intrusions,
            'plan': 'following', 'plans_received': 1, 'plans_rejected': 0,
            'real_time_factor': 1.0}
        values.update({f'zone_vessel_{vid}': name for vid, name in zones.items()})
        msg = cv.make_diagnostic_array(name='simulator_node: simulation', level=0,
                                       message=f'{goal_d:.0f} m to the goal', values=values,
                                       stamp=stamp, hardware_id=sim.scenario.name)
        if serialize_message is not None:
            serialize_message(msg)
        dg.append(time.thread_time() - t)
    return statistics.median(tr), statistics.median(dg)


def _timed(fn, acc: list):
    """``fn`` wrapped to add its CPU time (this thread's) to ``acc[0]``."""
    def wrapper(*a, **k):
        t = time.thread_time()
        try:
            return fn(*a, **k)
        finally:
            acc[0] += time.thread_time() - t
    return wrapper


def time_simulator(base: Scenario, counts, sim_seconds: float, repeats: int) -> dict:
    """Per vessel count, medians over ``repeats`` of seconds per step: the plain
    ``Simulation.step`` loop; then, in a second run of the same steps with the step's parts
    wrapped in timers, guidance + dynamics (``guidance.command``, ``ship.step``), traffic
    (``traffic.states``) and judging (``encounters.update``); and the node's extras per
    message at the end of that run (:func:`node_extras`)."""
    params = load_vessel_params(vessel_params_path(base))
    rows = straight_plan(base)
    pool = line_vessels(base, max(counts), seed=1)
    steps = int(round(sim_seconds / SIM_DT))
    keys = ('step', 'ship', 'traffic', 'judging', 'tracks', 'diag')
    res = {k: [[] for _ in counts] for k in keys}

    def new_sim(n):
        sim = Simulation(dataclasses.replace(base, vessels=pool[:n]), params, dt=SIM_DT)
        sim.set_plan(rows)
        for _ in range(20):  # first calls (JIT dispatch, caches), untimed
            sim.step()
        return sim

    for rep in range(repeats):
        for i, n in enumerate(counts):
            sim = new_sim(n)
            t = time.thread_time()
            for _ in range(steps):
                sim.step()
            res['step'][i].append((time.thread_time() - t) / steps)
            sim = new_sim(n)
            acc = {k: [0.0] for k in ('ship', 'traffic', 'judging')}
            sim.guidance.command = _timed(sim.guidance.command, acc['ship'])
            sim.ship.step = _timed(sim.ship.step, acc['ship'])
            sim.traffic.states = _timed(sim.traffic.states, acc['traffic'])
            sim.encounters.update = _timed(sim.encounters.update, acc['judging'])
            for _ in range(steps):
                sim.step()
            for k in acc:
                res[k][i].append(acc[k][0] / steps)
            tr, dg = node_extras(sim, max(20, steps // 20))
            res['tracks'][i].append(tr)
            res['diag'][i].append(dg)
        print(f'  simulator: repeat {rep + 1}/{repeats} done', file=sys.stderr, flush=True)
    return {key: [statistics.median(v) for v in val] for key, val in res.items()}


# --- fits and tables -----------------------------------------------------------------------
def slope(xs, ys) -> float:
    """Least-squares slope of log y on log x over the points with x > 0 and y > 0."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return math.nan
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def incremental_slope(xs, ys, x_min: float = 5) -> float:
    """Slope of log (y - y(0)) on log x over x >= ``x_min``: how the cost above the
    0-vessel cost grows (1 = a constant cost per vessel)."""
    y0 = ys[list(xs).index(0)]
    return slope([x for x in xs if x >= x_min], [y - y0 for x, y in zip(xs, ys) if x >= x_min])


def print_slope(curve: str, series: str, value: float, slopes: dict) -> None:
    slopes[f'{curve}/{series}'] = value
    print(f'slope[{curve}/{series}] = {value:.3f}')


def med(v) -> float:
    return statistics.median(v) if v else math.nan


def plan_table(title: str, xname: str, xs, extra: dict, timing: dict, curve: str,
               slopes: dict, *, slope_from: float = 0) -> dict:
    """One markdown table: x, extra columns, each algorithm's median CPU ms per iteration
    and its ratio to the first point, ACO's wall ms per iteration, infeasible ants and best
    path steps; then each algorithm's log-log slope (over x >= ``slope_from``)."""
    print(f'\n{title}')
    head = [xname, *extra] + [h for a in ALGS for h in (f'{LABELS[a]} [ms/it]', '÷ first')]
    head += ['ACO wall [ms/it]', 'ACO infeasible ants', 'ACO best path steps']
    print('| ' + ' | '.join(head) + ' |')
    print('|' + '---|' * len(head))
    meds = {a: [med(v) for v in timing[a]] for a in ALGS}
    for i, x in enumerate(xs):
        cells = [f'{x:g}', *(str(col[i]) for col in extra.values())]
        for a in ALGS:
            cells += [f'{meds[a][i]:.3f}', f'{meds[a][i] / meds[a][0]:.2f}']
        cells += [f'{timing["aco_wall"][i]:.3f}', f'{timing["infeasible"][i]:.0%}',
                  f'{timing["steps"][i]:.0f}' + ('' if timing['feasible'][i] else ' (some none)')]
        print('| ' + ' | '.join(cells) + ' |')
    for a in ALGS:
        keep = [i for i, x in enumerate(xs) if x >= max(slope_from, 1e-300)]
        print_slope(curve, LABELS[a], slope([xs[i] for i in keep], [meds[a][i] for i in keep]),
                    slopes)
    return meds


# --- the figure ----------------------------------------------------------------------------
def plot(path: Path, panels: list[dict]) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(16, 9.5))
    for ax, panel in zip(axes.ravel(), panels):
        for series in panel['series']:
            xs, ys = np.asarray(series['x'], float), np.asarray(series['y'], float)
            ok = (xs > 0) & (ys > 0)
            ax.plot(xs[ok], ys[ok], series.get('style', 'o-'),
                    label=f'{series["label"]} (slope {series["slope"]:.2f})')
            if 'y0' in series:  # the 0-vessel time, which a log axis cannot place
                ax.axhline(series['y0'], ls=':', lw=1, color=ax.lines[-1].get_color(),
                           label=f'{series["label"]} at 0 vessels')
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel(panel['xlabel'])
        ax.set_ylabel(panel['ylabel'])
        ax.set_title(panel['title'], fontsize=10)
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=7.5)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    fig.suptitle('usv_planner cost curves (bench/bench_scaling.py): medians, log-log, '
                 'slopes = least-squares fits')
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- main ----------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true', help='a ~1 minute smoke run')
    ap.add_argument('--iterations', type=int, default=None, help='per plan (300; quick 40)')
    ap.add_argument('--repeats', type=int, default=None, help='per point (5; quick 1)')
    ap.add_argument('--sim-seconds', type=float, default=None,
                    help='simulated per simulator point (60; quick 5)')
    ap.add_argument('--out', type=Path, default=ROOT / 'docs' / 'scaling.png')
    args = ap.parse_args(argv)
    q = args.quick
    iters = args.iterations or (40 if q else 300)
    reps = args.repeats or (1 if q else 5)
    sim_s = args.sim_seconds or (5.0 if q else 60.0)
    t_start = time.perf_counter()

    base = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    resolutions = (100.0, 50.0) if q else (100.0, 50.0, 25.0)
    vessel_counts = (0, 1, 5, 20) if q else (0, 1, 2, 5, 10, 20, 50)
    populations = (10, 30, 100) if q else (10, 30, 100, 300)
    distances = (2000.0, 4000.0, 8000.0) if q else (2000.0, 4000.0, 8000.0, 16000.0)
    sim_counts = (0, 1, 10, 30) if q else (0, 1, 10, 30, 100)

    warm = build_problem(base)
    for alg in ALGS:
        plan(warm, alg, iterations=2, seed=0)  # compile or load the JIT cache, untimed
    print(f'bench_scaling: {iters} iterations per plan, median of {reps} repeat(s), '
          f'{sim_s:g} sim s per simulator point{" (--quick)" if q else ""}')
    slopes: dict[str, float] = {}
    panels = []

    # 1. grid
    grid_sc = [dataclasses.replace(base, grid_resolution=r) for r in resolutions]
    builds = [time_build(s, 1 if q else 3) for s in grid_sc]
    probs = [build_problem(s) for s in grid_sc]
    cells = [p.nx * p.ny for p in probs]
    timing = time_plans(probs, ALGS, iters, reps, 'grid')
    meds = plan_table('## 1. Plan time vs grid size (workspace 1, 10 km square, 9 islands, 4 '
                      'vessels; grid_resolution refined)', 'nodes', cells,
                      {'res [m]': [f'{r:g}' for r in resolutions],
                       'max steps': [p.max_steps for p in probs]}, timing, 'grid', slopes)
    panels.append({'title': '1. plan time vs grid (workspace 1, res 100/50/25 m)',
                   'xlabel': 'grid nodes', 'ylabel': 'ms per iteration',
                   'series': [{'x': cells, 'y': meds[a], 'label': LABELS[a],
                               'slope': slopes[f'grid/{LABELS[a]}']} for a in ALGS]})

    print('\n## 1b. One-off problem build vs grid size (static-grid cache emptied)')
    print('| nodes | masks [s] | geodesic [s] | viability [s] | build_problem [s] | ÷ first |')
    print('|---|---|---|---|---|---|')
    for c, b in zip(cells, builds):
        print(f'| {c} | {b["masks"]:.3f} | {b["geodesic"]:.3f} | {b["viable"]:.3f} | '
              f'{b["total"]:.3f} | {b["total"] / builds[0]["total"]:.2f} |')
    build_series = []
    for key, label in (('total', 'build_problem'), ('masks', 'static masks'),
                       ('geodesic', 'geodesic Dijkstra'), ('viable', 'viability BFS')):
        ys = [b[key] for b in builds]
        print_slope('build', label, slope(cells, ys), slopes)
        build_series.append({'x': cells, 'y': ys, 'label': label,
                             'slope': slopes[f'build/{label}']})
    panels.append({'title': '1b. one-off problem build vs grid', 'xlabel': 'grid nodes',
                   'ylabel': 'seconds', 'series': build_series})

    # 2. vessels
    bare = base.without_vessels()
    pool = line_vessels(bare, max(vessel_counts), seed=0)
    probs = [build_problem(dataclasses.replace(bare, vessels=pool[:n])) for n in vessel_counts]
    timing = time_plans(probs, ALGS, iters, reps, 'vessels')
    meds = plan_table('## 2. Plan time vs vessels (workspace 1 at 100 m, random vessels meeting '
                      'the straight start-goal line)', 'vessels', vessel_counts, {}, timing,
                      'vessels', slopes, slope_from=1)
    series = []
    for a in ALGS:
        inc = incremental_slope(vessel_counts, meds[a])
        print_slope('vessels incremental', LABELS[a], inc, slopes)
        series.append({'x': vessel_counts, 'y': meds[a], 'y0': meds[a][0],
                       'label': f'{LABELS[a]} (above 0: {inc:.2f})',
                       'slope': slopes[f'vessels/{LABELS[a]}']})
    panels.append({'title': '2. plan time vs vessels (workspace 1, 100 m)',
                   'xlabel': 'vessels', 'ylabel': 'ms per iteration', 'series': series})

    # 3. population
    probs = [build_problem(base.with_optimizer(population=n)) for n in populations]
    timing = time_plans(probs, ALGS, iters, reps, 'population')
    meds = plan_table('## 3. Plan time vs population (workspace 1 at 100 m)', 'ants',
                      populations, {}, timing, 'population', slopes)
    panels.append({'title': '3. plan time vs population (workspace 1, 100 m)',
                   'xlabel': 'ants (PSO: particles)', 'ylabel': 'ms per iteration',
                   'series': [{'x': populations, 'y': meds[a], 'label': LABELS[a],
                               'slope': slopes[f'population/{LABELS[a]}']} for a in ALGS]})

    # 4. path length
    probs = [build_problem(long_world(base, d)) for d in distances]
    km = [d / 1000.0 for d in distances]
    timing = time_plans(probs, ALGS, iters, reps, 'path length')
    meds = plan_table('## 4. Plan time vs start-goal distance (18 x 10 km world at 100 m, '
                      '181 x 101 nodes, 18 islands, no vessels)', 'km', km,
                      {'geodesic [km]': [f'{p.lower_bound_m / 1000:.2f}' for p in probs]},
                      timing, 'path length', slopes)
    panels.append({'title': '4. plan time vs start-goal distance (18 x 10 km, 100 m)',
                   'xlabel': 'start-goal distance [km]', 'ylabel': 'ms per iteration',
                   'series': [{'x': km, 'y': meds[a], 'label': LABELS[a],
                               'slope': slopes[f'path length/{LABELS[a]}']} for a in ALGS]})

    # 5. simulator
    sim = time_simulator(base, sim_counts, sim_s, 1 if q else 3)
    print(f'\n## 5. Simulator vs vessels (workspace 1, dt {SIM_DT} s, straight plan, '
          f'{sim_s:g} sim s per point; node extras amortised per step)')
    print('| vessels | step [µs] | ÷ first | RTF | guidance+dynamics [µs] | traffic [µs] | '
          'judging [µs] | tracks msg [µs] | diagnostics msg [µs] | node per step [µs] | '
          'node RTF |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    node_step = [s + tr / PUBLISH_EVERY + dg / DIAG_EVERY
                 for s, tr, dg in zip(sim['step'], sim['tracks'], sim['diag'])]
    for i, n in enumerate(sim_counts):
        s = sim['step'][i]
        print(f'| {n} | {s * 1e6:.0f} | {s / sim["step"][0]:.2f} | {SIM_DT / s:.0f} | '
              f'{sim["ship"][i] * 1e6:.0f} | {sim["traffic"][i] * 1e6:.0f} | '
              f'{sim["judging"][i] * 1e6:.0f} | {sim["tracks"][i] * 1e6:.0f} | '
              f'{sim["diag"][i] * 1e6:.0f} | {node_step[i] * 1e6:.0f} | '
              f'{SIM_DT / node_step[i]:.0f} |')
    sim_series = []
    for key, label, ys in (('step', 'Simulation.step', sim['step']),
                           ('node', 'step + node extras', node_step),
                           ('judging', 'encounter judging', sim['judging']),
                           ('traffic', 'traffic states', sim['traffic'])):
        ys_us = [y * 1e6 for y in ys]
        print_slope('simulator', label, slope(sim_counts[1:], ys_us[1:]), slopes)
        inc = incremental_slope(sim_counts, ys_us)
        print_slope('simulator incremental', label, inc, slopes)
        sim_series.append({'x': sim_counts, 'y': ys_us, 'y0': ys_us[0],
                           'label': f'{label} (above 0: {inc:.2f})',
                           'slope': slopes[f'simulator/{label}']})
    per_vessel = np.polyfit(sim_counts, sim['step'], 1)[0] * 1e6
    print(f'Simulation.step: {per_vessel:.1f} µs per vessel (linear fit); '
          f'RTF {SIM_DT / sim["step"][0]:.0f} with no vessel, '
          f'{SIM_DT / sim["step"][-1]:.0f} with {sim_counts[-1]}')
    panels.append({'title': '5. simulator step vs vessels (in-process, dt 0.05 s)',
                   'xlabel': 'vessels', 'ylabel': 'µs per step (RTF = 50000 / µs)',
                   'series': sim_series})

    plot(args.out, panels)
    print(f'\nfigure: {args.out}; {time.perf_counter() - t_start:.0f} s in all')
    return 0


if __name__ == '__main__':
    sys.exit(main())
