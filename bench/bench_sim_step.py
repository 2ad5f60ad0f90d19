"""Benchmark: ``Simulation.step`` steps/s with 4 and 10 vessels next to the bare dynamics.

Run: .venv/bin/python bench/bench_sim_step.py [--steps 20000] [--repeats 5]
     [--baseline DIR ...]

Workspace 1 (9 islands) with its 4 vessels, and with 6 more (10), the USV following a
straight plan start -> goal at 5 m/s (goal tolerance < 0, so the judging never stops).
Columns: ``Simulation.step`` (guidance, dynamics, traffic, judging), ``Simulation.advance``
(the same pieces, many steps per call; when the tree has it), ``CyberShip2.step`` (the bare
dynamics, one Python call per step) and ``CyberShip2.run`` (the bare dynamics, all steps in
one numba call); ratios are against ``CyberShip2.step``. Every figure is the median of
``--repeats`` timings (process CPU time) of ``--steps`` steps.

``--baseline DIR`` measures another code tree too (e.g. a frozen ``git archive`` of an older
revision, with ``usv_sim``, ``usv_interfaces_py``), in a subprocess, in the same run, and
prints the speed-up of this tree over it: the comparison is only meaningful side by side on
one machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_MEASURE = r'''
import dataclasses, json, math, statistics, sys, time
import numpy as np
from usv_interfaces_py.scenario import load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.cybership2 import ActuatorCommand, CyberShip2
from usv_sim.simulation import Simulation

scenario_path, steps, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
sc0 = load_scenario(scenario_path)
params = load_vessel_params(vessel_params_path(sc0))


def median_rate(fn, n):
    rates = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        rates.append(n / max(time.process_time() - t0, 1e-9))
    return statistics.median(rates)


def with_vessels(sc, n):
    vs = list(sc.vessels)
    k = 0
    while len(vs) < n:  # more traffic: copies of the scenario's vessels, shifted and turned
        v = sc.vessels[k % len(sc.vessels)]
        k += 1
        vs.append(dataclasses.replace(v, id=100 + k, x=v.x + 150.0 * k, y=v.y - 120.0 * k,
                                      heading=v.heading + 0.3 * k, route=()))
    return dataclasses.replace(sc, vessels=tuple(vs[:n]))


out = {}
for n in (4, 10):
    sc = with_vessels(sc0, n)
    (x0, y0), (x1, y1) = sc.start[:2], sc.goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, 20)
    plan = np.column_stack([f * d / 5.0, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.zeros(20), np.full(20, 5.0)])

    def fresh():
        sim = Simulation(sc, params, goal_tolerance_m=-1.0)
        sim.set_plan(plan)
        return sim

    sim = fresh()
    for _ in range(200):  # compile / load caches
        sim.step()

    def run_step():
        s = fresh()
        for _ in range(steps):
            s.step()

    out[f'step_{n}'] = median_rate(run_step, steps)
    if hasattr(Simulation, 'advance'):
        sim.advance(10)

        def run_advance():
            s = fresh()
            s.advance(steps)

        out[f'advance_{n}'] = median_rate(run_advance, steps)
cmd = ActuatorCommand.straight(3.0, 0.1)
ship = CyberShip2(params, log_capacity=0)
ship.step(0.05, cmd)
out['dyn_step'] = median_rate(lambda: [ship.step(0.05, cmd) for _ in range(steps)], steps)
ship.run(10, 0.05, cmd)
out['dyn_run'] = median_rate(lambda: ship.run(steps, 0.05, cmd), steps)
print(json.dumps(out))
'''


def measure(tree: Path, scenario: Path, steps: int, repeats: int) -> dict:
    res = subprocess.run([sys.executable, '-c', _MEASURE, str(scenario), str(steps),
                          str(repeats)], cwd=tree, capture_output=True, text=True,
                         env={'PYTHONPATH': str(tree), 'PATH': '/usr/bin:/bin'})
    if res.returncode != 0:
        raise SystemExit(f'measuring {tree} failed:\n{res.stderr}')
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scenario', default=str(ROOT / 'config' / 'workspace1.yaml'))
    ap.add_argument('--steps', type=int, default=20000)
    ap.add_argument('--repeats', type=int, default=5)
    ap.add_argument('--baseline', nargs='*', default=[], help='other code trees to measure')
    a = ap.parse_args(argv)
    trees = [('this tree', ROOT)] + [(f'baseline {p}', Path(p).resolve()) for p in a.baseline]
    results = {}
    for name, tree in trees:
        results[name] = measure(tree, Path(a.scenario).resolve(), a.steps, a.repeats)
    print(f'steps/s, median of {a.repeats} x {a.steps} steps (process CPU time), '
          f'{Path(a.scenario).name}, dt 0.05 s')
    print('| tree | vessels | Simulation.step | Simulation.advance | CyberShip2.step | '
          'CyberShip2.run | step / CyberShip2.step | CyberShip2.step / step | '
          'CyberShip2.run / step |')
    print('|---|---|---|---|---|---|---|---|---|')
    for name, r in results.items():
        for n in (4, 10):
            st, adv = r[f'step_{n}'], r.get(f'advance_{n}')
            print(f'| {name} | {n} | {st:,.0f} | {f"{adv:,.0f}" if adv else "-"} | '
                  f'{r["dyn_step"]:,.0f} | {r["dyn_run"]:,.0f} | {st / r["dyn_step"]:.3f} | '
                  f'{r["dyn_step"] / st:.1f}x slower | {r["dyn_run"] / st:.0f}x slower |')
    this = results['this tree']
    for name, r in results.items():
        if name == 'this tree':
            continue
        for n in (4, 10):
            best = max(this[f'step_{n}'], this.get(f'advance_{n}', 0.0))
            step = this[f'step_{n}'] / r[f'step_{n}']
            print(f'{n} vessels: this tree Simulation.step {step:.1f}x'
                  f' {name}, best of step/advance {best / r[f"step_{n}"]:.1f}x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
