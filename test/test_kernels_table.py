"""The kernels' table of eta**beta over the moves' distinct values, against the reference.

``run_colony`` tabulates eta**beta of the moves' distinct log-eta values (``progress``
heuristic, :func:`usv_planner._kernels.move_values`) unless a run is too short to pay for it;
the 2-4 iteration runs of ``test_kernels_vs_reference.py`` are. Same seed, same result, bit
for bit. Also the kernels' own stable argsort, ``rank``.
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


def test_move_codes(problem):
    fe, offs, viable, lm = problem.free_edge, problem.offsets, problem.viable, problem.log_move
    n_slots = lm.size
    codes = np.zeros(n_slots, dtype=np.int16)
    values = np.zeros(n_slots)
    n = K.move_codes(fe, offs, viable, lm, codes, values, 8192)
    s = np.arange(n_slots)
    node, d = s // 16, s % 16
    nxt = np.clip(node + offs[d], 0, problem.nx * problem.ny - 1)
    allowed = fe[node, d] & viable[nxt * 16 + d]
    assert allowed.any() and not allowed.all()
    np.testing.assert_array_equal(codes > 0, allowed)
    np.testing.assert_array_equal(values[codes[allowed] - 1].view(np.int64),
                                  lm[allowed].view(np.int64))
    assert set(codes[allowed].tolist()) == set(range(1, n + 1))
    assert n == len(set(lm[allowed].view(np.int64).tolist()))
    assert K.move_codes(fe, offs, viable, lm, codes, values, n - 1) == 0
    assert (codes == -1).all()


def test_move_codes_hash_bits():
    """Distinct bits, distinct values (0.0 and -0.0, NaNs), and collisions in a small table."""
    lm = np.array([-1.5, -np.inf, 0.0, -1.5, np.nan, -0.0, 2.0, np.nan, -np.inf, 2.0,
                   *np.linspace(-9.0, -1.0, 40)])
    n_nodes = -(-lm.size // 16)
    lm = np.concatenate([lm, np.zeros(n_nodes * 16 - lm.size)])
    fe = np.ones((n_nodes, 16), dtype=np.bool_)
    offs = np.zeros(16, dtype=np.int64)  # every move stays put: in range, viable
    viable = np.ones(n_nodes * 16, dtype=np.bool_)
    codes = np.zeros(lm.size, dtype=np.int16)
    values = np.zeros(lm.size)
    n = K.move_codes(fe, offs, viable, lm, codes, values, 64)
    np.testing.assert_array_equal(values[codes - 1].view(np.int64), lm.view(np.int64))
    assert n == len(set(lm.view(np.int64).tolist()))


def test_rank_is_a_stable_argsort():
    rng = np.random.default_rng(5)
    for n in (0, 1, 2, 7, 30):
        pcost = np.zeros((n + 3, K.N_COST))
        pcost[:, K.C_OF] = rng.choice([0.5, 0.25, np.inf, np.nan, -1.0, 0.5], size=n + 3)
        order = np.full(n + 3, -7, dtype=np.int64)
        K.rank(pcost, n, order)
        np.testing.assert_array_equal(order[:n], np.argsort(pcost[:n, K.C_OF], kind='mergesort'))
