"""The optimizers' public API: ACO, ACOLS Out Teta, ACOLS Curve Path, ACOLS O/C and PSO.

Every optimizer returns the same path representation, rows ``(t [s], x [m], y [m],
heading [rad], speed [m/s])``, scored with the same objective (:mod:`usv_planner.cost`).

>>> from usv_interfaces_py.scenario import load_scenario
>>> from usv_planner.problem import build_problem
>>> problem = build_problem(load_scenario('config/workspace1.yaml'))
>>> result = plan(problem, 'acols_oc', iterations=200, seed=1)   # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import _kernels as K
from .algorithms import ALGORITHMS as ALGORITHMS, BACKENDS as BACKENDS, LABELS as LABELS
from .cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP, C_TIME,
                   N_COST)
from .grid import DIR_ANGLE
from .problem import Problem

#: The algorithms' kernel variants (ALGORITHMS, LABELS, BACKENDS: :mod:`.algorithms`).
_VARIANT = {'aco': K.ACO, 'acols_out_teta': K.OUT_TETA, 'acols_curve_path': K.CURVE_PATH,
            'acols_oc': K.OC}


def seed_state(seed: int) -> np.ndarray:
    """The run's key for ``seed`` (splitmix64 of the seed; never zero), as a ``uint64[1]``.

    Each ant of each iteration (each PSO particle of each step) draws from its own xorshift64*
    stream started from the key, the iteration and the ant
    (:func:`usv_planner._kernels.streams.stream_start`), so a run's result depends on the seed
    only, not on the number of threads that build the ants (numba's: ``NUMBA_NUM_THREADS``
    before the process starts, or ``numba.set_num_threads(n)``)."""
    z = (int(seed) + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    z ^= z >> 31
    return np.array([z or 0x9E3779B97F4A7C15], dtype=np.uint64)


@dataclass
class Steps:
    """A path as grid steps: node index, direction index and speed mode of rows 0..n."""

    node: np.ndarray
    dirs: np.ndarray
    modes: np.ndarray

    @property
    def n(self) -> int:
        return len(self.node) - 1


@dataclass
class WarmStart:
    """What a replan carries over: pheromone, speed pheromone and the previous best path."""

    tau: np.ndarray
    tau_v: np.ndarray
    steps: Steps | None = None


@dataclass
class PlanResult:
    algorithm: str
    seed: int
    iterations: int
    backend: str
    feasible: bool
    path: np.ndarray  # (n + 1, 5): t, x, y, heading, speed
    objective: float
    energy_J: float
    travel_time_s: float
    sum_PiCi: float
    delta_teta: float
    stop_time_s: float
    distance_m: float
    runtime_s: float
    convergence: np.ndarray
    ants: int
    infeasible_ants: int
    steps: Steps | None = None
    warm: WarmStart | None = field(default=None, repr=False)

    def terms(self) -> dict:
        return {'objective': self.objective, 'energy_J': self.energy_J,
                'travel_time_s': self.travel_time_s, 'sum_PiCi': self.sum_PiCi,
                'delta_teta': self.delta_teta, 'distance_m': self.distance_m,
                'stop_time_s': self.stop_time_s}


def steps_to_rows(problem: Problem, node, dirs, modes, times) -> np.ndarray:
    """Grid steps -> path rows (t, x, y, heading, speed)."""
    x, y = problem.node_xy(np.asarray(node))
    return np.column_stack([np.asarray(times, dtype=np.float64), x, y, DIR_ANGLE[dirs],
                            problem.speeds[modes]])


def _backend_module(backend: str):
    if backend == 'numba':
        return K
    if backend == 'python':
        from . import reference
        return reference
    raise ValueError(f'backend = {backend!r}: must be one of {", ".join(BACKENDS)}')


def fresh_pheromone(problem: Problem) -> WarmStart:
    n = problem.nx * problem.ny
    tau0 = problem.scenario.optimizer.tau0
    return WarmStart(tau=np.full(n, tau0), tau_v=np.full((n, 4), tau0))


def plan(problem: Problem, algorithm: str, *, iterations: int | None = None, seed: int = 0,
         backend: str = 'numba', warm: WarmStart | None = None) -> PlanResult:
    """Run one optimizer on ``problem`` and return its best path.

    ``iterations`` defaults to the scenario's; ``seed`` makes the run reproducible;
    ``warm`` carries pheromone and a seed path over from a previous plan (it is copied, not
    modified). With no feasible path found, ``feasible`` is False and ``path`` is empty.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f'algorithm = {algorithm!r}: must be one of {", ".join(ALGORITHMS)}')
    iters = problem.scenario.optimizer.iterations if iterations is None else int(iterations)
    if iters < 1:
        raise ValueError(f'iterations = {iterations!r}: must be >= 1')
    mod = _backend_module(backend)
    P = problem.kernel_args()
    S = problem.max_steps
    best_node = np.zeros(S + 1, dtype=np.int64)
    best_dirs = np.zeros(S + 1, dtype=np.int64)
    best_modes = np.zeros(S + 1, dtype=np.int64)
    best_times = np.zeros(S + 1)
    best_cost = np.zeros(N_COST)
    conv = np.full(iters, np.inf)
    stats = np.zeros(4, dtype=np.int64)
    state = seed_state(seed)
    start = time.perf_counter()
    if algorithm == 'pso':
        out_warm = None
        n = mod.run_pso(P, iters, state, best_node, best_dirs, best_modes, best_times, best_cost,
                        conv, stats)
    else:
        w = warm or fresh_pheromone(problem)
        tau = np.array(w.tau, dtype=np.float64, copy=True)
        tau_v = np.array(w.tau_v, dtype=np.float64, copy=True)
        if w.steps is not None and 0 < w.steps.n <= S:
            init = (np.ascontiguousarray(w.steps.node, dtype=np.int64),
                    np.ascontiguousarray(w.steps.dirs, dtype=np.int64),
                    np.ascontiguousarray(w.steps.modes, dtype=np.int64), w.steps.n)
        else:
            init = (best_node[:1], best_dirs[:1], best_modes[:1], 0)
        n = mod.run_colony(P, _VARIANT[algorithm], iters, state, tau, tau_v, *init, best_node,
                           best_dirs, best_modes, best_times, best_cost, conv, stats)
        out_warm = WarmStart(tau=tau, tau_v=tau_v)
    runtime = time.perf_counter() - start
    feasible = n >= 0 and best_cost[C_FEASIBLE] > 0
    if feasible:
        steps = Steps(best_node[:n + 1].copy(), best_dirs[:n + 1].copy(),
                      best_modes[:n + 1].copy())
        rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, best_times[:n + 1])
        if out_warm is not None:
            out_warm.steps = steps
    else:
        steps = None
        rows = np.zeros((0, 5))
    nan = float('nan')
    val = (lambda i: float(best_cost[i])) if feasible else (lambda i: nan)
    return PlanResult(
        algorithm=algorithm, seed=int(seed), iterations=iters, backend=backend,
        feasible=bool(feasible), path=rows, objective=val(C_OF), energy_J=val(C_ENERGY),
        travel_time_s=val(C_TIME), sum_PiCi=val(C_PICI), delta_teta=val(C_DTETA),
        stop_time_s=val(C_STOP), distance_m=val(C_DIST), runtime_s=runtime, convergence=conv,
        ants=int(stats[0]), infeasible_ants=int(stats[1]), steps=steps, warm=out_warm)


def evaluate_steps(problem: Problem, steps: Steps) -> tuple[np.ndarray, np.ndarray]:
    """Objective vector (see ``usv_planner.cost`` C_* indices) and times of a grid path."""
    cost = np.zeros(N_COST)
    times = np.zeros(steps.n + 1)
    K.evaluate(problem.kernel_args(), np.ascontiguousarray(steps.node, dtype=np.int64),
               np.ascontiguousarray(steps.dirs, dtype=np.int64),
               np.ascontiguousarray(steps.modes, dtype=np.int64), steps.n, times, cost)
    return cost, times
