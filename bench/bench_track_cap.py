"""Replan time against the number of tracks, with and without the node's ``max_tracks`` cap
(issue #20: 10,000 tracks stalled the planner; replan time grew about linearly).

Each replan is what ``planner_node`` runs (``PlannerConfig`` defaults on the scenario, the
FlightPlanner, the tracks capped by :func:`usv_interfaces_py.plausibility.nearest_tracks`
as the node caps them): the scenario's own vessels plus a crowd of vessels 40-60 km south
of the map (priced by the cost like any vessel, blocking nothing). Prints the median wall
time of ``--repeats`` replans per count, capped and (up to ``--max-uncapped``) uncapped.

    nice -n 10 .venv/bin/python bench/bench_track_cap.py --scenario config/workspace1.yaml
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from usv_interfaces_py.plausibility import nearest_tracks
from usv_planner.node import PlannerConfig, resolve_scenario_path


def tracks_of(scenario, crowd: int, seed: int) -> np.ndarray:
    rows = [[v.x, v.y, v.speed * math.cos(v.heading), v.speed * math.sin(v.heading),
             v.length, v.beam, v.id] for v in scenario.vessels]
    rng = np.random.default_rng(seed)
    extra = np.column_stack([rng.uniform(-50_000, 50_000, crowd),
                             rng.uniform(-60_000, -40_000, crowd), rng.uniform(-3, 3, (crowd, 2)),
                             np.full(crowd, 50.0), np.full(crowd, 10.0),
                             np.arange(1000, 1000 + crowd)])
    return np.vstack([np.asarray(rows).reshape(-1, 7), extra])


def median_replan_s(config: PlannerConfig, n_crowd: int, *, cap: int | None,
                    repeats: int) -> tuple[float, int]:
    base = config.load_scenario()
    planner = config.flight_planner(base)
    planner.replanner.warmup()
    sx, sy, heading, speed = base.start
    state = np.array([sx, sy, heading, speed, 0.0, 0.0])
    tracks = tracks_of(base, n_crowd, seed=1)
    times = []
    for k in range(repeats):
        t0 = time.perf_counter()
        planned = tracks if cap is None else nearest_tracks(tracks, state, cap)
        planner.replan(0.0, state, planned, None, base.goal, tracks_stamp_s=0.0, index=k)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), len(planned)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--scenario', default='config/workspace1.yaml')
    ap.add_argument('--counts', default='0,10,50,200,1000,10000',
                    help='crowd sizes (beside the scenario\'s vessels)')
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--max-uncapped', type=int, default=1000)
    args = ap.parse_args()
    config = PlannerConfig.from_values({'scenario': resolve_scenario_path(args.scenario)})
    print(f'{args.scenario}: {config.algorithm}, {config.iterations} iterations, max_tracks '
          f'{config.max_tracks}; median of {args.repeats} replans [s]')
    print(f'{"tracks":>7} {"capped":>8} {"planned":>8} {"uncapped":>9} {"ratio":>6}')
    for n in (int(c) for c in args.counts.split(',')):
        capped, planned = median_replan_s(config, n, cap=config.max_tracks, repeats=args.repeats)
        total = n + len(config.load_scenario().vessels)
        if n <= args.max_uncapped:
            uncapped, _ = median_replan_s(config, n, cap=None, repeats=args.repeats)
            print(f'{total:>7} {capped:8.3f} {planned:>8} {uncapped:9.3f} '
                  f'{uncapped / capped:6.2f}')
        else:
            print(f'{total:>7} {capped:8.3f} {planned:>8} {"-":>9} {"-":>6}')


if __name__ == '__main__':
    main()
