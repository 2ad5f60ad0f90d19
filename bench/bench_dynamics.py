"""Benchmark: CyberShip II dynamics steps/s (one numba call) and full Simulation.step rate.

Run: /tmp/venv/bin/python bench/bench_dynamics.py   (median of several runs, one core)
Target: >= 50,000 dynamics steps/s (a 200 s encounter at dt = 0.05 s in < 0.1 s CPU).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from usv_interfaces_py.scenario import load_scenario
from usv_sim.cybership2 import ActuatorCommand, CyberShip2
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.simulation import Simulation

ROOT = Path(__file__).resolve().parent.parent


def _median_rate(fn, steps: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        rates.append(steps / max(time.process_time() - t0, 1e-9))
    return statistics.median(rates)


def main() -> None:
    params = load_vessel_params()
    n = 4000  # 200 s at 0.05 s
    cmd = ActuatorCommand.straight(3.0, 0.2)
    ship = CyberShip2(params, log_capacity=0)
    ship.run(10, 0.05, cmd)  # compile / load cache
    rate = _median_rate(lambda: ship.run(n, 0.05, cmd), n, 7)
    print(f'dynamics (run, no log):      {rate:12,.0f} steps/s  '
          f'(200 s encounter: {n / rate * 1e3:.2f} ms CPU)')
    logged = CyberShip2(params, log_capacity=n * 8)
    rate = _median_rate(lambda: logged.run(n, 0.05, cmd), n, 7)
    print(f'dynamics (run, logged):      {rate:12,.0f} steps/s')
    one = CyberShip2(params, log_capacity=0)
    rate = _median_rate(lambda: [one.step(0.05, cmd) for _ in range(n)], n, 5)
    print(f'dynamics (step per call):    {rate:12,.0f} steps/s')

    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    rows = np.array([(0, 50, 500, 0, 5), (100, 550, 500, 0, 5), (180, 950, 500, 0, 5)], float)

    def run_sim():
        sim = Simulation(sc, params)
        sim.set_plan(rows)
        for _ in range(n):
            sim.step()

    run_sim()
    rate = _median_rate(run_sim, n, 5)
    print(f'Simulation.step (guidance, {len(sc.vessels)} vessels, encounter): '
          f'{rate:10,.0f} steps/s  (200 s: {n / rate:.2f} s CPU)')


if __name__ == '__main__':
    main()
