"""Benchmark: the closed loop in one process (Simulation + FlightPlanner, no ROS), over
scenarios and seeds, with the safe-arrival table.

Run: .venv/bin/python bench/bench_closed_loop.py [--scenario FILE|GLOB ...] [--seeds 0-15]
     [--iterations 50] [--replan-period 20] [--commit-horizon 40] [--margin M] ...
     [--traffic passive|compliant|mixed] [--workers 2] [--scheduler local|serial|ADDRESS]
     [--retries 1] [--json FILE]

What ``usv_demo`` does with two node processes, minus DDS: every ``--replan-period`` s of
sim time the FlightPlanner replans from where the USV will be a commit horizon ahead on the
plan in force (or from its state when off the plan), with the vessels predicted from the
simulator's tracks, and the Simulation follows the flyable plan (LOS guidance with schedule
keeping, CyberShip II at 1:70). Differences from the nodes: a plan is applied at its replan
time (no latency) and the tracks are exact. Defaults are the planner node's. A run is *safe*
when the simulator judges it so on the hulls (SPEC §7): goal reached within one hull length,
no collision, no grounding, no margin intrusion, no red-zone entry. Prints one row per run
and one per scenario (safe arrivals, the worst of each count, the closest hull-to-hull
approach, replan latency median and p95 [wall s]). Seeds make every run reproducible (the
seed is the planner's; the world is deterministic). ``--traffic`` sets the vessels'
behaviours before each run (``usv_sim.traffic.with_traffic``: ``passive`` as in the files,
``compliant`` every vessel gives way by the rules, ``mixed`` odd ids do and even ids do not);
the give-way alterations of reacting vessels are listed after the tables and kept in the
summaries (``traffic_events``).

The runs go through ``usv_tools.batch.run_jobs``: a dask LocalCluster of ``--workers``
processes by default, ``--scheduler ADDRESS`` for a running dask scheduler (its workers need
this package and the scenario files), ``--scheduler serial`` for this process alone; the
tables are the same (in job order) whichever runs them. A run that raises or whose worker dies
is reported and retried ``--retries`` times; one that still fails is listed after the tables
and the exit code is 1.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from usv_interfaces_py.scenario import load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.flight import (ESCAPE, LEAST_RISK, OUTCOMES, FlightParams, FlightPlanner,
                                vessel_defaults)
from usv_planner.parameters import default
from usv_planner.replanner import Replanner
from usv_interfaces_py.convert import array_to_path, sec_to_stamp
from usv_sim.node import plan_rows_from_path
from usv_sim.simulation import PlanError, Simulation
from usv_sim.traffic import TRAFFIC_MODES, with_traffic
from usv_tools import batch

ROOT = Path(__file__).resolve().parent.parent

COUNTS = ('collisions', 'groundings', 'margin_intrusions', 'red_zone_entries')


def closed_loop(path: str, seed: int, opts: dict) -> dict:
    """One run; the simulator's summary plus replan figures."""
    sc = with_traffic(load_scenario(path), opts.get('traffic', 'passive'))
    params = load_vessel_params(vessel_params_path(sc))
    noise_pos, noise_vel = opts['tracker_noise']
    sim = Simulation(sc, params, rng=np.random.default_rng(seed), sigma_pos=noise_pos,
                     sigma_vel=noise_vel)
    margin, radius = vessel_defaults(params)
    margin = margin if opts['margin'] is None else opts['margin']
    radius = radius if opts['turn_radius'] is None else opts['turn_radius']
    rp = Replanner(sc, algorithm=opts['algorithm'], iterations_per_replan=opts['iterations'],
                   seed=seed, escape_scale=opts['escape_scale'], margin_m=margin,
                   time_margin_s=opts.get('time_margin', default('time_margin')))
    fp = FlightPlanner(rp, FlightParams(commit_horizon_s=opts['commit_horizon'],
                                        replace_margin=opts['replace_margin'],
                                        deviation_m=opts['deviation'], turn_radius_m=radius,
                                        colregs=opts.get('colregs', True)))
    fp.warmup()
    steps = int(round(opts['period'] / sim.dt))
    n = dict(replans=0, no_plan=0, escapes=0, kept=0, committed=0, corners_kept=0, refused=0)
    outcomes = dict.fromkeys(OUTCOMES, 0)  # how many replans took each named outcome
    latency = []
    k = 0
    while sim.time < opts['time_limit'] and not sim.encounters.reached_goal:
        eta, nu = sim.pose, sim.body_velocity
        t0 = time.perf_counter()
        fl = fp.replan(sim.time, [*eta, *nu], sim.planner_tracks(), None, sc.goal, index=k)
        latency.append(time.perf_counter() - t0)
        k += 1
        n['replans'] += 1
        outcomes[fl.outcome] += 1
        if fl.ok:
            n['kept'] += fl.kept
            n['committed'] += fl.committed and not fl.kept
            n['escapes'] += fl.outcome in (ESCAPE, LEAST_RISK)
            if not fl.kept:
                n['corners_kept'] += fl.corners_kept
                # through the wire and the simulator node's check, as over DDS: a plan the
                # node would refuse is refused here too (the last good plan stays)
                try:
                    sim.set_plan(plan_rows_from_path(array_to_path(fl.path, stamp=sec_to_stamp(
                        sim.time))))
                except PlanError:
                    n['refused'] += 1
        else:
            n['no_plan'] += 1
        sim.advance(steps)  # the period's steps in one call; stops at the goal
    s = sim.summary()
    s.update(n, outcomes=outcomes, scenario=Path(path).stem, seed=seed,
             traffic=opts.get('traffic', 'passive'),
             traffic_events=sim.traffic.events(),
             latency_median_s=float(np.median(latency)) if latency else math.nan,
             latency_p95_s=float(np.percentile(latency, 95)) if latency else math.nan)
    return s


def _job(args):
    t0 = time.perf_counter()
    s = closed_loop(*args)
    s['wall_s'] = time.perf_counter() - t0
    return s


def parse_seeds(text: list[str]) -> list[int]:
    out: list[int] = []
    for item in text:
        for part in item.split(','):
            if '-' in part:
                a, b = part.split('-')
                out.extend(range(int(a), int(b) + 1))
            elif part:
                out.append(int(part))
    return out


def job_label(job: tuple) -> str:
    """``scenario seed k`` for a job ``(path, seed, opts)``."""
    return f'{Path(job[0]).stem} seed {job[1]}'


def run_status(s: dict) -> str:
    """``SAFE (reached; 7 s wall)`` for run summary ``s``."""
    bad = ', '.join(f'{s[c]} {c}' for c in COUNTS if s[c])
    return (f'{"SAFE" if s["safe"] else "unsafe"} ('
            f'{"reached" if s["reached_goal"] else "NOT reached"}'
            f'{", " + bad if bad else ""}; {s["wall_s"]:.0f} s wall)')


def run_batch(job_fn, jobs: list, a, **kw) -> tuple[list[dict], list]:
    """``job_fn`` over ``jobs`` with the batch options of ``a``: the summaries of the runs
    that succeeded (job order) and the failures. With ``a.json`` each summary is written
    there as a JSON line as its run ends; the file is rewritten in job order at the end."""
    jf = open(a.json, 'w') if a.json else None

    def save(_, s):
        jf.write(json.dumps(s) + '\n')
        jf.flush()

    try:
        res = batch.run_jobs(job_fn, jobs, scheduler=a.scheduler, workers=a.workers,
                             retries=a.retries, label=job_label, describe=run_status,
                             on_result=save if jf else None, **kw)
    finally:
        if jf:
            jf.close()
    results = [s for _, s in res.succeeded()]
    if a.json:
        Path(a.json).write_text(''.join(json.dumps(s) + '\n' for s in results))
    return results, res.failures


def print_failures(failures: list, retries: int) -> None:
    """The runs that failed after their retries, after the tables (stdout)."""
    if not failures:
        return
    print(f'\n**{len(failures)} run(s) FAILED** after {retries + 1} attempt(s), left out of '
          'the tables:')
    for f in failures:
        print(f'- {job_label(f.job)}: {f.error}')


def _violations(s: dict) -> str:
    """``0`` or ``2 (V1 sts, port_first; V3 ahead)``: a run's hard COLREG violations."""
    bad = [e for e in s.get('colregs', []) if e['violations']]
    if not bad:
        return '0'
    return f'{len(bad)} (' + '; '.join(f'V{e["vessel"]} {", ".join(e["violations"])}'
                                       for e in bad) + ')'


def _closest_hull(s: dict) -> float:
    vals = [c['hull_m'] for c in s.get('cpa', {}).values()]
    return min(vals) if vals else math.inf


def print_colregs_table(results: list[dict]) -> None:
    """The COLREG table (usv_sim.colregs_judge): per encounter kind, the encounters with a
    risk of collision, those with a hard violation (by code) and the rule score (mean, min)."""
    from usv_sim.colregs_judge import VIOLATIONS
    from usv_interfaces_py.colregs import KINDS
    enc = [e for s in results for e in s.get('colregs', []) if e['risk']]
    print('| encounter (risk of collision) | encounters | with a hard violation | '
          + ' | '.join(VIOLATIONS) + ' | rule score mean / min | closest hull [m] |')
    print('|---|---|---|' + '---|' * len(VIOLATIONS) + '---|---|')
    for kind in KINDS + ('all',):
        es = enc if kind == 'all' else [e for e in enc if e['kind'] == kind]
        if not es:
            continue
        bad = sum(1 for e in es if e['violations'])
        counts = ' | '.join(str(sum(v in e['violations'] for e in es)) for v in VIOLATIONS)
        sc = [e['score'] for e in es if e['score'] is not None]
        print(f'| {kind} | {len(es)} | {bad} ({100.0 * bad / len(es):.1f} %) | {counts} | '
              f'{statistics.mean(sc):.2f} / {min(sc):.2f} | '
              f'{min(e["cpa_hull_m"] for e in es):.0f} |')
    if results:
        tt = [s['travel_time_s'] for s in results if s['reached_goal']]
        en = [s['energy_J'] for s in results if s['reached_goal']]
        if tt:
            print(f'\ntravel time mean {statistics.mean(tt):.0f} s, energy mean '
                  f'{statistics.mean(en) / 1e6:.1f} MJ over {len(tt)} arrivals')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scenario', nargs='+',
                    default=['config/workspace1.yaml', 'config/workspace2.yaml'],
                    help='scenario files or globs (e.g. "config/encounters/*.yaml")')
    ap.add_argument('--seeds', nargs='+', default=['0-3'], help='e.g. 0-15 or 0,3,5')
    # the planner node's defaults (usv_planner.parameters)
    ap.add_argument('--algorithm', default=default('algorithm'))
    ap.add_argument('--iterations', type=int, default=default('iterations'), help='per replan')
    ap.add_argument('--replan-period', type=float, default=default('replan_period'),
                    help='[s of sim time]')
    ap.add_argument('--commit-horizon', type=float, default=default('commit_horizon'),
                    help='[s of sim time]')
    ap.add_argument('--replace-margin', type=float, default=default('replace_margin'))
    ap.add_argument('--deviation', type=float, default=default('deviation_limit'),
                    help='[m] off-plan distance that replans from the state')
    ap.add_argument('--margin', type=float, default=None,
                    help='[m] planning margin (default: half the hull + the tracking allowance)')
    ap.add_argument('--turn-radius', type=float, default=None,
                    help='[m] fillet radius (default: 2 x the turning radius at 5 m/s; 0 = no '
                         'smoothing)')
    ap.add_argument('--escape-scale', type=float, default=default('escape_scale'))
    ap.add_argument('--colregs', choices=('on', 'off'), default='on',
                    help='plan with COLREG roles (on, the planner node\'s default) or the '
                         'paper\'s symmetric domains (off)')
    ap.add_argument('--time-margin', type=float, default=default('time_margin'),
                    help='[s] schedule-slip margin: domains grow fore and aft by V x this')
    ap.add_argument('--time-limit', type=float, default=4000.0, help='[s of sim time]')
    ap.add_argument('--tracker-noise', type=float, nargs=2, default=(0.0, 0.0),
                    metavar=('SIGMA_POS_M', 'SIGMA_VEL_MS'),
                    help='Gaussian noise on the tracks the planner sees (1 sigma; the seed seeds '
                         'it too); the simulator judges the true vessels')
    ap.add_argument('--traffic', default='passive', choices=TRAFFIC_MODES,
                    help='vessel behaviours: as in the files (passive), all give way by the '
                         'rules (compliant), odd ids do and even ids do not (mixed)')
    batch.add_arguments(ap)
    ap.add_argument('--json', default=None, help='write every run summary here (JSON lines: '
                    'as the runs end, then rewritten in job order)')
    a = ap.parse_args(argv)
    if why := batch.check_arguments(a):
        ap.error(why)
    paths = []
    for p in a.scenario:
        hits = sorted(glob.glob(str(ROOT / p) if not Path(p).is_absolute() else p))
        if not hits:
            ap.error(f'--scenario {p}: no such file')
        paths.extend(hits)
    seeds = parse_seeds(a.seeds)
    opts = dict(algorithm=a.algorithm, iterations=a.iterations, period=a.replan_period,
                commit_horizon=a.commit_horizon, replace_margin=a.replace_margin,
                deviation=a.deviation, margin=a.margin, turn_radius=a.turn_radius,
                escape_scale=a.escape_scale, time_limit=a.time_limit,
                tracker_noise=tuple(a.tracker_noise), time_margin=a.time_margin,
                colregs=a.colregs == 'on', traffic=a.traffic)
    jobs = [(p, seed, opts) for p in paths for seed in seeds]
    print(f'{len(jobs)} runs ({len(paths)} scenarios x {len(seeds)} seeds); {opts}',
          file=sys.stderr)
    try:
        results, failures = run_batch(_job, jobs, a)
    except batch.BatchError as exc:
        print(f'bench_closed_loop: error: {exc}', file=sys.stderr)
        return 2
    print('| scenario | seed | safe | reached | time [s] | collisions | groundings | '
          'margin intrusions | red-zone entries | closest hull [m] | replans | kept | '
          'no plan | COLREG violations |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    for s in results:
        print(f'| {s["scenario"]} | {s["seed"]} | {"yes" if s["safe"] else "no"} | '
              f'{"yes" if s["reached_goal"] else "no"} | {s["travel_time_s"]:.0f} | '
              + ' | '.join(str(s[c]) for c in COUNTS)
              + f' | {_closest_hull(s):.0f} | {s["replans"]} | {s["kept"]} | {s["no_plan"]} | '
              f'{_violations(s)} |')
    print()
    print('| scenario | safe arrivals | reached | worst collisions / groundings / intrusions / '
          'red-zone entries | closest hull [m] | replan latency median / p95 [s] |')
    print('|---|---|---|---|---|---|')
    total = safe_total = 0
    for name in dict.fromkeys(s['scenario'] for s in results):
        rs = [s for s in results if s['scenario'] == name]
        safe = sum(s['safe'] for s in rs)
        total += len(rs)
        safe_total += safe
        worst = ' / '.join(str(max(s[c] for s in rs)) for c in COUNTS)
        lat_med = statistics.median(s['latency_median_s'] for s in rs)
        lat_p95 = max(s['latency_p95_s'] for s in rs)
        print(f'| {name} | {safe}/{len(rs)} | {sum(s["reached_goal"] for s in rs)}/{len(rs)} | '
              f'{worst} | {min(_closest_hull(s) for s in rs):.0f} | '
              f'{lat_med:.3f} / {lat_p95:.3f} |')
    print()
    print_colregs_table(results)
    print(f'\nplans the simulator node would refuse: {sum(s["refused"] for s in results)}')
    events = [(s, e) for s in results for e in s.get('traffic_events', ())]
    if events:
        print(f'\nvessel alterations (--traffic {a.traffic}):\n')
        print('| scenario | seed | t [s] | vessel | event | kind | range [m] | tcpa [s] | '
              'CPA [m] | course [deg] |')
        print('|---|---|---|---|---|---|---|---|---|---|')
        for s, e in events:
            print(f'| {s["scenario"]} | {s["seed"]} | {e["t"]:.1f} | {e["id"]} | {e["event"]} | '
                  f'{e["kind"] or "-"} | {e["range_m"]:.0f} | {e["tcpa_s"]:.0f} | '
                  f'{e["cpa_m"]:.0f} | {e["course_deg"]:.0f} |')
    print_failures(failures, a.retries)
    print(f'\n{safe_total}/{total} safe arrivals'
          f'{f"; {len(failures)} run(s) FAILED" if failures else ""}', file=sys.stderr)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
