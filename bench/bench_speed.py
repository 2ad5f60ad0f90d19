"""Speed benchmarks of the optimizers (issue #2's targets); prints numbers, asserts nothing.

    .venv/bin/python bench/bench_speed.py [--iterations 10000] [--repeats 3] [--python-iterations 100]

1. Each algorithm on workspace 1 at the paper's setting (30 ants, ``--iterations``), run
   side by side in one process, interleaved, ``--repeats`` times: median wall time and the
   ratio to ACO's.
2. numba backend vs the pure-Python reference at equal iterations (``--python-iterations``):
   median time per iteration and the ratio.
3. Start-up of a second process that reuses the JIT cache: wall time from interpreter start
   to the first finished plan (import + problem + 1 iteration), median of 3 processes.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usv_planner.optimizers import ALGORITHMS, LABELS, plan  # noqa: E402
from usv_planner.problem import build_problem  # noqa: E402
from usv_interfaces_py.scenario import load_scenario  # noqa: E402

STARTUP = f"""
import time
t0 = time.perf_counter()
import sys; sys.path.insert(0, {str(ROOT)!r})
from usv_interfaces_py.scenario import load_scenario
from usv_planner.problem import build_problem
from usv_planner.optimizers import plan
p = build_problem(load_scenario({str(ROOT / 'config/workspace1.yaml')!r}))
plan(p, 'aco', iterations=1, seed=0)
print(time.perf_counter() - t0)
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--iterations', type=int, default=10000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument("--python-iterations", type=int, default=100)
    args = ap.parse_args()
    problem = build_problem(load_scenario(ROOT / 'config/workspace1.yaml'))
    for alg in ALGORITHMS:
        plan(problem, alg, iterations=2, seed=0)  # compile or load the cache
    times: dict[str, list[float]] = {a: [] for a in ALGORITHMS}
    for rep in range(args.repeats):
        for alg in ALGORITHMS:
            t = time.perf_counter()
            plan(problem, alg, iterations=args.iterations, seed=rep)
            times[alg].append(time.perf_counter() - t)
            print(f'  repeat {rep + 1}/{args.repeats} {LABELS[alg]}: {times[alg][-1]:.2f} s',
                  file=sys.stderr, flush=True)
    aco = statistics.median(times['aco'])
    print(f'\n1. workspace 1, population {problem.scenario.optimizer.population}, '
          f'{args.iterations} iterations, median of {args.repeats} (wall, one core):')
    print('| algorithm | median wall [s] | ÷ ACO |')
    print('|---|---|---|')
    for alg in ALGORITHMS:
        med = statistics.median(times[alg])
        print(f'| {LABELS[alg]} | {med:.2f} | {med / aco:.2f} |')

    n = args.python_iterations
    plan(problem, 'aco', iterations=n, seed=0, backend='python')  # import the reference
    py, nb = [], []
    for rep in range(3):
        t = time.perf_counter()
        plan(problem, 'aco', iterations=n, seed=rep, backend='python')
        py.append((time.perf_counter() - t) / n)
        t = time.perf_counter()
        plan(problem, 'aco', iterations=n, seed=rep, backend='numba')
        nb.append((time.perf_counter() - t) / n)
    print(f'\n2. ACO, {n} iterations each, median of 3: python {statistics.median(py) * 1e3:.1f} '
          f'ms/iteration, numba {statistics.median(nb) * 1e3:.3f} ms/iteration, '
          f'ratio {statistics.median(py) / statistics.median(nb):.0f}x')

    starts = []
    for _ in range(3):
        out = subprocess.run([sys.executable, '-c', STARTUP], capture_output=True, text=True,
                             check=True)
        starts.append(float(out.stdout.strip().splitlines()[-1]))
    print(f'\n3. second process, JIT cache reused: import + problem + first plan in '
          f'{statistics.median(starts):.2f} s (median of 3: '
          f'{", ".join(f"{s:.2f}" for s in starts)})')


if __name__ == '__main__':
    main()
