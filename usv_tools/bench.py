"""``usv_bench``: the paper's Table 1/Table 2 comparison on our workspaces, over many seeds.

    usv_bench --scenario config/workspace1.yaml \\
        --algorithms aco,acols_out_teta,acols_curve_path,acols_oc,pso \\
        --iterations 10000 --seeds 0-9 --out DIR [--backend numba|python] [--no-vessels]

Prints the table (median and spread over seeds of objective, energy, travel time,
Sigma P_i C_i, DeltaTeta, distance, run time; feasible share; distance / lower bound, where
the lower bound is the exact shortest 16-connected grid path among the static obstacles)
and writes ``DIR/results.json``, ``DIR/table.md``, ``DIR/paths.png`` and
``DIR/convergence.png``. Exit code 0, or 2 for bad arguments or a bad scenario.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from usv_interfaces_py.scenario import ScenarioError, load_scenario, vessel_params_path
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.manoeuvring import check_grid_suits_vessel
from usv_planner.optimizers import ALGORITHMS, BACKENDS, LABELS, plan
from usv_planner.problem import PlanningError, build_problem

from .figures import plot_convergence, plot_paths

METRICS = (
    ('objective', 'Objective OF', '{:.4f}', 1.0),
    ('energy_J', 'Energy [MJ]', '{:.0f}', 1e-6),
    ('travel_time_s', 'Travel time [s]', '{:.1f}', 1.0),
    ('sum_PiCi', 'Σ P_i C_i', '{:.2e}', 1.0),
    ('delta_teta', 'DeltaTeta', '{:.2f}', 1.0),
    ('distance_m', 'Travel distance [m]', '{:.1f}', 1.0),
    ('runtime_s', 'Run time [s]', '{:.2f}', 1.0),
)


#: Iterations at which results.json keeps each run's best objective so far.
CHECKPOINTS = (10, 100, 1000, 10000, 100000)


class UsageError(ValueError):
    pass


def parse_seeds(text: str) -> list[int]:
    """'0-9' -> 0..9; '1,4,7' -> [1, 4, 7]; '3' -> [3]."""
    seeds: list[int] = []
    try:
        for part in text.split(','):
            part = part.strip()
            if '-' in part[1:]:
                lo, hi = part.split('-', 1) if not part.startswith('-') else (part, part)
                a, b = int(lo), int(hi)
                if b < a:
                    raise UsageError(f'--seeds {text!r}: range {part!r} is empty')
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
    except ValueError as exc:
        if isinstance(exc, UsageError):
            raise
        raise UsageError(f'--seeds {text!r}: expected N, N-M or a comma list of them') from None
    if any(s < 0 for s in seeds):
        raise UsageError(f'--seeds {text!r}: seeds must be >= 0')
    return seeds


def parse_algorithms(text: str) -> list[str]:
    algs = [a.strip() for a in text.split(',') if a.strip()]
    for a in algs:
        if a not in ALGORITHMS:
            raise UsageError(f'--algorithms: unknown algorithm {a!r} '
                             f'(choose from {", ".join(ALGORITHMS)})')
    if not algs:
        raise UsageError('--algorithms: give at least one algorithm')
    return algs


def _spread(values: list[float], fmt: str, scale: float) -> str:
    v = np.array([x for x in values if x is not None and math.isfinite(x)]) * scale
    if len(v) == 0:
        return '—'
    med = float(np.median(v))
    if len(v) == 1:
        return fmt.format(med)
    return f'{fmt.format(med)} [{fmt.format(float(v.min()))}–{fmt.format(float(v.max()))}]'


def make_table(runs: list[dict], algorithms: list[str], lower_bound: float) -> str:
    """Markdown table: one column per algorithm, median [min–max] over seeds."""
    head = '| metric | ' + ' | '.join(LABELS[a] for a in algorithms) + ' |'
    sep = '|---|' + '---|' * len(algorithms)
    lines = [head, sep]
    by_alg = {a: [r for r in runs if r['algorithm'] == a] for a in algorithms}
    for key, label, fmt, scale in METRICS:
        cells = []
        for a in algorithms:
            vals = [r[key] for r in by_alg[a] if r['feasible'] or key == 'runtime_s']
            cells.append(_spread(vals, fmt, scale))
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')
    cells = []
    for a in algorithms:
        rs = by_alg[a]
        cells.append(f'{sum(r["feasible"] for r in rs)}/{len(rs)}')
    lines.append('| Feasible runs | ' + ' | '.join(cells) + ' |')
    cells = [_spread([r['distance_m'] / lower_bound for r in by_alg[a] if r['feasible']],
                     '{:.3f}', 1.0) for a in algorithms]
    lines.append('| Distance ÷ lower bound | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _fmt_eta(seconds: float) -> str:
    m, s = divmod(int(seconds + 0.5), 60)
    return f'{m}m{s:02d}s' if m else f'{s}s'


def run_benchmark(scenario_path: str, algorithms: list[str], iterations: int, seeds: list[int],
                  out: Path, backend: str = 'numba', no_vessels: bool = False,
                  progress=sys.stderr) -> dict:
    scenario = load_scenario(scenario_path)
    if no_vessels:
        scenario = scenario.without_vessels()
    problem = build_problem(scenario)
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    curves: dict[str, list[np.ndarray]] = {a: [] for a in algorithms}
    total = len(algorithms) * len(seeds)
    t0 = time.perf_counter()
    done = 0
    for alg in algorithms:
        plan(problem, alg, iterations=1, seed=0, backend=backend)  # JIT load/compile, untimed
        for seed in seeds:
            res = plan(problem, alg, iterations=iterations, seed=seed, backend=backend)
            done += 1
            elapsed = time.perf_counter() - t0
            eta = elapsed / done * (total - done)
            status = (f'OF={res.objective:.4f} dist={res.distance_m:.0f} m' if res.feasible
                      else 'no feasible path found')
            print(f'[{done}/{total}] {LABELS[alg]:<17} seed {seed:>3}: {status}, '
                  f'{res.runtime_s:.2f} s (ETA {_fmt_eta(eta)})', file=progress, flush=True)
            runs.append({
                'algorithm': alg, 'seed': seed, 'iterations': iterations, 'backend': backend,
                'objective': res.objective, 'energy_J': res.energy_J,
                'travel_time_s': res.travel_time_s, 'sum_PiCi': res.sum_PiCi,
                'delta_teta': res.delta_teta, 'distance_m': res.distance_m,
                'stop_time_s': res.stop_time_s, 'runtime_s': res.runtime_s,
                'feasible': res.feasible, 'ants': res.ants,
                'infeasible_ants': res.infeasible_ants,
                'best_objective_at': {str(c): float(res.convergence[c - 1])
                                      for c in CHECKPOINTS if c <= iterations},
                'path': res.path.tolist(),
            })
            curves[alg].append(res.convergence)
    result = {'scenario': scenario.name, 'scenario_file': str(scenario_path),
              'no_vessels': no_vessels, 'lower_bound_m': problem.lower_bound_m,
              'iterations': iterations, 'seeds': seeds, 'backend': backend,
              'normalisation': {'E_ref_J': problem.e_ref, 'T_ref_s': problem.t_ref},
              'runs': runs}
    (out / 'results.json').write_text(json.dumps(_json_safe(result), indent=1))
    table = make_table(runs, algorithms, problem.lower_bound_m)
    (out / 'table.md').write_text(table + '\n')
    best = {}
    for alg in algorithms:
        feas = [r for r in runs if r['algorithm'] == alg and r['feasible']]
        if feas:
            best[alg] = np.array(min(feas, key=lambda r: r['objective'])['path'])
    plot_paths(scenario, best, out / 'paths.png',
               title=f'{scenario.name}{" (no vessels)" if no_vessels else ""}: best path of '
               f'each algorithm over seeds {seeds[0]}..{seeds[-1]}, {iterations} iterations')
    plot_convergence(curves, out / 'convergence.png',
                     title=f'{scenario.name}: best objective so far (median over '
                     f'{len(seeds)} seeds, band = min..max)')
    result['table'] = table
    result['convergence_table'] = make_convergence_table(runs, algorithms, iterations)
    (out / 'table.md').write_text(table + '\n\n' + result['convergence_table'] + '\n')
    return result


def make_convergence_table(runs: list[dict], algorithms: list[str], iterations: int) -> str:
    """Median best objective so far at checkpoint iterations (feasible runs only)."""
    cps = [c for c in CHECKPOINTS if c <= iterations]
    lines = ['| best OF so far, median | ' + ' | '.join(LABELS[a] for a in algorithms) + ' |',
             '|---|' + '---|' * len(algorithms)]
    for c in cps:
        cells = []
        for a in algorithms:
            vals = [r['best_objective_at'][str(c)] for r in runs if r['algorithm'] == a]
            vals = [v for v in vals if v is not None and math.isfinite(v)]
            cells.append(f'{np.median(vals):.4f} ({len(vals)})' if vals else '—')
        lines.append(f'| after {c} iterations | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='usv_bench', description=__doc__.split('\n\n')[0])
    ap.add_argument('--scenario', default='config/workspace1.yaml', help='scenario YAML file')
    ap.add_argument('--algorithms', default=','.join(ALGORITHMS),
                    help=f'comma list of {", ".join(ALGORITHMS)}')
    ap.add_argument('--iterations', type=int, default=None,
                    help="iterations per run (default: the scenario's)")
    ap.add_argument('--seeds', default='0-4', help="seeds: 'N', 'N-M' or a comma list")
    ap.add_argument('--out', default='out/bench', help='output directory')
    ap.add_argument('--backend', default='numba', choices=BACKENDS)
    ap.add_argument('--no-vessels', action='store_true',
                    help='remove the moving vessels (the lower-bound quality check)')
    args = ap.parse_args(argv)
    try:
        algorithms = parse_algorithms(args.algorithms)
        seeds = parse_seeds(args.seeds)
        scenario = load_scenario(args.scenario)
        iterations = args.iterations if args.iterations is not None else \
            scenario.optimizer.iterations
        if iterations < 1:
            raise UsageError(f'--iterations {iterations}: must be >= 1')
        why = check_grid_suits_vessel(scenario.grid_resolution,
                                      load_vessel_params(vessel_params_path(scenario)))
        if why:  # the offline bench does not fly its plans: say so and run (SPEC §6)
            print(f'usv_bench: warning: {why} (plans are scored, not flown)', file=sys.stderr)
        result = run_benchmark(args.scenario, algorithms, iterations, seeds, Path(args.out),
                               backend=args.backend, no_vessels=args.no_vessels)
    except (UsageError, ScenarioError, PlanningError) as exc:
        print(f'usv_bench: error: {exc}', file=sys.stderr)
        return 2
    print(f'\n{result["scenario"]}: {iterations} iterations, seeds {args.seeds}, '
          f'backend {args.backend}; lower bound {result["lower_bound_m"]:.1f} m '
          '(median [min–max] over seeds)\n')
    print(result['table'])
    print()
    print(result['convergence_table'])
    print(f'\nwrote {args.out}/results.json, table.md, paths.png, convergence.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
