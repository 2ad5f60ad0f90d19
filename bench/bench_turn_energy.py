"""What a turn costs the hull: the simulator flies straight and zig-zag plans at each speed mode.

Run: .venv/bin/python bench/bench_turn_energy.py

Each plan is 40 grid steps of 100 m at one speed, smoothed with the flight planner's fillets
(radius: ``usv_planner.flight.vessel_defaults``), flown by ``usv_sim.simulation.Simulation``
(LOS guidance, speed keeping, CyberShip II at 1:70) with no traffic. The extra energy over
the planner's straight-surge estimate (``usv_planner.cost.energy_J``, corrected by the
straight plan's own sim/planner ratio) divided by the plan's total grid heading change gives
J per degree of turn at that speed: the default of ``optimizer.turn_energy`` (#10 item 2).
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import sys
from pathlib import Path

import numpy as np

from usv_interfaces_py.scenario import SPEED_MODES, load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.cost import delta_teta, energy_J
from usv_planner.flight import vessel_defaults
from usv_planner.smoothing import smooth_path
from usv_sim.energy import speed_mode_energy
from usv_sim.simulation import Simulation

ROOT = Path(__file__).resolve().parent.parent

PATTERNS = {'straight': ([(1, 0)], 5), 'zigzag 0/26.6 deg every 5 steps': ([(1, 0), (2, 1)], 5),
            'zigzag 0/26.6/45/26.6 deg every 4 steps': ([(1, 0), (2, 1), (1, 1), (2, 1)], 4),
            'zigzag 0/26.6 deg every 2 steps': ([(1, 0), (2, 1)], 2)}


def fly(sc, params, speed, pattern, run, radius):
    power, accel = speed_mode_energy(params)
    rows, t, x, y = [(0.0, 0.0, 0.0, 0.0, speed)], 0.0, 0.0, 0.0
    for k in range(40):
        dx, dy = pattern[(k // run) % len(pattern)]
        t += 100 * math.hypot(dx, dy) / speed
        x, y = x + 100 * dx, y + 100 * dy
        rows.append((t, x, y, math.atan2(dy, dx), speed))
    rows = np.array(rows)
    s = dataclasses.replace(sc, start=(0.0, 0.0, 0.0, speed), goal=(x, y), vessels=(),
                            static_obstacles=np.zeros((0, 3)),
                            bounds=(-2000.0, x + 2000.0, -4000.0, y + 4000.0))
    sim = Simulation(s, params)
    sim.set_plan(smooth_path(rows, radius))
    sim.run(3 * t)
    return (sim.energy_J, energy_J(rows, power, accel, SPEED_MODES), delta_teta(rows) * 45.0,
            sim.summary()['reached_goal'])


def main() -> int:
    sc = load_scenario(ROOT / 'config/workspace1.yaml')
    params = load_vessel_params(vessel_params_path(sc))
    radius = vessel_defaults(params)[1]
    print(f'fillet radius {radius:.0f} m')
    print('| speed [m/s] | plan | turns [deg] | sim [MJ] | planner [MJ] | sim / planner '
          '| extra per degree [MJ] |')
    print('|---|---|---|---|---|---|---|')
    table = [0.0]
    for speed in SPEED_MODES[1:]:
        per_deg = []
        ratio0 = None
        for name, (pattern, run) in PATTERNS.items():
            es, ep, turn, ok = fly(sc, params, speed, pattern, run, radius)
            if ratio0 is None:
                ratio0 = es / ep
                extra = float('nan')
            else:
                extra = (es - ratio0 * ep) / turn
                per_deg.append(extra)
            print(f'| {speed} | {name}{"" if ok else " (goal not reached)"} | {turn:.0f} | '
                  f'{es / 1e6:.0f} | {ep / 1e6:.0f} | {es / ep:.3f} | {extra / 1e6:.2f} |')
        table.append(statistics.median(per_deg))
    print('turn_energy [J/deg] (median per speed mode):',
          '[' + ', '.join(f'{v:.3g}' for v in table) + ']')
    return 0


if __name__ == '__main__':
    sys.exit(main())
