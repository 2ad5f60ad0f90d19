"""The colony on 1 and on 2 threads, and numba ÷ the pure-Python reference (issue #22 item 4);
prints numbers, asserts nothing.

    .venv/bin/python bench/bench_threads.py [--iterations 10000] [--repeats 3]
                                            [--algorithms aco,acols_oc,pso] [--threads 1,2]
                                            [--python-iterations 20]

1. Each algorithm on workspace 1 with its vessels (30 ants, ``--iterations``, the
   ``usv_bench`` setting), with each thread count of ``--threads`` (``numba.set_num_threads``)
   side by side in one process, interleaved, ``--repeats`` times (seeds 0, 1, ...): median
   wall time per thread count, the 1-thread time ÷ each, and whether every thread count gave
   the same result (path, objective and convergence, bit for bit). PSO's particles move one
   after the other (asynchronous global best), so its time does not change with threads.
2. ACO, numba (1 thread and the most threads) vs the pure-Python reference: median time per
   iteration of ``--python-iterations`` reference iterations (3 repeats) against the numba
   runs of part 1, and their ratio (the reference's time scaled to the same iterations).

Prints the machine (CPU model, cores, numba's threading layer) and the load average before
and after: the ratios are measured in one run; absolute times vary between machines.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_interfaces_py.scenario import load_scenario  # noqa: E402
from usv_planner.optimizers import ALGORITHMS, LABELS, plan  # noqa: E402
from usv_planner.problem import build_problem  # noqa: E402


def machine() -> str:
    model = '?'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return f'{model}, {os.cpu_count()} cores'


def load() -> str:
    return ' '.join(f'{v:.2f}' for v in os.getloadavg())


def same(a, b) -> bool:
    return (a.feasible == b.feasible and np.array_equal(a.path, b.path)
            and (not a.feasible or a.objective == b.objective)
            and np.array_equal(a.convergence, b.convergence))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--iterations', type=int, default=10000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--algorithms', default='aco,acols_oc,pso')
    ap.add_argument('--threads', default='1,2')
    ap.add_argument('--python-iterations', type=int, default=20)
    args = ap.parse_args()
    algorithms = args.algorithms.split(',')
    for alg in algorithms:
        if alg not in ALGORITHMS:
            ap.error(f'--algorithms: {alg!r} is not one of {", ".join(ALGORITHMS)}')
    threads = [int(t) for t in args.threads.split(',')]
    top = numba.config.NUMBA_NUM_THREADS
    if max(threads) > top:
        ap.error(f'--threads {max(threads)}: numba has {top} threads here (NUMBA_NUM_THREADS)')
    problem = build_problem(load_scenario(ROOT / 'config' / 'workspace1.yaml'))
    for alg in algorithms:  # compile or load the cache, off the clock
        plan(problem, alg, iterations=2, seed=0)
    print(f'machine: {machine()}; numba {numba.__version__}, threading layer '
          f'{numba.threading_layer()}, NUMBA_NUM_THREADS {top}')
    print(f'load average before: {load()}')

    print(f'\n1. workspace 1, {args.iterations} iterations, median of {args.repeats}, thread '
          f'counts interleaved:')
    walls = {}
    for alg in algorithms:
        times = {t: [] for t in threads}
        agree = True
        for rep in range(args.repeats):
            results = []
            for t in threads:
                numba.set_num_threads(t)
                t0 = time.perf_counter()
                results.append(plan(problem, alg, iterations=args.iterations, seed=rep))
                times[t].append(time.perf_counter() - t0)
            agree &= all(same(results[0], r) for r in results[1:])
        numba.set_num_threads(top)
        med = {t: statistics.median(v) for t, v in times.items()}
        walls[alg] = med
        cols = '; '.join(f'{t} thread{"s" if t > 1 else ""} {med[t]:.2f} s' for t in threads)
        ratios = ', '.join(f'1 ÷ {t}: {med[threads[0]] / med[t]:.2f}x' for t in threads[1:])
        print(f'   {LABELS[alg]:<17} {cols}; {ratios}; same result: {"yes" if agree else "NO"}')

    if 'aco' in walls:
        n = args.python_iterations
        py = []
        for rep in range(3):
            t0 = time.perf_counter()
            plan(problem, 'aco', iterations=n, seed=rep, backend='python')
            py.append((time.perf_counter() - t0) / n)
        mpy = statistics.median(py)
        print(f'\n2. ACO, the reference on {n} iterations (median of 3) vs part 1\'s numba runs:')
        print(f'   python {mpy * 1e3:.1f} ms/iteration', end='')
        for t in (threads[0], threads[-1]):
            per = walls['aco'][t] / args.iterations
            print(f'; numba {t} thread{"s" if t > 1 else ""} {per * 1e3:.3f} ms/iteration '
                  f'(numba ÷ reference {mpy / per:.0f}x)', end='')
        print()
    print(f'\nload average after: {load()}')


if __name__ == '__main__':
    main()
