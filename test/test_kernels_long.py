"""Kernel paths that only long runs take, against the pure-Python reference.

``run_colony`` tabulates eta**beta of the moves' distinct values when a run is long enough to
pay for it (:func:`usv_planner._kernels.move_values`); the short runs of
``test_kernels_vs_reference.py`` never do. Same seed, same result, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from test_kernels_vs_reference import ENERGY, assert_same_result, small_scenario
from usv_planner import _kernels as K
from usv_planner.optimizers import plan
from usv_planner.problem import build_problem


@pytest.fixture(scope='module')
def problem():
    return build_problem(small_scenario(), energy=ENERGY)


def test_long_runs_take_the_table(problem):
    n_slots = problem.nx * problem.ny * 16
    pop = problem.scenario.optimizer.population
    assert 600 * pop * 4 >= n_slots  # run_colony's condition for the table


@pytest.mark.parametrize('algorithm', ['aco', 'acols_out_teta', 'acols_oc'])
def test_long_run_matches_reference(problem, algorithm):
    a = plan(problem, algorithm, iterations=600, seed=3)
    b = plan(problem, algorithm, iterations=600, seed=3, backend='python')
    assert_same_result(a, b)


def test_move_values():
    lm = np.array([-1.5, -np.inf, 0.0, -1.5, np.nan, -0.0, 2.0, np.nan, -np.inf, 2.0])
    index = np.zeros(lm.size, dtype=np.int64)
    values = np.zeros(lm.size)
    n = K.move_values(lm, index, values, 100)
    finite = ~np.isnan(lm)
    np.testing.assert_array_equal(values[index][finite], lm[finite])
    assert np.isnan(values[index][~finite]).all()
    assert n == len(set(values[:n][~np.isnan(values[:n])])) + 2  # two NaNs, +0/-0 as one
    assert K.move_values(lm, index, values, 3) == 0
    assert (index == -1).all()
