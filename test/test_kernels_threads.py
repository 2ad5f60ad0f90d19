"""The colony's result does not depend on the number of threads (issue #22 item 4): every
algorithm, 1 thread and 2 threads, bit for bit; and the per-ant streams are what the reference
computes.

The threads are numba's (``numba.set_num_threads``, at most ``NUMBA_NUM_THREADS``, which is
the number of cores unless set): with fewer than 2 cores, the 2-thread runs happen in a
subprocess started with ``NUMBA_NUM_THREADS=2``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from test_kernels_vs_reference import ENERGY, assert_same_result, small_scenario
from usv_interfaces_py.scenario import load_scenario
from usv_planner import _kernels as K
from usv_planner import reference as R
from usv_planner.cost import N_COST
from usv_planner.optimizers import ALGORITHMS, plan, seed_state
from usv_planner.problem import build_problem

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope='module')
def problem():
    # 12 ants (ACOLS: 8 global, 4 local), so that each thread builds several
    return build_problem(small_scenario(population=12), energy=ENERGY)


def _plan_with(threads: int, problem, algorithm: str, iterations: int, seed: int):
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        return plan(problem, algorithm, iterations=iterations, seed=seed)
    finally:
        numba.set_num_threads(before)


needs_two = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                               reason='numba has 1 thread here: see the subprocess test')


@needs_two
@pytest.mark.parametrize('seed', [1, 3])
@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_one_and_two_threads_same_result(problem, algorithm, seed):
    one = _plan_with(1, problem, algorithm, 30, seed)
    two = _plan_with(2, problem, algorithm, 30, seed)
    assert one.feasible
    assert_same_result(one, two)


@needs_two
@pytest.mark.parametrize('algorithm', ['aco', 'acols_oc'])
def test_one_and_two_threads_same_result_workspace1(algorithm):
    """Workspace 1 with its vessels, long enough for the move table (run_colony's condition)."""
    problem = build_problem(load_scenario(ROOT / 'config' / 'workspace1.yaml'))
    one = _plan_with(1, problem, algorithm, 25, 1)
    two = _plan_with(2, problem, algorithm, 25, 1)
    assert_same_result(one, two)


@needs_two
def test_two_threads_equal_reference(problem):
    """The parallel colony against the (sequential) reference, with the move table."""
    a = _plan_with(2, problem, 'acols_oc', 40, 5)
    b = plan(problem, 'acols_oc', iterations=40, seed=5, backend='python')
    assert_same_result(a, b)


_CHILD = """
import sys
sys.path.insert(0, {test!r}); sys.path.insert(0, {root!r})
import numba
from test_kernels_vs_reference import ENERGY, small_scenario
from usv_planner.optimizers import plan
from usv_planner.problem import build_problem
p = build_problem(small_scenario(population=12), energy=ENERGY)
assert numba.config.NUMBA_NUM_THREADS == 2
r = plan(p, 'acols_oc', iterations=30, seed=3)
print(repr(r.objective), r.steps.node.tolist())
"""


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS >= 2, reason='covered in-process')
def test_two_threads_in_a_subprocess_same_result(problem):  # pragma: no cover - 1-core machines
    env = dict(os.environ, NUMBA_NUM_THREADS='2')
    out = subprocess.run([sys.executable, '-c', _CHILD.format(test=str(ROOT / 'test'),
                                                              root=str(ROOT))],
                         env=env, capture_output=True, text=True, check=True).stdout
    one = plan(problem, 'acols_oc', iterations=30, seed=3)
    assert out.strip() == f'{one.objective!r} {one.steps.node.tolist()}'


def test_stream_start_matches_reference():
    state = np.zeros(1, dtype=np.uint64)
    seen = set()
    for seed in (0, 1, 12345):
        key = seed_state(seed)[0]
        for it in (0, 1, 2, 9999):
            for a in (0, 1, 29):
                K.stream_start(key, it, a, state)
                rng = R.stream(int(key), it, a)
                assert int(state[0]) == rng.x
                assert rng.x != 0
                seen.add(rng.x)
                # and the stream itself: the same draws on both sides
                for _ in range(3):
                    assert K.rng_uniform(state) == rng.uniform()
    assert len(seen) == 3 * 4 * 3  # no two (seed, iteration, ant) share a stream here


def test_run_leaves_the_key_alone(problem):
    """``state`` is the run's key: a run does not advance it (both backends)."""
    for backend in ('numba', 'python'):
        plan(problem, 'aco', iterations=2, seed=4, backend=backend)
    key = seed_state(4)
    S = problem.max_steps
    out = [np.zeros(S + 1, dtype=np.int64) for _ in range(3)] + [np.zeros(S + 1)]
    for mod in (K, R):
        state = key.copy()
        mod.run_pso(problem.kernel_args(), 2, state, *out, np.zeros(N_COST), np.zeros(2),
                    np.zeros(4, dtype=np.int64))
        assert state[0] == key[0]
