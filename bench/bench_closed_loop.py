"""Benchmark: the closed loop in one process (Simulation + Replanner, no ROS), over seeds.

Run: .venv/bin/python bench/bench_closed_loop.py [--scenario config/workspace1.yaml ...]
     [--seeds 0 1 2 3] [--iterations 50] [--time-limit 600] [--escape-scale 0.25]

What the demo does with two node processes, minus DDS: every ``--replan-period`` s of sim
time the Replanner plans from the simulated USV state and the tracked vessels, and the
Simulation follows the plan (LOS guidance, CyberShip II at 1:70). Differences from the
nodes: a plan is applied at the replan time (no latency) and the tracks are exact. Prints
one row per run (reached goal, time, red-zone entries, static contacts, replans that gave
no plan, escape plans, closest approach) and the medians per scenario. Runs use two worker
processes; seeds make every run reproducible.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_planner.replanner import Replanner  # noqa: E402
from usv_interfaces_py.scenario import load_scenario  # noqa: E402
from usv_interfaces_py.vessel import load_vessel_params  # noqa: E402
from usv_sim.guidance import GuidanceGains  # noqa: E402
from usv_sim.simulation import Simulation  # noqa: E402


def closed_loop(scenario_path: str, seed: int, iterations: int, period: float,
                time_limit: float, escape_scale: float, planner_domain: dict,
                planner_grid: float = 0.0, planner_turn_spacing: int = 0,
                goal_tolerance: float | None = None, gains: tuple | None = None) -> dict:
    """One run; returns the simulator's summary plus replan counts. ``planner_domain``
    overrides ShipDomain fields for the planner only (the simulator scores with the
    scenario's)."""
    sc = load_scenario(scenario_path)
    params = load_vessel_params(ROOT / 'config' / sc.vessel_params)
    sim = Simulation(sc, params, goal_tolerance_m=goal_tolerance,
                     gains=GuidanceGains() if gains is None else GuidanceGains(
                         lookahead_m=gains[0], kp=gains[1], td=gains[2]))
    planner_sc = replace(sc, ship_domain=replace(sc.ship_domain, **planner_domain))
    if planner_grid > 0:
        planner_sc = replace(planner_sc, grid_resolution=planner_grid)
    if planner_turn_spacing > 0:
        planner_sc = planner_sc.with_optimizer(turn_spacing=planner_turn_spacing)
    rp = Replanner(planner_sc, iterations_per_replan=iterations, seed=seed,
                   escape_scale=escape_scale)
    rp.warmup()
    steps = int(round(period / sim.dt))
    no_plan = escapes = replans = 0
    runtimes = []
    while sim.time < time_limit and not sim.encounters.reached_goal:
        eta, nu = sim.pose, sim.body_velocity
        res = rp.replan(sim.time, [*eta, *nu], sim.planner_tracks(), None, sc.goal)
        replans += 1
        runtimes.append(res.runtime_s)
        if res.ok:
            sim.set_plan(res.path)
            escapes += res.escape
        else:
            no_plan += 1
        for _ in range(steps):
            sim.step()
            if sim.encounters.reached_goal:
                break
    s = sim.summary()
    s.update(scenario=Path(scenario_path).stem, seed=seed, replans=replans,
             no_plan=no_plan, escapes=escapes,
             replan_time_median_s=float(np.median(runtimes)) if runtimes else math.nan)
    return s


def _job(args):
    t0 = time.perf_counter()
    s = closed_loop(*args)
    s['wall_s'] = time.perf_counter() - t0
    return s


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scenario', nargs='+',
                    default=['config/workspace1.yaml', 'config/workspace2.yaml'])
    ap.add_argument('--seeds', nargs='+', type=int, default=[0, 1, 2, 3])
    ap.add_argument('--iterations', type=int, default=50, help='per replan')
    ap.add_argument('--replan-period', type=float, default=1.0, help='[s of sim time]')
    ap.add_argument('--time-limit', type=float, default=600.0, help='[s of sim time]')
    ap.add_argument('--escape-scale', type=float, default=0.25,
                    help='Replanner escape_scale (0 = no escape plans)')
    ap.add_argument('--planner-safety-distance', type=float, default=None,
                    help='[m] the planner plans with this USV safety distance (eq. 10-11) '
                         'instead of the scenario\'s; the simulator still scores with the '
                         'scenario\'s')
    ap.add_argument('--planner-t-sample', type=float, default=None,
                    help='[s] the planner sizes vessel domains with this t of eq. 13-14')
    ap.add_argument('--planner-grid', type=float, default=0.0,
                    help='[m] planner grid resolution (0 = the scenario\'s)')
    ap.add_argument('--planner-turn-spacing', type=int, default=0,
                    help='planner optimizer.turn_spacing (0 = the scenario\'s)')
    ap.add_argument('--goal-tolerance', type=float, default=None,
                    help='[m] simulator goal tolerance (default: max(2 cells, 10 m, the USV '
                         'length))')
    ap.add_argument('--gains', type=float, nargs=3, default=None,
                    metavar=('LOOKAHEAD_M', 'KP', 'TD_S'),
                    help='guidance gains instead of the shipped GuidanceGains()')
    ap.add_argument('--workers', type=int, default=2)
    a = ap.parse_args(argv)
    dom = {}
    if a.planner_safety_distance is not None:
        dom['usv_safety_distance'] = a.planner_safety_distance
    if a.planner_t_sample is not None:
        dom['t_sample'] = a.planner_t_sample
    jobs = [(str(ROOT / p) if not Path(p).is_absolute() else p, seed, a.iterations,
             a.replan_period, a.time_limit, a.escape_scale, dom, a.planner_grid,
             a.planner_turn_spacing, a.goal_tolerance, a.gains)
            for p in a.scenario for seed in a.seeds]
    print(f'{len(jobs)} runs, {a.workers} workers, {a.iterations} iterations per replan, '
          f'escape_scale {a.escape_scale:g}, planner domain overrides {dom}', file=sys.stderr)
    results = []
    with Pool(a.workers) as pool:
        for i, s in enumerate(pool.imap(_job, jobs), 1):
            results.append(s)
            print(f'[{i}/{len(jobs)}] {s["scenario"]} seed {s["seed"]}: '
                  f'{"reached" if s["reached_goal"] else "NOT reached"} '
                  f'({s["wall_s"]:.0f} s wall)', file=sys.stderr, flush=True)
    print('| scenario | seed | reached | time [s] | red-zone entries | static contacts | '
          'replans | no plan | escape plans | closest vessel [m] |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for s in results:
        closest = min(s['min_distance_m'].values()) if s['min_distance_m'] else math.nan
        print(f'| {s["scenario"]} | {s["seed"]} | {"yes" if s["reached_goal"] else "no"} | '
              f'{s["travel_time_s"]:.0f} | {s["red_zone_entries"]} | {s["static_contacts"]} | '
              f'{s["replans"]} | {s["no_plan"]} | {s["escapes"]} | {closest:.1f} |')
    print()
    print('| scenario | runs | reached | median red-zone entries | median static contacts | '
          'runs with 0 red and 0 contacts | median replans without a plan |')
    print('|---|---|---|---|---|---|---|')
    for name in dict.fromkeys(s['scenario'] for s in results):
        rs = [s for s in results if s['scenario'] == name]
        clean = sum(1 for s in rs if s['red_zone_entries'] == 0 and s['static_contacts'] == 0)
        print(f'| {name} | {len(rs)} | {sum(s["reached_goal"] for s in rs)} | '
              f'{statistics.median(s["red_zone_entries"] for s in rs):g} | '
              f'{statistics.median(s["static_contacts"] for s in rs):g} | {clean} | '
              f'{statistics.median(s["no_plan"] for s in rs):g} |')


if __name__ == '__main__':
    main()
