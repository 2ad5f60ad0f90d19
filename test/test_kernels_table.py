"""The kernels' table of eta**beta over the moves' distinct values, against the reference.

``run_colony`` tabulates eta**beta of the moves' distinct log-eta values (``progress``
heuristic, :func:`usv_planner._kernels.move_values`) unless a run is too short to pay for it;
the 2-4 iteration runs of ``test_kernels_vs_reference.py`` are. Same seed, same result, bit
for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_kernels_vs_reference import ENERGY, assert_same_result, small_scenario
from usv_planner import _kernels as K
from usv_planner.optimizers import plan
from usv_planner.problem import build_problem

ITERATIONS = 60


@pytest.fixture(scope='module')
def problem():
    return build_problem(small_scenario(), energy=ENERGY)


def test_these_runs_take_the_table(problem):
    n_slots = problem.nx * problem.ny * 16
    pop = problem.scenario.optimizer.population
    assert ITERATIONS * pop * 256 >= n_slots  # run_colony's condition for the table
    assert 4 * pop * 256 < n_slots  # and test_kernels_vs_reference's runs do not take it


@pytest.mark.parametrize('seed', [0, 1])
@pytest.mark.parametrize('algorithm', ['aco', 'acols_out_teta', 'acols_curve_path', 'acols_oc'])
def test_tabulated_run_matches_reference(problem, algorithm, seed):
    a = plan(problem, algorithm, iterations=ITERATIONS, seed=seed)
    b = plan(problem, algorithm, iterations=ITERATIONS, seed=seed, backend='python')
    assert_same_result(a, b)


def test_move_values():
    lm = np.array([-1.5, -np.inf, 0.0, -1.5, np.nan, -0.0, 2.0, np.nan, -np.inf, 2.0])
    index = np.zeros(lm.size, dtype=np.int64)
    values = np.zeros(lm.size)
    n = K.move_values(lm, index, values, 100)
    np.testing.assert_array_equal(values[index].view(np.int64), lm.view(np.int64))
    assert n == len(set(lm.view(np.int64).tolist())) == 6
    assert set(index.tolist()) == set(range(n))
    assert K.move_values(lm, index, values, 5) == 0
    assert (index == -1).all()
