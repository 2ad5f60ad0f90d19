"""What #10's readings of the cost model change (README "Our readings"); prints a table.

    .venv/bin/python bench/bench_cost_readings.py [--iterations 3000] [--seeds 0-2]

ACO and ACOLS Out Teta on workspaces 1 and 2 (with their vessels), each with today's model
and with one of the first readings put back: the old acceleration table (extra energy against
holding the new speed for the speed-up's *time*), turns free, deposits once per row, no
islands' zones, eq. 21's D from the islands only, and the collision counted once (penalty
W_collision = 0 instead of the paper's second count). Every best path is re-scored under
today's model (its objective, energy with turns, Sigma P_i C_i with islands' rings), next to
its distance and its closest approach to an island's edge; medians over the seeds.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_interfaces_py.scenario import load_scenario  # noqa: E402
from usv_planner.cost import C_ENERGY, C_OF, C_PICI  # noqa: E402
from usv_planner.optimizers import evaluate_steps, plan  # noqa: E402
from usv_planner.problem import build_problem, energy_table  # noqa: E402
from usv_tools.bench import parse_seeds  # noqa: E402

ZERO_TURNS = (0.0, 0.0, 0.0, 0.0)
VARIANTS = (
    ('today (all #10 readings)', {}, {}),
    ('old acceleration table', {}, {'old_accel': True}),
    ('turns free', {'turn_energy': ZERO_TURNS}, {}),
    ('deposits per row', {'deposit': 'row'}, {}),
    ('no islands\' zones', {'island_zones': False}, {}),
    ('eq. 21 D: islands only', {'ls_clearance': 'islands'}, {}),
    ('collision counted once (W_collision 0)', {}, {'penalty_collision': 0.0}),
    ('all first readings', {'turn_energy': ZERO_TURNS, 'deposit': 'row', 'island_zones': False,
                            'ls_clearance': 'islands'}, {'old_accel': True}),
)


def old_accel_table(sc):
    """The first reading: accel_J = E - power_W[j] * t (the speed-up's time)."""
    from usv_sim.energy import _accel_energy  # the same integration, old charge
    from usv_interfaces_py.scenario import vessel_params_path
    from usv_interfaces_py.vessel import load_vessel_params
    params = load_vessel_params(vessel_params_path(sc))
    power, _ = energy_table(sc)
    speeds = (0.0, 2.5, 5.0, 7.5)
    accel = np.zeros((4, 4))
    for i in range(4):
        for j in range(i + 1, 4):
            e, t, _d = _accel_energy(params, speeds[i], speeds[j], None, 0.05, 3600.0)
            accel[i, j] = max(0.0, e - power[j] * t)
    return power, accel


def island_gap(rows, islands) -> float:
    if len(islands) == 0:
        return math.inf
    d = np.hypot(rows[:, 1:2] - islands[None, :, 0], rows[:, 2:3] - islands[None, :, 1])
    return float((d - islands[None, :, 2]).min())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--iterations', type=int, default=3000)
    ap.add_argument('--seeds', default='0-2')
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    print(f'{args.iterations} iterations, seeds {args.seeds}; medians; every path re-scored '
          'under today\'s model')
    for ws in ('workspace1', 'workspace2'):
        base = load_scenario(ROOT / f'config/{ws}.yaml')
        today = build_problem(base)
        old = None
        for algorithm in ('aco', 'acols_out_teta'):
            print(f'\n**{ws}, {algorithm}**\n')
            print('| reading | objective (today\'s) | energy [MJ] | Σ P_i C_i | distance [m] '
                  '| closest island edge [m] | feasible |')
            print('|---|---|---|---|---|---|---|')
            for label, opt, extra in VARIANTS:
                sc = base.with_optimizer(**opt)
                if 'penalty_collision' in extra:
                    sc = replace(sc, weights=replace(sc.weights,
                                                     penalty_collision=extra['penalty_collision']))
                energy = None
                if extra.get('old_accel'):
                    old = old or old_accel_table(base)
                    energy = old
                problem = build_problem(sc, energy=energy)
                of, en, pc, dist, gap, ok = [], [], [], [], [], 0
                for seed in seeds:
                    r = plan(problem, algorithm, iterations=args.iterations, seed=seed)
                    if not r.feasible:
                        continue
                    ok += 1
                    c, _ = evaluate_steps(today, r.steps)
                    of.append(c[C_OF])
                    en.append(c[C_ENERGY] / 1e6)
                    pc.append(c[C_PICI])
                    dist.append(r.distance_m)
                    gap.append(island_gap(r.path, np.asarray(base.static_obstacles)))

                def med(v):
                    return statistics.median(v) if v else float('nan')

                print(f'| {label} | {med(of):.4f} | {med(en):.0f} | {med(pc):.2e} | '
                      f'{med(dist):.0f} | {med(gap):.0f} | {ok}/{len(seeds)} |', flush=True)


if __name__ == '__main__':
    main()
