"""Benchmark: the pure-Python reference against the numba kernels at equal iterations.

Run: /tmp/venv/bin/python bench/bench_backends.py [--algorithm aco] [--iterations 3] [--repeats 3]

ACO on config/workspace1.yaml (30 ants); the numba side is warmed up (JIT compiled) first.
Prints the median per-iteration wall time of each backend over ``--repeats`` runs and their
ratio; asserts nothing. Both backends give the same path for the same seed, which is checked
and printed too.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from usv_planner.optimizers import ALGORITHMS, plan
from usv_planner.problem import build_problem
from usv_interfaces_py.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def per_iteration_s(problem, algorithm: str, backend: str, iterations: int, seed: int):
    t0 = time.perf_counter()
    result = plan(problem, algorithm, iterations=iterations, seed=seed, backend=backend)
    return (time.perf_counter() - t0) / iterations, result


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--algorithm', default='aco', choices=ALGORITHMS)
    ap.add_argument('--scenario', default=str(ROOT / 'config' / 'workspace1.yaml'))
    ap.add_argument('--iterations', type=int, default=3)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args(argv)

    problem = build_problem(load_scenario(args.scenario))
    plan(problem, args.algorithm, iterations=1, seed=0)  # JIT warm-up
    times = {'numba': [], 'python': []}
    same = True
    for r in range(args.repeats):
        results = {}
        for backend in ('numba', 'python'):
            dt, results[backend] = per_iteration_s(problem, args.algorithm, backend,
                                                   args.iterations, seed=r)
            times[backend].append(dt)
        same &= np.array_equal(results['numba'].path, results['python'].path)
    med = {b: statistics.median(v) for b, v in times.items()}
    pop = problem.scenario.optimizer.population
    print(f'{args.algorithm} on {Path(args.scenario).name}: {pop} ants, {args.iterations} '
          f'iterations, median of {args.repeats}')
    for b in ('numba', 'python'):
        runs = ', '.join(f'{t * 1e3:.2f}' for t in times[b])
        print(f'  {b:6s}: {med[b] * 1e3:10.2f} ms/iteration  ({med[b] / pop * 1e6:9.1f} us/ant;'
              f' runs {runs} ms)')
    print(f'  python / numba = {med["python"] / med["numba"]:.0f}x')
    print(f'  same best paths: {same}')
    # context: at 3 iterations the numba time includes the per-call set-up (allocations)
    long_dt, _ = per_iteration_s(problem, args.algorithm, 'numba', 100, seed=0)
    print(f'  (numba at 100 iterations: {long_dt * 1e3:.2f} ms/iteration, '
          f'{long_dt / pop * 1e6:.1f} us/ant; python / that = {med["python"] / long_dt:.0f}x)')


if __name__ == '__main__':
    main()
