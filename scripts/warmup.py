#!/usr/bin/env python3
"""Compile (or load from numba's cache) every JIT kernel once, so that the first plan of a new
process does not pay the compile on the clock: a tiny plan of every algorithm, one replan of
the closed-loop layer on workspace 1 (smoothing and clearance checks), and a few steps of the
CyberShip II dynamics. ``scripts/setup.sh`` runs it; it prints what it took.

    .venv/bin/python scripts/warmup.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    t0 = time.perf_counter()
    from usv_interfaces_py.scenario import load_scenario, vessel_params_path
    from usv_interfaces_py.vessel import load_vessel_params
    from usv_planner.flight import FlightParams, FlightPlanner, vessel_defaults
    from usv_planner.optimizers import ALGORITHMS
    from usv_planner.replanner import Replanner
    from usv_sim.simulation import Simulation

    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    params = load_vessel_params(vessel_params_path(sc))
    times = {}
    for alg in ALGORITHMS:
        times[alg] = Replanner(sc, algorithm=alg, iterations_per_replan=1).warmup()
    t = time.perf_counter()
    margin, radius = vessel_defaults(params)
    fp = FlightPlanner(Replanner(sc, iterations_per_replan=2, margin_m=margin),
                       FlightParams(turn_radius_m=radius))
    x, y, yaw, u = sc.start
    fp.replan(0.0, [x, y, yaw, u, 0.0, 0.0], None, None, sc.goal)
    times['flight'] = time.perf_counter() - t
    t = time.perf_counter()
    sim = Simulation(sc, params)
    for _ in range(5):
        sim.step()
    sim.advance(5)  # the compiled block loop (usv_sim._advance)
    times['dynamics'] = time.perf_counter() - t
    print('usv_planner JIT warm-up: ' + ', '.join(f'{k} {v:.1f} s' for k, v in times.items())
          + f'; {time.perf_counter() - t0:.1f} s in all', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
