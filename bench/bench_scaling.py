"""Cost curves of the planner and the simulator (issue #11 item 3); prints numbers, asserts nothing.

    PYTHONPATH=. .venv/bin/python bench/bench_scaling.py [--quick] [--iterations 300]
        [--repeats 5] [--sim-seconds 60] [--out docs/scaling.png] [--count-steps]

Unit of the planner curves: CPU milliseconds per iteration of one plan of a fixed
``--iterations`` (this thread's ``time.thread_time`` around ``plan()``: the colony kernel plus
the wrapper's O(nodes) allocations, well under 1 % here; the problem is built beforehand and
its one-off build is timed on its own, 1b). CPU rather than wall time because the machine is
shared: wall time also counts other processes' time slices (ACO's wall time is printed beside
it). The JIT is warmed first. The points of a curve and the algorithms (ACO, the main one;
ACOLS O/C, the planner node's default; PSO) are interleaved, one repeat of the whole curve
after another, and each cell is the median over ``--repeats`` (seeds 0..repeats-1). A point
where an algorithm found no path in most repeats is marked and left out of its fit (its
time is that of failing, not of planning).

1. Grid: workspace 1 (10 km square, its 9 islands and 4 vessels) at ``grid_resolution``
   100, 50, 25 m: 101^2, 201^2, 401^2 nodes. The physical world is kept and the cells are
   refined, so the obstacles, vessels and start-goal distance stay the same and a path
   takes 2x, 4x the steps. (Scaling the world at a fixed resolution would change the path
   length as well: that is curve 4.) The table's evaporation column times the one part of
   an iteration that grows with the nodes rather than with the steps (tau and tau_v, 5
   values a node).
   1b. The one-off build per grid, static-grid cache emptied: ``grid.static_masks``, the
   geodesic Dijkstra, the turn-limit viability search, and the whole ``build_problem``.
2. Vessels: workspace 1 at 100 m without its vessels plus 0, 1, 2, 5, 10, 20, 50 random
   vessels (seeded, nested: each set is the first n of one list of 50), each meeting a USV
   that flies the straight start-goal line at 5 m/s: a meeting point on the middle 70 % of
   the line (300 m sigma across it), a random heading, 1.5-5 m/s, 50-250 m long. Vessels
   change what the ants do (detours, waits, dead ends), so this curve mixes the cost of a
   vessel with its effect on the search; the extra ACO series "vessels 100 km away" (the
   same vessels moved out of reach: every vessel test still runs, the ants and the plan are
   those with no vessel, checked) measures the cost alone.
   2b. ``usv_planner.cost.step_zone`` alone (the per-step vessel test every ant step and
   every evaluation makes): ns per call against n vessels all far (only the reach test) and
   all near (every vessel's 3 substeps scored).
3. Population: workspace 1 at 100 m, 10, 30, 100, 300 ants (PSO: particles).
4. Path length: an 18 x 10 km world at 100 m (181 x 101 nodes, fixed for the curve) with
   workspace 1's islands tiled twice along x, no vessels; start (1000, 5000), goal 2, 4, 8,
   16 km east of it.
5. Simulator: ``usv_sim.simulation.Simulation`` in-process (no ROS), dt 0.05 s, following a
   straight start-goal plan on workspace 1 among 0, 1, 10, 30, 100 random vessels (curve 2's
   generator): CPU time per step and the real-time factor; where a step's time goes (a second
   run of the same steps with guidance + dynamics, ``traffic.states`` and
   ``encounters.update`` wrapped in timers); and what ``usv_sim/node.py`` adds on top per
   vessel: its ``/obstacles/tracks`` message (``planner_tracks`` + ``tracks_to_cloud`` + CDR
   serialisation, every 2nd step at 10 Hz) and its ``/diagnostics`` message (a zone entry
   per vessel, every 20th step at 1 Hz), built as the node builds them and amortised per
   step (DDS transport not included). 5b: a cProfile of the steps at the most vessels, the
   functions with the most own time.

``--count-steps`` adds 2c (slow: the pure-Python reference backend, ~1 min a point): per
iteration of ACO, how many ``step_zone`` calls, red-zone rejections, steps taken and near
vessels the vessel curve's plans make, counted exactly (the reference consumes the same
random stream as the kernels; its objective is checked against theirs).

Each curve's log-log slope (least squares of log time on log x) is printed as
``slope[curve/series] = s``. For vessels, x = 0 has no logarithm: the slope is fitted on
x >= 1 (the dotted line in a panel is the 0-vessel value), and ``above-0 slope[curve/series]``
fits the time above the 0-vessel time over x >= 10, which tells whether the cost per vessel
itself grows (1 = a constant cost per vessel); it is nan when one of those increments is not
above 0 (within the noise). The figure (``--out``, default ``docs/scaling.png``) has one
panel per curve, log-log, each fitted slope in its legend. ``--quick`` is a smoke run (fewer
points, iterations and repeats; well under a minute with the JIT cache).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import math
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from usv_interfaces_py import convert as cv
from usv_interfaces_py.domain import pack_vessels
from usv_interfaces_py.scenario import (Scenario, Vessel, load_scenario,
                                        vessel_params_path)
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner import grid as G
from usv_planner import problem as PR
from usv_planner._kernels import evaporate, viable_states
from usv_interfaces_py._jit import njit
from usv_planner.cost import step_zone
from usv_planner.optimizers import LABELS, plan
from usv_planner.problem import build_problem
from usv_sim.simulation import Simulation

ROOT = Path(__file__).resolve().parent.parent


@njit
def _evaporate(tau, keep, tau_min):
    """``_kernels.evaporate`` (compiled without a CPython wrapper: only kernels may call it;
    from Python it crashes the interpreter)."""
    evaporate(tau, keep, tau_min)

try:  # the node serialises what it publishes (rclpy does it inside publish())
    from rclpy.serialization import serialize_message
except ImportError:  # pragma: no cover - rclpy is in the project's venv
    serialize_message = None

ALGS = ('aco', 'acols_oc', 'pso')
USV_SPEED = 5.0  # [m/s] the speed the random vessels' meeting times assume
SIM_DT = 0.05  # [s] config/simulator.yaml's dt
PUBLISH_EVERY = 2  # steps between /obstacles/tracks messages (10 Hz at dt 0.05 s)
DIAG_EVERY = 20  # steps between /diagnostics messages (1 Hz)
INCREMENTAL_FROM = 10  # vessels: the incremental slope is fitted from here on


def cpu() -> float:
    """This thread's CPU time [s]."""
    return time.thread_time()


def med(v) -> float:
    v = [x for x in v if not math.isnan(x)]
    return statistics.median(v) if v else math.nan


# --- scenarios -----------------------------------------------------------------------------
def line_vessels(scenario: Scenario, n: int, seed: int = 0) -> tuple[Vessel, ...]:
    """``n`` random vessels, each meeting a USV that flies the straight start-goal line at
    :data:`USV_SPEED`; seeded, and ``line_vessels(s, n)[:k] == line_vessels(s, k)``.
    Vessels starting within 1.5 km of the USV's start are redrawn."""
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


def far_vessels(vessels, shift_m: float = 1e5) -> tuple[Vessel, ...]:
    """The same vessels ``shift_m`` east: every ``step_zone`` call still loops over them,
    but none is ever within reach, so the ants (and the plan) are those without vessels."""
    return tuple(dataclasses.replace(v, x=v.x + shift_m) for v in vessels)


def long_world(base: Scenario, distance_m: float) -> Scenario:
    """Curve 4's world: 18 x 10 km, workspace 1's islands at x and x + 9 km, no vessels,
    start (1000, 5000) heading east, goal ``distance_m`` east of it."""
    obs = base.static_obstacles
    tiled = np.vstack([obs, obs + np.array([9000.0, 0.0, 0.0])])
    return dataclasses.replace(base, name=f'long_{distance_m / 1000:g}km',
                               bounds=(0.0, 18000.0, 0.0, 10000.0), static_obstacles=tiled,
                               vessels=(), start=(1000.0, 5000.0, 0.0, 5.0),
                               goal=(1000.0 + distance_m, 5000.0))


def straight_plan(scenario: Scenario) -> np.ndarray:
    """Plan rows (t, x, y, heading, speed) of the straight start-goal line at 5 m/s."""
    (x0, y0), (x1, y1) = scenario.start[:2], scenario.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, 20)
    return np.column_stack([f * d / USV_SPEED, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.full(20, math.atan2(y1 - y0, x1 - x0)), np.full(20, USV_SPEED)])


# --- planner timing ------------------------------------------------------------------------
def same_result(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def time_plans(problems: list, iterations: int, repeats: int, label: str, *,
               far: list | None = None) -> dict:
    """Per algorithm, per point: CPU ms per iteration of each repeat (``alg``) and how many
    repeats found a path (``found/alg``); per point for ACO: wall ms per iteration of the
    kernel (``aco_wall``, its ``runtime_s``), share of infeasible ants (``infeasible``) and
    steps of the best path (``steps``). Points and algorithms interleaved in each repeat.

    ``far``: per point a problem whose vessels cannot reach the plan (``far_vessels``): ACO
    on it (``aco_far``) does the work of the point's vessel count with the ants of point 0
    (``far_same``: every such plan's objective equals point 0's, seed for seed)."""
    out: dict = {}
    if far is not None:
        out['aco_far'] = [[] for _ in problems]
        out['far_same'] = True
    for a in ALGS:
        out[a] = [[] for _ in problems]
        out['found/' + a] = [0 for _ in problems]
    for k in ('aco_wall', 'infeasible', 'steps'):
        out[k] = [[] for _ in problems]
    for rep in range(repeats):
        ref = math.nan
        for i, p in enumerate(problems):
            for alg in ALGS:
                t = cpu()
                res = plan(p, alg, iterations=iterations, seed=rep)
                out[alg][i].append((cpu() - t) / iterations * 1e3)
                out['found/' + alg][i] += int(res.feasible)
                if alg == 'aco':
                    out['aco_wall'][i].append(res.runtime_s / iterations * 1e3)
                    out['infeasible'][i].append(res.infeasible_ants / max(res.ants, 1))
                    out['steps'][i].append(res.steps.n if res.feasible else math.nan)
                    if i == 0:
                        ref = res.objective
            if far is not None:
                t = cpu()
                res = plan(far[i], 'aco', iterations=iterations, seed=rep)
                out['aco_far'][i].append((cpu() - t) / iterations * 1e3)
                out['far_same'] = out['far_same'] and same_result(res.objective, ref)
        print(f'  {label}: repeat {rep + 1}/{repeats} done', file=sys.stderr, flush=True)
    for k in ('aco_wall', 'infeasible', 'steps'):
        out[k] = [med(x) for x in out[k]]
    out['repeats'] = repeats
    return out


def time_build(scenario: Scenario, repeats: int) -> dict:
    """Median CPU seconds of the one-off build: ``grid.static_masks``, the geodesic Dijkstra
    and the viability search (called as ``problem.static_grid`` calls them), and the whole
    ``build_problem`` with the static-grid cache emptied."""
    parts: dict[str, list[float]] = {'masks': [], 'geodesic': [], 'viable': [], 'total': []}
    res, sd = scenario.grid_resolution, scenario.ship_domain.usv_safety_distance
    goal = np.flatnonzero(build_problem(scenario).goal_mask)  # untimed
    for _ in range(repeats):
        t = cpu()
        nx, ny, _, free_edge, _ = G.static_masks(scenario.bounds, res,
                                                 scenario.static_obstacles, sd)
        parts['masks'].append(cpu() - t)
        t = cpu()
        G.geodesic_to(nx, ny, free_edge, res, goal)
        parts['geodesic'].append(cpu() - t)
        offsets = (G.DIRS[:, 0] * ny + G.DIRS[:, 1]).astype(np.int64)
        goal_mask = np.zeros(nx * ny, dtype=np.bool_)
        goal_mask[goal] = True
        t = cpu()
        viable_states(np.ascontiguousarray(free_edge), offsets, goal_mask)
        parts['viable'].append(cpu() - t)
        PR._STATIC_CACHE.clear()
        t = cpu()
        build_problem(scenario)
        parts['total'].append(cpu() - t)
        PR._STATIC_CACHE.clear()
    return {k: statistics.median(v) for k, v in parts.items()}


def time_evaporation(n_nodes: int, calls: int = 50) -> float:
    """CPU ms of one iteration's evaporation (``run_colony`` evaporates tau, n nodes, and
    tau_v, 4 n), the part of an iteration that grows with the grid, not with the path."""
    tau, tau_v = np.full(n_nodes, 0.5), np.full(4 * n_nodes, 0.5)
    _evaporate(tau, 0.5, 0.05)
    ts = []
    for _ in range(calls):
        t = cpu()
        _evaporate(tau, 0.5, 0.05)
        _evaporate(tau_v, 0.5, 0.05)
        ts.append(cpu() - t)
    return statistics.median(ts) * 1e3


_ZONE_LOOP = None


def _zone_loop():
    """A numba loop over ``step_zone`` calls (compiled on first use, not cached to disk)."""
    global _ZONE_LOOP
    if _ZONE_LOOP is None:
        import numba

        @numba.njit(cache=False)
        def loop(calls, vessels, zone_p, blue2, green2, substeps):
            acc = 0.0
            for i in range(calls):
                red, pc = step_zone(0.0, 0.0, 100.0, 0.0, 1e-9 * i, 20.0, substeps, vessels,
                                    zone_p, blue2, green2)
                acc += pc + (1.0 if red else 0.0)
            return acc
        _ZONE_LOOP = loop
    return _ZONE_LOOP


def time_step_zone(base: Scenario, counts, calls: int, repeats: int) -> dict:
    """ns per ``step_zone`` call (a 100 m step over 20 s, 3 substeps) against n vessels,
    all far (100 km away: the reach test only) and all near (centred on the step)."""
    p = build_problem(base)
    pool = pack_vessels(line_vessels(base, max(counts), seed=0), base.ship_domain)
    far = pool.copy()
    far[:, 0] += 1e5
    near = pool.copy()
    near[:, 0] = 50.0 - near[:, 2] * 10.0  # at the step's middle (50, 0) at its middle time
    near[:, 1] = -near[:, 3] * 10.0
    loop = _zone_loop()
    b2, g2, sub = float(p.fp[PR.F_BLUE2]), float(p.fp[PR.F_GREEN2]), int(p.ip[PR.I_SUBSTEPS])
    loop(10, far[:1], p.zone_p, b2, g2, sub)  # compile
    out = {'far': [], 'near': []}
    for key, arr in (('far', far), ('near', near)):
        for n in counts:
            v = np.ascontiguousarray(arr[:n])
            ts = []
            for _ in range(repeats):
                t = cpu()
                loop(calls, v, p.zone_p, b2, g2, sub)
                ts.append((cpu() - t) / calls * 1e9)
            out[key].append(statistics.median(ts))
    return out


def count_steps(bare: Scenario, pool, counts, iterations: int) -> list[dict]:
    """Per vessel count, per ACO iteration (seed 0): ``step_zone`` calls, red rejections,
    steps taken and near vessels (that pass the reach test), counted exactly on the
    pure-Python reference backend, whose ``step_zone`` is swapped for a counting wrapper of
    the kernel's (same result); and the kernel's CPU ms per iteration on the same plan."""
    from usv_interfaces_py.domain import V_REACH, V_SPEED, V_VX, V_VY, V_X, V_Y
    from usv_planner import reference as REF

    original = REF.step_zone
    rows = []
    try:
        for n in counts:
            p = build_problem(dataclasses.replace(bare, vessels=pool[:n]))
            V = np.ascontiguousarray(p.vessels)
            b2, g2 = float(p.fp[PR.F_BLUE2]), float(p.fp[PR.F_GREEN2])
            sub = int(p.ip[PR.I_SUBSTEPS])
            c = {'calls': 0, 'red': 0, 'near': 0}

            def counting(pb, x0, y0, x1, y1, t0, dt, V=V, c=c, b2=b2, g2=g2, sub=sub, p=p):
                c['calls'] += 1
                if len(V):
                    tm = t0 + 0.5 * dt
                    dx = 0.5 * (x0 + x1) - (V[:, V_X] + V[:, V_VX] * tm)
                    dy = 0.5 * (y0 + y1) - (V[:, V_Y] + V[:, V_VY] * tm)
                    slack = (V[:, V_REACH] + 0.5 * (abs(x1 - x0) + abs(y1 - y0))
                             + 0.5 * dt * V[:, V_SPEED])
                    c['near'] += int(np.count_nonzero(dx * dx + dy * dy <= slack * slack))
                red, pc = step_zone(x0, y0, x1, y1, t0, dt, sub, V, p.zone_p, b2, g2)
                c['red'] += int(red)
                return red, pc
            REF.step_zone = counting
            ref = plan(p, 'aco', iterations=iterations, seed=0, backend='python')
            t = cpu()
            nb = plan(p, 'aco', iterations=iterations, seed=0)
            ms = (cpu() - t) / iterations * 1e3
            same = (ref.objective == nb.objective
                    or (math.isnan(ref.objective) and math.isnan(nb.objective)))
            rows.append({'n': n, 'ms': ms, 'same': same,
                         **{k: v / iterations for k, v in c.items()}})
            print(f'  count steps: {n} vessels done', file=sys.stderr, flush=True)
    finally:
        REF.step_zone = original
    return rows


# --- simulator timing ----------------------------------------------------------------------
def node_extras(sim: Simulation, reps: int) -> tuple[float, float]:
    """CPU seconds of what ``usv_sim/node.py`` does beyond ``sim.step()`` that grows with the
    vessels: one ``/obstacles/tracks`` message (``_publish_state``'s tracks part) and one
    ``/diagnostics`` message (``_publish_diagnostics``: a zone entry per vessel), each built
    and serialised as the node does it (medians of ``reps``)."""
    from usv_sim.node import NODE_NAME, ZONE_NAMES
    stamp = cv.ns_to_stamp(round(sim.time * 1e9))
    tr, dg = [], []
    for _ in range(reps):
        t = cpu()
        msg = cv.tracks_to_cloud(sim.planner_tracks(), stamp)
        if serialize_message is not None:
            serialize_message(msg)
        tr.append(cpu() - t)
        t = cpu()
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
        msg = cv.make_diagnostic_array(name=f'{NODE_NAME}: simulation', level=0,
                                       message=f'{goal_d:.0f} m to the goal', values=values,
                                       stamp=stamp, hardware_id=sim.scenario.name)
        if serialize_message is not None:
            serialize_message(msg)
        dg.append(cpu() - t)
    return statistics.median(tr), statistics.median(dg)


def _timed(fn, acc: list):
    """``fn`` wrapped to add its CPU time to ``acc[0]``."""
    def wrapper(*a, **k):
        t = cpu()
        try:
            return fn(*a, **k)
        finally:
            acc[0] += cpu() - t
    return wrapper


class SimBench:
    """Curve 5: simulations of workspace 1 among the first n of a pool of random vessels."""

    def __init__(self, base: Scenario, n_max: int):
        self.base = base
        self.params = load_vessel_params(vessel_params_path(base))
        self.rows = straight_plan(base)
        self.pool = line_vessels(base, n_max, seed=1)

    def new_sim(self, n: int) -> Simulation:
        sim = Simulation(dataclasses.replace(self.base, vessels=self.pool[:n]), self.params,
                         dt=SIM_DT)
        sim.set_plan(self.rows)
        for _ in range(20):  # first calls (JIT dispatch, caches), untimed
            sim.step()
        return sim

    def run(self, counts, sim_seconds: float, repeats: int) -> dict:
        """Per vessel count, medians over ``repeats`` of CPU seconds per step: the plain
        ``Simulation.step`` loop; in a second run of the same steps with the step's parts
        wrapped in timers, guidance + dynamics, traffic states and judging; and the node's
        extras per message at the end of that run (:func:`node_extras`)."""
        steps = int(round(sim_seconds / SIM_DT))
        keys = ('step', 'ship', 'traffic', 'judging', 'tracks', 'diag')
        res = {k: [[] for _ in counts] for k in keys}
        for rep in range(repeats):
            for i, n in enumerate(counts):
                sim = self.new_sim(n)
                t = cpu()
                for _ in range(steps):
                    sim.step()
                res['step'][i].append((cpu() - t) / steps)
                sim = self.new_sim(n)
                acc = {k: [0.0] for k in ('ship', 'traffic', 'judging')}
                sim.guidance.command = _timed(sim.guidance.command, acc['ship'])
                sim.ship.step = _timed(sim.ship.step, acc['ship'])
                sim.traffic.states = _timed(sim.traffic.states, acc['traffic'])
                sim.encounters.update = _timed(sim.encounters.update, acc['judging'])
                for _ in range(steps):
                    sim.step()
                for k, v in acc.items():
                    res[k][i].append(v[0] / steps)
                tr, dg = node_extras(sim, max(20, steps // 20))
                res['tracks'][i].append(tr)
                res['diag'][i].append(dg)
            print(f'  simulator: repeat {rep + 1}/{repeats} done', file=sys.stderr, flush=True)
        return {key: [statistics.median(v) for v in val] for key, val in res.items()}

    def profile(self, n: int, steps: int, top: int = 8) -> list[tuple[str, float, float, int]]:
        """cProfile of ``steps`` steps among n vessels: (function, share of own time, share
        of cumulative time, calls per step) of the ``top`` functions by own time."""
        sim = self.new_sim(n)
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(steps):
            sim.step()
        prof.disable()
        st = pstats.Stats(prof)
        total = st.total_tt
        rows = []
        for (file, line, fn), (_, ncalls, tt, ct, _) in st.stats.items():
            where = f'{Path(file).parent.name}/{Path(file).name}:{line}({fn})' if line else fn
            rows.append((where, tt / total, ct / total, ncalls / steps))
        rows.sort(key=lambda r: -r[1])
        return rows[:top]


# --- fits and tables -----------------------------------------------------------------------
def slope(xs, ys) -> float:
    """Least-squares slope of log y on log x over the points with x > 0 and y > 0."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys)
           if x > 0 and y > 0 and math.isfinite(y)]
    if len(pts) < 2:
        return math.nan
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def incremental_slope(xs, ys, x_min: float = INCREMENTAL_FROM) -> float:
    """Slope of log (y - y(0)) on log x over x >= ``x_min``: how the cost above the
    0-vessel cost grows (1 = a constant cost per vessel)."""
    y0 = ys[list(xs).index(0)]
    pts = [(x, y - y0) for x, y in zip(xs, ys) if x >= x_min]
    if any(not d > 0 for _, d in pts):  # an increment within the noise: no fit
        return math.nan
    return slope(*zip(*pts)) if pts else math.nan


class Report:
    """Collects the slopes and the figure's panels while printing the tables."""

    def __init__(self):
        self.slopes: dict[str, float] = {}
        self.panels: list[dict] = []

    def slope(self, curve: str, series: str, value: float, *, kind: str = 'slope') -> float:
        """Print ``kind[curve/series] = value`` (``slope``: a log-log fit; ``above-0 slope``:
        :func:`incremental_slope`, nan when the increments are not all above the noise)."""
        self.slopes[f'{kind}:{curve}/{series}'] = value
        print(f'{kind}[{curve}/{series}] = {value:.3f}')
        return value

    def plan_curve(self, title: str, panel_title: str, xname: str, xlabel: str, xs,
                   extra: dict, timing: dict, curve: str, *, slope_from: float = 0,
                   zero_line: bool = False) -> dict:
        """One markdown table (x, ``extra`` columns, each algorithm's median CPU ms per
        iteration and ratio to the first point, ACO's CPU min-max over the repeats, its wall
        ms, infeasible ants and best path steps), each algorithm's slope, and a panel."""
        print(f'\n{title}')
        head = [xname, *extra] + [h for a in ALGS for h in (f'{LABELS[a]} [ms/it]', '÷ first')]
        far = 'aco_far' in timing
        if far:
            head += ['ACO, vessels 100 km away [ms/it]', '÷ first']
        head += ['ACO min-max [ms/it]', 'ACO wall [ms/it]', 'ACO infeasible ants',
                 'ACO best path steps']
        print('| ' + ' | '.join(head) + ' |')
        print('|' + '---|' * len(head))
        reps = timing['repeats']
        meds = {a: [med(v) for v in timing[a]] for a in ALGS}
        ok = {a: [2 * f > reps for f in timing['found/' + a]] for a in ALGS}
        for i, x in enumerate(xs):
            cells = [f'{x:g}', *(str(col[i]) for col in extra.values())]
            for a in ALGS:
                found = timing['found/' + a][i]
                note = '' if found == reps else f' ({found}/{reps} found a path)'
                cells += [f'{meds[a][i]:.3f}{note}', f'{meds[a][i] / meds[a][0]:.2f}']
            if far:
                mf = [med(v) for v in timing['aco_far']]
                cells += [f'{mf[i]:.3f}', f'{mf[i] / mf[0]:.2f}']
            cells += [f'{min(timing["aco"][i]):.3f}-{max(timing["aco"][i]):.3f}',
                      f'{timing["aco_wall"][i]:.3f}', f'{timing["infeasible"][i]:.0%}',
                      f'{timing["steps"][i]:.0f}']
            print('| ' + ' | '.join(cells) + ' |')
        series = []
        for a in ALGS:
            fit = [i for i, x in enumerate(xs) if x >= slope_from and x > 0]
            keep = [i for i in fit if ok[a][i]]
            label = LABELS[a]
            if len(keep) < 2:  # too few points with a path (a --quick run): fit them all
                keep, label = fit, f'{LABELS[a]} (incl. points without a path)'
            elif len(keep) < len(fit):
                label = f'{LABELS[a]} (w/o points without a path)'
            s = self.slope(curve, LABELS[a], slope([xs[i] for i in keep],
                                                   [meds[a][i] for i in keep]))
            ser = {'x': [xs[i] for i in keep], 'y': [meds[a][i] for i in keep],
                   'label': label, 'slope': s}
            if zero_line:
                inc = self.slope(curve, LABELS[a], incremental_slope(xs, meds[a]),
                                 kind='above-0 slope')
                ser['y0'] = meds[a][list(xs).index(0)]
                ser['label'] = f'{label} (above 0 vessels: {inc:.2f})'
            series.append(ser)
        if far:
            label = 'ACO, vessels 100 km away'
            fit = [i for i, x in enumerate(xs) if x >= slope_from and x > 0]
            s = self.slope(curve, label, slope([xs[i] for i in fit], [mf[i] for i in fit]))
            inc = self.slope(curve, label, incremental_slope(xs, mf), kind='above-0 slope')
            series.append({'x': [xs[i] for i in fit], 'y': [mf[i] for i in fit], 'y0': mf[0],
                           'slope': s, 'style': 's--',
                           'label': f'{label}: the ants of 0 vessels (above 0: {inc:.2f})'})
            per = np.polyfit(xs, mf, 1)[0] * 1e3
            print(f'ACO with the vessels 100 km away: {per:.1f} µs per vessel per iteration '
                  f'(linear fit); the same objective as with no vessel, every seed: '
                  f'{"yes" if timing["far_same"] else "NO"}')
        self.panels.append({'title': panel_title, 'xlabel': xlabel,
                            'ylabel': 'CPU ms per iteration', 'series': series})
        return meds


# --- the figure ----------------------------------------------------------------------------
def plot(path: Path, panels: list[dict]) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    plain = FuncFormatter(lambda v, _: f'{v:g}')

    cols = 4
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.6 * rows), squeeze=False)
    for ax, panel in zip(axes.ravel(), panels):
        for series in panel['series']:
            xs, ys = np.asarray(series['x'], float), np.asarray(series['y'], float)
            keep = (xs > 0) & (ys > 0) & np.isfinite(ys)
            (line,) = ax.plot(xs[keep], ys[keep], series.get('style', 'o-'),
                              label=f'{series["label"]}, slope {series["slope"]:.2f}')
            if 'y0' in series:  # the 0-vessel value, which a log axis cannot place
                ax.axhline(series['y0'], ls=':', lw=1, color=line.get_color())
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xticks(sorted({x for s in panel['series'] for x in s['x'] if x > 0}))
        ax.xaxis.set_major_formatter(plain)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(panel['xlabel'])
        ax.set_ylabel(panel['ylabel'])
        ax.set_title(panel['title'], fontsize=9.5)
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=7, loc='upper left')
        if panel.get('note'):
            ax.text(0.98, 0.02, panel['note'], transform=ax.transAxes, fontsize=7,
                    ha='right', va='bottom', color='0.35')
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    fig.suptitle('usv_planner cost curves (bench/bench_scaling.py): medians, log-log axes, '
                 'slopes = least-squares fits of log y on log x', fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


# --- main ----------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true', help='a short smoke run')
    ap.add_argument('--iterations', type=int, default=None, help='per plan (300; quick 40)')
    ap.add_argument('--repeats', type=int, default=None, help='per point (5; quick 1)')
    ap.add_argument('--sim-seconds', type=float, default=None,
                    help='simulated per simulator point (60; quick 5)')
    ap.add_argument('--out', type=Path, default=ROOT / 'docs' / 'scaling.png')
    ap.add_argument('--count-steps', action='store_true',
                    help='add 2c, the exact step counts of the vessel curve (slow)')
    args = ap.parse_args(argv)
    q = args.quick
    iters = args.iterations or (40 if q else 300)
    reps = args.repeats or (1 if q else 5)
    sim_s = args.sim_seconds or (5.0 if q else 60.0)
    if iters < 1 or reps < 1 or not sim_s > 0:
        ap.error('--iterations, --repeats and --sim-seconds must be > 0')
    wall0 = time.perf_counter()

    base = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    resolutions = (100.0, 50.0) if q else (100.0, 50.0, 25.0)
    vessel_counts = (0, 1, 10, 20) if q else (0, 1, 2, 5, 10, 20, 50)
    populations = (10, 30, 100) if q else (10, 30, 100, 300)
    distances = (2000.0, 4000.0, 8000.0) if q else (2000.0, 4000.0, 8000.0, 16000.0)
    sim_counts = (0, 1, 10, 30) if q else (0, 1, 10, 30, 100)

    warm = build_problem(base)
    for alg in ALGS:
        plan(warm, alg, iterations=2, seed=0)  # compile or load the JIT cache, untimed
    print(f'bench_scaling: {iters} iterations per plan, median of {reps} repeat(s) '
          f'(seeds 0..{reps - 1}), {sim_s:g} sim s per simulator point'
          f'{" (--quick)" if q else ""}; CPU time of this thread')
    rep = Report()

    # 1. grid
    grid_sc = [dataclasses.replace(base, grid_resolution=r) for r in resolutions]
    builds = [time_build(s, 1 if q else 3) for s in grid_sc]
    probs = [build_problem(s) for s in grid_sc]
    cells = [p.nx * p.ny for p in probs]
    rep.plan_curve('## 1. Plan time vs grid size (workspace 1: 10 km square, 9 islands, 4 '
                   'vessels; grid_resolution refined)',
                   '1. grid (workspace 1 at 100 / 50 / 25 m)', 'nodes', 'grid nodes', cells,
                   {'res [m]': [f'{r:g}' for r in resolutions],
                    'max steps': [p.max_steps for p in probs],
                    'evaporation [ms/it]': [f'{time_evaporation(c):.3f}' for c in cells]},
                   time_plans(probs, iters, reps, 'grid'), 'grid')

    print('\n## 1b. One-off problem build vs grid size (CPU s, static-grid cache emptied)')
    print('| nodes | static_masks [s] | geodesic [s] | viability [s] | build_problem [s] '
          '| ÷ first |')
    print('|---|---|---|---|---|---|')
    for c, b in zip(cells, builds):
        print(f'| {c} | {b["masks"]:.3f} | {b["geodesic"]:.3f} | {b["viable"]:.3f} | '
              f'{b["total"]:.3f} | {b["total"] / builds[0]["total"]:.2f} |')
    series = []
    for key, label in (('total', 'build_problem'), ('masks', 'grid.static_masks'),
                       ('geodesic', 'geodesic Dijkstra'), ('viable', 'viability search')):
        ys = [b[key] for b in builds]
        series.append({'x': cells, 'y': ys, 'label': label,
                       'slope': rep.slope('build', label, slope(cells, ys))})
    rep.panels.append({'title': '1b. one-off problem build vs grid', 'xlabel': 'grid nodes',
                       'ylabel': 'CPU seconds', 'series': series})

    # 2. vessels
    bare = base.without_vessels()
    pool = line_vessels(bare, max(vessel_counts), seed=0)
    probs = [build_problem(dataclasses.replace(bare, vessels=pool[:n])) for n in vessel_counts]
    rep.plan_curve('## 2. Plan time vs vessels (workspace 1 at 100 m, random vessels meeting '
                   'the straight start-goal line)',
                   '2. vessels (workspace 1 at 100 m; dotted: 0 vessels)', 'vessels',
                   'vessels', vessel_counts, {},
                   time_plans(probs, iters, reps, 'vessels', far=[
                       build_problem(dataclasses.replace(bare, vessels=far_vessels(pool[:n])))
                       for n in vessel_counts]),
                   'vessels', slope_from=1, zero_line=True)

    zone_counts = [n for n in vessel_counts if n > 0]
    zt = time_step_zone(bare, [0] + zone_counts, 20000 if q else 200000, 1 if q else 5)
    print('\n## 2b. step_zone per call vs vessels (a 100 m step, 3 substeps; CPU ns)')
    print('| vessels | all far [ns] | ÷ 1 vessel | all near [ns] | ÷ 1 vessel |')
    print('|---|---|---|---|---|')
    for i, n in enumerate([0] + zone_counts):
        print(f'| {n} | {zt["far"][i]:.1f} | {zt["far"][i] / zt["far"][1]:.2f} | '
              f'{zt["near"][i]:.1f} | {zt["near"][i] / zt["near"][1]:.2f} |')
    series = []
    for key, label in (('far', 'all far (reach test only)'),
                       ('near', 'all near (3 substeps scored)')):
        per = np.polyfit(zone_counts, zt[key][1:], 1)[0]
        print(f'step_zone, {label}: {per:.2f} ns per vessel (linear fit)')
        s = rep.slope('step_zone', key, slope(zone_counts, zt[key][1:]))
        inc = rep.slope('step_zone', key, incremental_slope([0] + zone_counts, zt[key]),
                        kind='above-0 slope')
        series.append({'x': zone_counts, 'y': zt[key][1:], 'y0': zt[key][0], 'slope': s,
                       'label': f'{label}: {per:.1f} ns/vessel (above 0: {inc:.2f})'})
    rep.panels.append({'title': '2b. step_zone per call vs vessels (dotted: 0 vessels)',
                       'xlabel': 'vessels', 'ylabel': 'CPU ns per call', 'series': series})

    if args.count_steps:
        t_count = time.perf_counter()
        rows = count_steps(bare, pool, vessel_counts, iters)
        t_count = time.perf_counter() - t_count
        print('\n## 2c. ACO per iteration vs vessels, counted on the reference backend '
              '(seed 0)')
        print('| vessels | kernel CPU [ms/it] | step_zone calls | red rejections | steps '
              'taken | near vessels per call | same objective |')
        print('|---|---|---|---|---|---|---|')
        for r in rows:
            print(f'| {r["n"]} | {r["ms"]:.3f} | {r["calls"]:.0f} | {r["red"]:.0f} | '
                  f'{r["calls"] - r["red"]:.0f} | {r["near"] / max(r["calls"], 1):.2f} | '
                  f'{"yes" if r["same"] else "NO"} |')
        print(f'(2c took {t_count:.0f} s wall)')

    # 3. population
    probs = [build_problem(base.with_optimizer(population=n)) for n in populations]
    rep.plan_curve('## 3. Plan time vs population (workspace 1 at 100 m)',
                   '3. population (workspace 1 at 100 m)', 'ants', 'ants (PSO: particles)',
                   populations, {}, time_plans(probs, iters, reps, 'population'),
                   'population')

    # 4. path length
    probs = [build_problem(long_world(base, d)) for d in distances]
    rep.plan_curve('## 4. Plan time vs start-goal distance (18 x 10 km world at 100 m, '
                   '181 x 101 nodes, 18 islands, no vessels)',
                   '4. start-goal distance (18 x 10 km world at 100 m)', 'km',
                   'start-goal distance [km]', [d / 1000.0 for d in distances],
                   {'geodesic [km]': [f'{p.lower_bound_m / 1000:.2f}' for p in probs]},
                   time_plans(probs, iters, reps, 'path length'), 'path length')

    # 5. simulator
    sb = SimBench(base, max(sim_counts))
    sim = sb.run(sim_counts, sim_s, 1 if q else 3)
    node = [s + tr / PUBLISH_EVERY + dg / DIAG_EVERY
            for s, tr, dg in zip(sim['step'], sim['tracks'], sim['diag'])]
    print(f'\n## 5. Simulator vs vessels (workspace 1, dt {SIM_DT} s, straight plan, '
          f'{sim_s:g} sim s per point; CPU µs per step; RTF = dt / step; the node\'s '
          f'messages per message, and amortised in "node per step")')
    print('| vessels | step [µs] | ÷ first | RTF | guidance+dynamics [µs] | traffic [µs] | '
          'judging [µs] | tracks msg [µs] | diagnostics msg [µs] | node per step [µs] | '
          'node RTF |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    for i, n in enumerate(sim_counts):
        s = sim['step'][i]
        print(f'| {n} | {s * 1e6:.0f} | {s / sim["step"][0]:.2f} | {SIM_DT / s:.0f} | '
              f'{sim["ship"][i] * 1e6:.0f} | {sim["traffic"][i] * 1e6:.0f} | '
              f'{sim["judging"][i] * 1e6:.0f} | {sim["tracks"][i] * 1e6:.0f} | '
              f'{sim["diag"][i] * 1e6:.0f} | {node[i] * 1e6:.0f} | {SIM_DT / node[i]:.0f} |')
    panel_a, panel_b = [], []
    for ys, label, panel in ((sim['step'], 'Simulation.step', panel_a),
                             (node, 'step + node messages', panel_a),
                             (sim['judging'], 'encounters.update (judging)', panel_b),
                             (sim['traffic'], 'traffic.states', panel_b),
                             (sim['tracks'], 'tracks message', panel_b),
                             (sim['diag'], 'diagnostics message', panel_b)):
        us = [y * 1e6 for y in ys]
        s = rep.slope('simulator', label, slope(sim_counts[1:], us[1:]))
        inc = rep.slope('simulator', label, incremental_slope(sim_counts, us),
                        kind='above-0 slope')
        panel.append({'x': sim_counts[1:], 'y': us[1:], 'y0': us[0], 'slope': s,
                      'label': f'{label} (above 0: {inc:.2f})'})
    per_vessel = np.polyfit(sim_counts, sim['step'], 1)[0] * 1e6
    per_node = np.polyfit(sim_counts, node, 1)[0] * 1e6
    print(f'Simulation.step: {per_vessel:.1f} µs per vessel per step (linear fit), with the '
          f'node\'s messages {per_node:.1f}; RTF {SIM_DT / sim["step"][0]:.0f} with no vessel, '
          f'{SIM_DT / sim["step"][-1]:.0f} with {sim_counts[-1]} '
          f'(node {SIM_DT / node[0]:.0f} and {SIM_DT / node[-1]:.0f})')
    rep.panels.append({'title': '5. simulator step vs vessels (in-process, dt 0.05 s; '
                                'dotted: 0 vessels)', 'xlabel': 'vessels',
                       'ylabel': 'CPU µs per step (RTF = 50000 / µs)', 'series': panel_a})
    rep.panels.append({'title': '5. its per-vessel parts (per call / per message)',
                       'xlabel': 'vessels', 'ylabel': 'CPU µs', 'series': panel_b})

    n_prof = sim_counts[-1]
    prof_steps = 100 if q else 400
    print(f'\n## 5b. Where a step\'s time goes with {n_prof} vessels (cProfile of {prof_steps} '
          f'steps; its overhead inflates small calls)')
    print('| function | own time | with callees | calls per step |')
    print('|---|---|---|---|')
    for where, own, cum, calls in sb.profile(n_prof, prof_steps):
        print(f'| {where} | {own:.0%} | {cum:.0%} | {calls:g} |')

    plot(args.out, rep.panels)
    print(f'\nfigure: {args.out}; {time.perf_counter() - wall0:.0f} s wall in all')
    return 0


if __name__ == '__main__':
    sys.exit(main())
