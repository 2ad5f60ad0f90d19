"""Speed benchmarks of the optimizers (issue #2's and #11's targets); prints numbers, asserts
nothing.

    .venv/bin/python bench/bench_speed.py [--iterations 10000] [--repeats 3]
        [--python-iterations 100] [--algorithms aco,acols_oc] [--no-startup]
        [--baseline REV] [--baseline-cache DIR]

1. Each algorithm on workspace 1 at the paper's setting (30 ants, ``--iterations``), this
   tree ("after") and the tree of git revision ``--baseline`` ("before"; default
   ``6e76fb4``, before the speed work of issue #11, built on demand by ``bench/_baseline.py``),
   each plan in its own process (``optimizers.plan``, both trees on this tree's scenario
   file), the two alternated, ``--repeats`` times: median wall and CPU times (the planning
   thread's; less disturbed by other processes on a shared machine), after ÷ before (of the
   medians, and the median of the repeats' ratios: both ran the same seed), each one's ratio
   to its ACO, and whether both gave the same result (best objective and convergence, bit for
   bit; not expected across a change of the cost model).
2. numba kernels (before and after) vs this tree's pure-Python reference at equal iterations
   (``--python-iterations``), alternated: median time per iteration and the ratios.
3. Start-up of a second process that reuses the JIT cache: wall time from interpreter start
   to the first finished plan (import + problem + 1 iteration), median of 3 processes.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

from _baseline import ROOT, baseline_tree, run_in_tree

DEFAULT_BASELINE = '6e76fb4'  # before the speed work of issue #11
#: optimizers.plan names and labels (kept here: the baseline tree may lack newer ones)
LABELS = {'aco': 'ACO', 'acols_out_teta': 'ACOLS Out Teta', 'acols_curve_path': 'ACOLS Curve Path',
          'acols_oc': 'ACOLS O/C', 'pso': 'PSO'}

#: one process of one tree: plans each algorithm once (after a 2-iteration warm-up that
#: compiles or loads the JIT cache) and prints the times and results as JSON
MEASURE = r'''
import json, sys, time
from usv_interfaces_py.scenario import load_scenario
from usv_planner.optimizers import plan
from usv_planner.problem import build_problem

scenario, algs, iterations, seed, backend = sys.argv[1:6]
algs, iterations, seed = algs.split(','), int(iterations), int(seed)
problem = build_problem(load_scenario(scenario))
for alg in algs:
    plan(problem, alg, iterations=2, seed=0, backend=backend)
out = {}
for alg in algs:
    t, c = time.perf_counter(), time.thread_time()
    r = plan(problem, alg, iterations=iterations, seed=seed, backend=backend)
    out[alg] = {'wall': time.perf_counter() - t, 'cpu': time.thread_time() - c,
                'objective': float(r.objective),
                'convergence': [float(v) for v in r.convergence]}
print(json.dumps(out))
'''

STARTUP = f"""
import time
t0 = time.perf_counter()
from usv_interfaces_py.scenario import load_scenario
from usv_planner.problem import build_problem
from usv_planner.optimizers import plan
p = build_problem(load_scenario({str(ROOT / 'config/workspace1.yaml')!r}))
plan(p, 'aco', iterations=1, seed=0)
print(time.perf_counter() - t0)
"""


def measure(tree, scenario: str, algs: list[str], iterations: int, seed: int,
            backend: str = 'numba') -> dict:
    """{algorithm: {wall, cpu [s], objective, convergence}} of one process in ``tree``."""
    out = run_in_tree(tree, MEASURE, scenario, ','.join(algs), str(iterations), str(seed),
                      backend)
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--iterations', type=int, default=10000)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--python-iterations', type=int, default=100)
    ap.add_argument('--algorithms', default=','.join(LABELS))
    ap.add_argument('--no-startup', action='store_true', help='skip part 3')
    ap.add_argument('--baseline', default=DEFAULT_BASELINE,
                    help=f'git revision of the "before" tree (default {DEFAULT_BASELINE})')
    ap.add_argument('--baseline-cache', default=None,
                    help='where revisions are extracted (default: <tmp>/usv_planner_baseline)')
    args = ap.parse_args(argv)
    algs = [a for a in args.algorithms.split(',') if a]
    unknown = [a for a in algs if a not in LABELS]
    if unknown:
        ap.error(f'--algorithms: unknown {", ".join(unknown)}; choose from {", ".join(LABELS)}')
    scenario = str(ROOT / 'config' / 'workspace1.yaml')
    versions = {'before': baseline_tree(args.baseline, cache=args.baseline_cache),
                'after': ROOT}
    print(f'before: {args.baseline} ({versions["before"]}); after: this tree', file=sys.stderr)
    times = {(v, a): [] for v in versions for a in algs}
    cpus = {(v, a): [] for v in versions for a in algs}
    same = {a: True for a in algs}
    for rep in range(args.repeats):
        order = list(versions) if rep % 2 == 0 else list(versions)[::-1]
        out = {}
        for v in order:
            out[v] = measure(versions[v], scenario, algs, args.iterations, rep)
            for alg in algs:
                times[v, alg].append(out[v][alg]['wall'])
                cpus[v, alg].append(out[v][alg]['cpu'])
                print(f'  repeat {rep + 1}/{args.repeats} {LABELS[alg]} {v}: '
                      f'{out[v][alg]["wall"]:.2f} s (CPU {out[v][alg]["cpu"]:.2f} s)',
                      file=sys.stderr, flush=True)
        for alg in algs:
            a, b = out['after'][alg], out['before'][alg]
            same[alg] &= (a['objective'] == b['objective']
                          and a['convergence'] == b['convergence'])
    print(f'\n1. workspace 1, {args.iterations} iterations, median of {args.repeats}, '
          f'before ({args.baseline}) / after alternated (one core):')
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
    py = {'wall': [], 'CPU': []}
    nb = {(v, c): [] for v in versions for c in ('wall', 'CPU')}
    for rep in range(3):
        r = measure(ROOT, scenario, ['aco'], n, rep, backend='python')['aco']
        py['wall'].append(r['wall'] / n)
        py['CPU'].append(r['cpu'] / n)
        for v, tree in versions.items():
            r = measure(tree, scenario, ['aco'], n, rep)['aco']
            nb[v, 'wall'].append(r['wall'] / n)
            nb[v, 'CPU'].append(r['cpu'] / n)
    print(f'\n2. ACO, {n} iterations each, median of 3, alternated:')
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
        out_ = subprocess.run([sys.executable, '-c', STARTUP], capture_output=True, text=True,
                              check=True, cwd=ROOT)
        starts.append(float(out_.stdout.strip().splitlines()[-1]))
    print(f'\n3. second process, JIT cache reused: import + problem + first plan in '
          f'{statistics.median(starts):.2f} s (median of 3: '
          f'{", ".join(f"{s:.2f}" for s in starts)})')


if __name__ == '__main__':
    main()
