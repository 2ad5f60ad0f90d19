"""What our readings of the paper change (README "Our readings"); prints numbers only.

    .venv/bin/python bench/bench_readings.py [--iterations 3000] [--seeds 0-2]

ACO on workspace 1 without vessels (so the exact lower bound is the best possible distance),
with the heuristic and the pheromone floor switched between our defaults and the literal
reading: median distance ÷ lower bound, objective, and the share of ants that died.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from usv_tools.bench import parse_seeds
from usv_planner.optimizers import plan
from usv_planner.problem import build_problem
from usv_interfaces_py.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent

VARIANTS = (
    ('ours: progress heuristic, tau_min 0.05', {}),
    ('literal eta = 1/geodesic distance, tau_min 0.05', {'heuristic': 'geodesic'}),
    ('literal eta = 1/straight distance, tau_min 0.05', {'heuristic': 'euclidean'}),
    ('progress heuristic, tau_min 0.001', {'tau_min': 0.001}),
    ('literal eta = 1/geodesic distance, tau_min 0.001', {'heuristic': 'geodesic',
                                                         'tau_min': 0.001}),
)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--iterations', type=int, default=3000)
    ap.add_argument('--seeds', default='0-2')
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    base = load_scenario(ROOT / 'config/workspace1.yaml').without_vessels()
    print(f'ACO, workspace 1 without vessels, {args.iterations} iterations, seeds {args.seeds}; '
          'median [min-max]')
    print('| variant | distance ÷ lower bound | objective | ants that died |')
    print('|---|---|---|---|')
    for label, change in VARIANTS:
        problem = build_problem(base.with_optimizer(**change))
        ratio, of, died = [], [], []
        for seed in seeds:
            r = plan(problem, 'aco', iterations=args.iterations, seed=seed)
            ratio.append(r.distance_m / problem.lower_bound_m if r.feasible else float('inf'))
            of.append(r.objective if r.feasible else float('inf'))
            died.append(r.infeasible_ants / r.ants)
        print(f'| {label} | {statistics.median(ratio):.3f} [{min(ratio):.3f}-{max(ratio):.3f}] '
              f'| {statistics.median(of):.4f} | {statistics.median(died):.1%} |', flush=True)


if __name__ == '__main__':
    main()
