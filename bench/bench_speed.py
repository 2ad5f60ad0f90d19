"""Speed benchmarks of the optimizers (issue #2's and #11's targets); prints numbers, asserts nothing.

    .venv/bin/python bench/bench_speed.py [--iterations 10000] [--repeats 3] [--python-iterations 100]
                                          [--algorithms aco,acols_oc] [--no-startup]

1. Each algorithm on workspace 1 at the paper's setting (30 ants, ``--iterations``), today's
   kernels ("after") and the frozen copy of the kernels before the speed work of issue #11
   ("before", ``bench/_kernels_baseline.py``), run side by side in one process, interleaved,
   ``--repeats`` times: median wall and CPU times (this thread's; less disturbed by other
   processes on a shared machine), after ÷ before (of the medians, and the median of the
   repeats' ratios: both ran the same seed), each one's ratio to its ACO, and whether both
   gave the same result (best objective and convergence, bit for bit).
2. numba kernels (before and after) vs the pure-Python reference at equal iterations
   (``--python-iterations``), interleaved: median time per iteration and the ratios.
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

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'bench'))

import _kernels_baseline as BASE  # noqa: E402
from usv_planner import _kernels as NOW  # noqa: E402
from usv_planner.cost import N_COST  # noqa: E402
from usv_planner.optimizers import (ALGORITHMS, LABELS, _VARIANT, fresh_pheromone, plan,  # noqa: E402
                                    seed_state)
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


def run_kernel(mod, problem, algorithm: str, iterations: int, seed: int):
    """One plan through kernel module ``mod`` (what ``optimizers.plan`` does, minus the result
    object): returns (wall time [s], CPU time [s], best objective, convergence)."""
    P = problem.kernel_args()[:mod.N_ARGS]
    S = problem.max_steps
    best = (np.zeros(S + 1, dtype=np.int64), np.zeros(S + 1, dtype=np.int64),
            np.zeros(S + 1, dtype=np.int64), np.zeros(S + 1), np.zeros(N_COST))
    conv = np.full(iterations, np.inf)
    stats = np.zeros(4, dtype=np.int64)
    state = seed_state(seed)
    if algorithm == 'pso':
        t, c = time.perf_counter(), time.thread_time()
        mod.run_pso(P, iterations, state, *best, conv, stats)
    else:
        w = fresh_pheromone(problem)
        init = (best[0][:1], best[1][:1], best[2][:1], 0)
        t, c = time.perf_counter(), time.thread_time()
        mod.run_colony(P, _VARIANT[algorithm], iterations, state, w.tau, w.tau_v, *init, *best,
                       conv, stats)
    return time.perf_counter() - t, time.thread_time() - c, float(best[4][0]), conv


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--iterations', type=int, default=10000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument("--python-iterations", type=int, default=100)
    ap.add_argument('--algorithms', default=','.join(ALGORITHMS))
    ap.add_argument('--no-startup', action='store_true', help='skip part 3')
    args = ap.parse_args()
    algs = [a for a in args.algorithms.split(',') if a]
    problem = build_problem(load_scenario(ROOT / 'config/workspace1.yaml'))
    versions = {'before': BASE, 'after': NOW}
    for alg in algs:
        for mod in versions.values():
            run_kernel(mod, problem, alg, 2, 0)  # compile or load the cache
    times = {(v, a): [] for v in versions for a in algs}
    cpus = {(v, a): [] for v in versions for a in algs}
    same = {a: True for a in algs}
    for rep in range(args.repeats):
        for alg in algs:
            order = list(versions) if rep % 2 == 0 else list(versions)[::-1]
            out = {}
            for v in order:
                dt, dc, of, conv = run_kernel(versions[v], problem, alg, args.iterations, rep)
                times[v, alg].append(dt)
                cpus[v, alg].append(dc)
                out[v] = (of, conv)
                print(f'  repeat {rep + 1}/{args.repeats} {LABELS[alg]} {v}: {dt:.2f} s '
                      f'(CPU {dc:.2f} s)', file=sys.stderr, flush=True)
            same[alg] &= (out['before'][0] == out['after'][0]
                          and np.array_equal(out['before'][1], out['after'][1]))
    print(f'\n1. workspace 1, population {problem.scenario.optimizer.population}, '
          f'{args.iterations} iterations, median of {args.repeats}, before/after interleaved '
          '(one core):')
    print('| algorithm | clock | before [s] | after [s] | after ÷ before | paired | before ÷ ACO '
          '| after ÷ ACO | same result |')
    print('|---|---|---|---|---|---|---|---|---|')
    for alg in algs:
        for clock, data in (('wall', times), ('CPU', cpus)):
            med = {k: statistics.median(v) for k, v in data.items()}
            rel = {v: (f'{med[v, alg] / med[v, "aco"]:.2f}' if 'aco' in algs else '-')
                   for v in versions}
            paired = statistics.median(a / b for a, b in zip(data['after', alg],
                                                             data['before', alg]))
            print(f'| {LABELS[alg]} | {clock} | {med["before", alg]:.2f} | '
                  f'{med["after", alg]:.2f} | {med["after", alg] / med["before", alg]:.2f} | '
                  f'{paired:.2f} | {rel["before"]} | {rel["after"]} | '
                  f'{"yes" if same[alg] else "NO"} |')

    n = args.python_iterations
    plan(problem, 'aco', iterations=n, seed=0, backend='python')  # import the reference
    py, nb = {'wall': [], 'CPU': []}, {(v, c): [] for v in versions for c in ('wall', 'CPU')}
    for rep in range(3):
        t, c = time.perf_counter(), time.thread_time()
        plan(problem, 'aco', iterations=n, seed=rep, backend='python')
        py['wall'].append((time.perf_counter() - t) / n)
        py['CPU'].append((time.thread_time() - c) / n)
        for v, mod in versions.items():
            dt, dc = run_kernel(mod, problem, 'aco', n, rep)[:2]
            nb[v, 'wall'].append(dt / n)
            nb[v, 'CPU'].append(dc / n)
    print(f'\n2. ACO, {n} iterations each, median of 3, interleaved:')
    for clock in ('wall', 'CPU'):
        mpy = statistics.median(py[clock])
        mnb = {v: statistics.median(nb[v, clock]) for v in versions}
        print(f'   {clock}: python {mpy * 1e3:.1f} ms/iteration; numba before '
              f'{mnb["before"] * 1e3:.3f} ms/iteration (ratio {mpy / mnb["before"]:.0f}x), after '
              f'{mnb["after"] * 1e3:.3f} ms/iteration (ratio {mpy / mnb["after"]:.0f}x)')

    if args.no_startup:
        return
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
