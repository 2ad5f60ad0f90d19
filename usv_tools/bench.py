"""``usv_bench``: the paper's Table 1/Table 2 comparison on our workspaces, over many seeds.

    usv_bench --scenario config/workspace1.yaml \\
        --algorithms aco,acols_out_teta,acols_curve_path,acols_oc,pso \\
        --iterations 10000 --seeds 0-9 --out DIR [--backend numba|python] [--no-vessels] \\
        [--workers 2] [--scheduler local|serial|ADDRESS] [--retries 1]

Prints the table (median and spread over seeds of objective, energy, travel time,
Sigma P_i C_i, DeltaTeta, distance, run time; feasible share; distance / lower bound, where
the lower bound is the exact shortest 16-connected grid path among the static obstacles)
and writes ``DIR/results.json``, ``DIR/table.md``, ``DIR/paths.png`` and
``DIR/convergence.png``. Exit code 0; 1 when a run still failed after its retries (the
others are printed and saved; the failed ones are listed, and in results.json's
``failures``); 2 for bad arguments or a bad scenario.

The runs (one per algorithm and seed) go to a dask LocalCluster of ``--workers`` processes by
default, to a running dask scheduler with ``--scheduler ADDRESS``, or are run one after the
other in this process with ``--scheduler serial`` (``usv_tools.batch``); the results are the
same and in the same order. Each worker loads the JIT kernels once per algorithm, untimed,
before its first run; "Run time" is each run's own wall time, so runs sharing the cores
with others time slower (``--workers 1`` or ``serial`` for timing).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

# only what the arguments need is imported here (the algorithms' names, the batch options):
# --help, --version and a bad argument answer without loading numpy, the JIT kernels or
# matplotlib; each function below imports what it uses
from usv_planner.algorithms import ALGORITHMS, BACKENDS, LABELS

from . import batch
from .cli import Parser, integer, writable_dir

if TYPE_CHECKING:
    import numpy as np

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


#: the planner node's iterations range
ITERATIONS_MAX = 1_000_000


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
    import numpy as np

    v = np.array([x for x in values if x is not None and math.isfinite(x)]) * scale
    if len(v) == 0:
        return '—'
    med = float(np.median(v))
    if len(v) == 1:
        return fmt.format(med)
    return f'{fmt.format(med)} [{fmt.format(float(v.min()))}–{fmt.format(float(v.max()))}]'


def make_table(runs: list[dict], algorithms: list[str], lower_bound: float,
               failed: dict[str, int] | None = None) -> str:
    """Markdown table: one column per algorithm, median [min–max] over seeds; with
    ``failed`` (runs per algorithm that failed after their retries) a 'Failed runs' row."""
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
    if failed:
        cells = [f'{failed.get(a, 0)}/{failed.get(a, 0) + len(by_alg[a])}' for a in algorithms]
        lines.append('| Failed runs (not in the rows above) | ' + ' | '.join(cells) + ' |')
    cells = [_spread([r['distance_m'] / lower_bound for r in by_alg[a] if r['feasible']],
                     '{:.3f}', 1.0) for a in algorithms]
    lines.append('| Distance ÷ lower bound | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


@dataclass(frozen=True)
class PlanJob:
    """One run of the benchmark: what :func:`plan_job` needs, small enough to ship."""

    scenario_file: str   # absolute: a worker's working directory may differ
    fingerprint: str     # of the scenario and vessel-parameter files the client read
    no_vessels: bool
    algorithm: str
    seed: int
    iterations: int
    backend: str

    def label(self) -> str:
        return f'{LABELS[self.algorithm]:<17} seed {self.seed:>3}'


# per process (a worker serves many jobs, and an external cluster's workers many batches):
_PROBLEMS: dict[tuple[str, str, bool], object] = {}   # (file, fingerprint, no_vessels) -> Problem
_WARM: set[tuple] = set()                               # JIT loaded for (..., algorithm, backend)


def scenario_fingerprint(scenario) -> str:
    """sha256 of the scenario's file and of its vessel-parameter file (what build_problem
    reads): a worker that reads other bytes, or a file edited since, is caught."""
    from usv_interfaces_py.scenario import vessel_params_path

    h = hashlib.sha256(Path(scenario.source).read_bytes())
    h.update(vessel_params_path(scenario).read_bytes())
    return h.hexdigest()


def _problem(job: PlanJob):
    from usv_interfaces_py.scenario import ScenarioError, load_scenario
    from usv_planner.problem import build_problem

    key = (job.scenario_file, job.fingerprint, job.no_vessels)
    if key not in _PROBLEMS:
        scenario = load_scenario(job.scenario_file)
        if scenario_fingerprint(scenario) != job.fingerprint:
            raise ScenarioError('scenario', job.scenario_file, 'this process reads other '
                                'bytes (scenario or vessel-parameter file) than usv_bench did: '
                                'edited since, or another copy on this worker')
        _PROBLEMS[key] = build_problem(scenario.without_vessels() if job.no_vessels
                                       else scenario)
    return _PROBLEMS[key]


def plan_job(job: PlanJob) -> tuple[dict, np.ndarray]:
    """One run: its results.json entry and its convergence curve. In a worker process the
    problem is built once and each algorithm's JIT kernels are loaded (compiled) once, by an
    untimed one-iteration plan, as the serial bench always did."""
    from usv_planner.optimizers import plan

    problem = _problem(job)
    warm = (job.scenario_file, job.fingerprint, job.no_vessels, job.algorithm, job.backend)
    if warm not in _WARM:
        plan(problem, job.algorithm, iterations=1, seed=0, backend=job.backend)
        _WARM.add(warm)
    res = plan(problem, job.algorithm, iterations=job.iterations, seed=job.seed,
               backend=job.backend)
    run = {
        'algorithm': job.algorithm, 'seed': job.seed, 'iterations': job.iterations,
        'backend': job.backend,
        'objective': res.objective, 'energy_J': res.energy_J,
        'travel_time_s': res.travel_time_s, 'sum_PiCi': res.sum_PiCi,
        'delta_teta': res.delta_teta, 'distance_m': res.distance_m,
        'stop_time_s': res.stop_time_s, 'runtime_s': res.runtime_s,
        'feasible': res.feasible, 'ants': res.ants,
        'infeasible_ants': res.infeasible_ants,
        'best_objective_at': {str(c): float(res.convergence[c - 1])
                              for c in CHECKPOINTS if c <= job.iterations},
        'path': res.path.tolist(),
    }
    return run, res.convergence


def _status(result: tuple[dict, np.ndarray]) -> str:
    run = result[0]
    status = (f'OF={run["objective"]:.4f} dist={run["distance_m"]:.0f} m' if run['feasible']
              else 'no feasible path found')
    return f'{status}, {run["runtime_s"]:.2f} s'


def run_benchmark(scenario_path: str, algorithms: list[str], iterations: int, seeds: list[int],
                  out: Path, backend: str = 'numba', no_vessels: bool = False,
                  progress=sys.stderr, scheduler: str | None = None, workers: int = 2,
                  retries: int = 1) -> dict:
    """The benchmark's runs on ``scheduler`` (:func:`usv_tools.batch.run_jobs`: None for a
    LocalCluster of ``workers`` processes, 'serial', or a dask scheduler's address); writes
    the outputs and returns results.json's content plus 'table', 'convergence_table' and
    'failed' (the :class:`usv_tools.batch.JobFailure` list)."""
    import numpy as np

    from usv_interfaces_py.scenario import load_scenario
    from usv_planner.problem import build_problem

    from .figures import plot_convergence, plot_paths

    scenario = load_scenario(scenario_path)
    if no_vessels:
        scenario = scenario.without_vessels()
    problem = build_problem(scenario)
    out.mkdir(parents=True, exist_ok=True)
    file = str(Path(scenario_path).resolve())
    fingerprint = scenario_fingerprint(scenario)
    _PROBLEMS.setdefault((file, fingerprint, no_vessels), problem)  # a serial run plans on it
    jobs = [PlanJob(file, fingerprint, no_vessels, alg, seed, iterations, backend)
            for alg in algorithms for seed in seeds]
    batch_result = batch.run_jobs(plan_job, jobs, scheduler=scheduler, workers=workers,
                                  retries=retries, progress=progress, label=PlanJob.label,
                                  describe=_status)
    runs = []
    curves: dict[str, list[np.ndarray]] = {a: [] for a in algorithms}
    for _, (run, curve) in batch_result.succeeded():
        runs.append(run)
        curves[run['algorithm']].append(curve)
    failures = [{'algorithm': f.job.algorithm, 'seed': f.job.seed, 'error': f.error,
                 'attempts': f.attempts} for f in batch_result.failures]
    result = {'scenario': scenario.name, 'scenario_file': str(scenario_path),
              'no_vessels': no_vessels, 'lower_bound_m': problem.lower_bound_m,
              'iterations': iterations, 'seeds': seeds, 'backend': backend,
              'normalisation': {'E_ref_J': problem.e_ref, 'T_ref_s': problem.t_ref},
              'runs': runs, 'failures': failures}
    (out / 'results.json').write_text(json.dumps(_json_safe(result), indent=1))
    table = make_table(runs, algorithms, problem.lower_bound_m,
                       failed={a: sum(f['algorithm'] == a for f in failures)
                               for a in algorithms} if failures else None)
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
    result['failed'] = batch_result.failures
    (out / 'table.md').write_text(table + '\n\n' + result['convergence_table'] + '\n')
    return result


def make_convergence_table(runs: list[dict], algorithms: list[str], iterations: int) -> str:
    """Median best objective so far at checkpoint iterations (feasible runs only)."""
    import numpy as np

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
    ap = Parser(prog='usv_bench', description=__doc__.split('\n\n')[0],
                epilog='Exit code 0: every run done; 1: some run failed (listed); 2: a bad\n'
                'argument (one line naming it; nothing is started).')
    ap.add_argument('--scenario', default='config/workspace1.yaml', metavar='FILE',
                    help='scenario YAML file (default %(default)s)')
    ap.add_argument('--algorithms', default=','.join(ALGORITHMS), metavar='LIST',
                    help=f'comma list of {", ".join(ALGORITHMS)} (default: all)')
    ap.add_argument('--iterations', type=integer(1, ITERATIONS_MAX), default=None, metavar='N',
                    help=f"optimizer iterations per run, an integer in [1, {ITERATIONS_MAX}] "
                    "(default: the scenario's optimizer.iterations)")
    ap.add_argument('--seeds', default='0-4',
                    help="seeds: 'N', 'N-M' or a comma list, each >= 0 (default %(default)s)")
    ap.add_argument('--out', default='out/bench', type=writable_dir, metavar='DIR',
                    help='output directory, created if missing (default %(default)s)')
    ap.add_argument('--backend', default='numba', choices=BACKENDS,
                    help='objective and ant kernels: numba or the pure-Python reference '
                    '(default %(default)s)')
    ap.add_argument('--no-vessels', action='store_true',
                    help='remove the moving vessels (the lower-bound quality check; default: '
                    'keep them)')
    batch.add_arguments(ap)
    try:
        args = ap.parse_args(argv)
        why = batch.check_arguments(args)
        if why:
            ap.fail(why)
        try:
            algorithms = parse_algorithms(args.algorithms)
            seeds = parse_seeds(args.seeds)
        except UsageError as exc:
            ap.fail(str(exc))
    except SystemExit as exc:  # --help, --version (0) or a bad argument (2, one line)
        return int(exc.code or 0)
    from usv_interfaces_py.scenario import ScenarioError, load_scenario, vessel_params_path
    from usv_interfaces_py.vessel import load_vessel_params
    from usv_planner.problem import PlanningError
    from usv_sim.manoeuvring import check_grid_suits_vessel

    try:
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
                               backend=args.backend, no_vessels=args.no_vessels,
                               scheduler=args.scheduler, workers=args.workers,
                               retries=args.retries)
    except (UsageError, ScenarioError, PlanningError, batch.BatchError) as exc:
        print(f'usv_bench: error: {exc}', file=sys.stderr)
        return 2
    print(f'\n{result["scenario"]}: {iterations} iterations, seeds {args.seeds}, '
          f'backend {args.backend}; lower bound {result["lower_bound_m"]:.1f} m '
          '(median [min–max] over seeds)\n')
    print(result['table'])
    print()
    print(result['convergence_table'])
    print(f'\nwrote {args.out}/results.json, table.md, paths.png, convergence.png')
    if result['failed']:
        print(f'\n{len(result["failed"])} run(s) FAILED after {args.retries + 1} attempt(s), '
              'left out of the tables and figures:')
        for f in result['failed']:
            print(f'- {LABELS[f.job.algorithm]} seed {f.job.seed}: {f.error}')
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
