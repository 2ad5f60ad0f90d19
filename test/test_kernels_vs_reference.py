"""The numba kernels against the pure-Python reference (``usv_planner.reference``), and the
kernels' path evaluation against the row-based cost functions of ``usv_planner.cost``.

Same seed and inputs must give the same best path, objective, convergence, ant counts,
pheromone and random state, bit for bit (STYLE: a slow, obvious reference in the tests, with
parametrised equivalence tests against the fast kernel).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from usv_planner import _kernels as K
from usv_planner import cost, reference as R
from usv_planner.cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP,
                              C_TIME, C_VIOL, N_COST)
from usv_planner.optimizers import ALGORITHMS, Steps, WarmStart, plan, seed_state, steps_to_rows
from usv_planner.problem import build_problem
from usv_interfaces_py.scenario import scenario_from_dict

#: A fixed energy table (steady power [W] per speed mode, speed-change energy [J]) so that
#: these tests do not depend on the vessel model.
ENERGY = (np.array([50.0, 200.0, 600.0, 1500.0]),
          np.array([[0.0, 100.0, 300.0, 700.0], [0.0, 0.0, 200.0, 600.0],
                    [0.0, 0.0, 0.0, 400.0], [0.0, 0.0, 0.0, 0.0]]))


def small_scenario(**optimizer):
    """300 m x 300 m, 10 m grid, 3 static obstacles, 2 vessels crossing the straight line."""
    opt = {'population': 8, 'n_q': 2, 'n_best': 2, 'pso_waypoints': 3}
    opt.update(optimizer)
    return scenario_from_dict({
        'name': 'small',
        'bounds': {'x_min': 0, 'x_max': 300, 'y_min': 0, 'y_max': 300},
        'grid_resolution': 10.0,
        'start': {'x': 20, 'y': 150, 'heading_deg': 0, 'speed': 5.0},
        'goal': {'x': 280, 'y': 150},
        'static_obstacles': [[100, 160, 25], [180, 110, 20], [220, 200, 25]],
        'vessels': [
            {'id': 1, 'x': 150, 'y': 20, 'heading_deg': 90, 'speed': 3.0, 'length': 20,
             'beam': 5},
            {'id': 2, 'x': 240, 'y': 290, 'heading_deg': -90, 'speed': 3.0, 'length': 20,
             'beam': 5},
        ],
        'ship_domain': {'r_min': 10.0, 'dislimit': 30.0, 'usv_safety_distance': 5.0},
        'optimizer': opt,
    })


@pytest.fixture(scope='module')
def problem():
    return build_problem(small_scenario(), energy=ENERGY)


def assert_same_result(a, b):
    assert a.feasible == b.feasible
    assert a.path.shape == b.path.shape
    np.testing.assert_array_equal(a.path, b.path)
    if a.feasible:
        assert b.objective == pytest.approx(a.objective, rel=1e-12, abs=0.0)
        assert a.objective == b.objective  # bitwise, in fact
        for key, value in a.terms().items():
            assert b.terms()[key] == value, key
        np.testing.assert_array_equal(a.steps.node, b.steps.node)
        np.testing.assert_array_equal(a.steps.dirs, b.steps.dirs)
        np.testing.assert_array_equal(a.steps.modes, b.steps.modes)
    np.testing.assert_array_equal(a.convergence, b.convergence)
    assert (a.ants, a.infeasible_ants) == (b.ants, b.infeasible_ants)
    if a.warm is not None:
        np.testing.assert_array_equal(a.warm.tau, b.warm.tau)
        np.testing.assert_array_equal(a.warm.tau_v, b.warm.tau_v)


# ------------------------------------------------------------------------------ primitives

def test_rng_stream_matches_kernel():
    for seed in (0, 1, 12345, 2**40 + 7):
        ks = seed_state(seed)
        rng = R.Rng(int(seed_state(seed)[0]))
        for _ in range(2000):
            assert K.rng_uniform(ks) == rng.uniform()
        assert int(ks[0]) == rng.x
        for n in (1, 2, 3, 7, 100):
            assert K.rng_int(ks, n) == rng.integer(n)


def test_rng_values_in_unit_interval():
    rng = R.Rng(int(seed_state(3)[0]))
    u = [rng.uniform() for _ in range(10_000)]
    assert min(u) >= 0.0 and max(u) < 1.0
    assert abs(sum(u) / len(u) - 0.5) < 0.02


def test_hypot_is_the_c_library_one():
    """numba's math.hypot is the C library's; CPython's differs in the last bit at times."""
    from numba import njit

    nb_hypot = njit(lambda x, y: math.hypot(x, y))
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-1000.0, 1000.0, (3000, 2)):
        assert R.hypot(x, y) == nb_hypot(x, y)


def test_roulette_matches_kernel():
    rng_np = np.random.default_rng(5)
    ks = seed_state(9)
    rng = R.Rng(int(seed_state(9)[0]))
    for _ in range(500):
        m = int(rng_np.integers(1, 10))
        w = rng_np.uniform(0.0, 1.0, 10) * (rng_np.uniform(size=10) > 0.3)
        assert K.roulette(w, m, ks) == R.roulette(list(w[:m]), rng)
    assert R.roulette([0.0, 0.0], rng) == -1


def test_viable_states_match_kernel(problem):
    P = problem.kernel_args()
    mine = R.viable_states(problem.free_edge, problem.offsets, problem.goal_mask)
    np.testing.assert_array_equal(np.asarray(mine), P[19])


def test_speed_heuristic_matches_kernel(problem):
    P = problem.kernel_args()
    pb = R.Arrays.from_kernel_args(P)
    for beta in (1.0, 1.37, 2.0):
        sp = np.zeros((4, 4, 3))
        K.speed_eta_pow(P, beta, sp)
        np.testing.assert_array_equal(sp, np.array(R.speed_eta_pow(pb, beta)))


def test_step_zone_matches_kernel(problem):
    """The reference samples every vessel; the kernel skips far ones first: same result."""
    P = problem.kernel_args()
    pb = R.Arrays.from_kernel_args(P)
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(3000):
        x0, y0 = rng.uniform(0, 300, 2)
        x1, y1 = np.array([x0, y0]) + rng.uniform(-25, 25, 2)
        t0 = rng.uniform(0, 60)
        dt = rng.uniform(0.5, 10)
        want = cost.step_zone(x0, y0, x1, y1, t0, dt, problem.scenario.optimizer.substeps,
                              problem.vessels, problem.zone_p, P[12][K.F_BLUE2],
                              P[12][K.F_GREEN2])
        got = R.step_zone(pb, x0, y0, x1, y1, t0, dt)
        assert got == want
        hits += got[1] > 0
    assert hits > 50  # the samples met zones


def _random_walk(problem, rng, n_steps):
    """A random path of grid moves and stops (possibly infeasible) from the start."""
    ny = problem.ny
    node = [int(problem.ip[K.I_START])]
    dirs = [int(problem.ip[K.I_START_DIR])]
    modes = [int(problem.ip[K.I_START_MODE])]
    for _ in range(n_steps):
        if rng.uniform() < 0.15:
            node.append(node[-1])
            dirs.append(dirs[-1])
            modes.append(0)
            continue
        d = (dirs[-1] + int(rng.integers(-1, 2)) + (3 if rng.uniform() < 0.05 else 0)) % 16
        ix, iy = divmod(node[-1], ny)
        jx, jy = ix + K._DIRS[d, 0], iy + K._DIRS[d, 1]
        if not (0 <= jx < problem.nx and 0 <= jy < ny):
            break
        node.append(jx * ny + jy)
        dirs.append(d)
        modes.append(int(rng.integers(1, 4)))
    return (np.array(node, dtype=np.int64), np.array(dirs, dtype=np.int64),
            np.array(modes, dtype=np.int64))


def test_evaluate_matches_kernel_on_random_paths(problem):
    P = problem.kernel_args()
    pb = R.Arrays.from_kernel_args(P)
    rng = np.random.default_rng(2)
    for _ in range(200):
        node, dirs, modes = _random_walk(problem, rng, int(rng.integers(0, 60)))
        n = len(node) - 1
        times = np.zeros(n + 1)
        want = np.zeros(N_COST)
        K.evaluate(P, node, dirs, modes, n, times, want)
        path = R.Path.from_arrays(node, dirs, modes, np.zeros(n + 1), n)
        got = R.evaluate(pb, path)
        np.testing.assert_array_equal(np.array(got), want)
        np.testing.assert_array_equal(np.array(path.times), times)


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('variant', [K.ACO, K.OUT_TETA, K.CURVE_PATH, K.OC])
def test_local_search_neighbours_match_kernel(problem, variant, seed):
    """Out Teta and Curve Path neighbours of one source path, built by both sides."""
    base = plan(problem, 'aco', iterations=2, seed=100 + seed)
    assert base.feasible
    P = problem.kernel_args()
    pb = R.Arrays.from_kernel_args(P)
    S = problem.max_steps
    n_nodes = problem.nx * problem.ny
    tau = np.array(base.warm.tau)
    tau_v = np.array(base.warm.tau_v)
    src = base.steps
    sn = np.zeros(S + 1, dtype=np.int64)
    sd, sm, st = sn.copy(), sn.copy(), np.zeros(S + 1)
    n = src.n
    sn[:n + 1], sd[:n + 1], sm[:n + 1] = src.node, src.dirs, src.modes
    st[:n + 1] = base.path[:, 0]
    beta = 1.5
    sp = np.zeros((4, 4, 3))
    K.speed_eta_pow(P, beta, sp)
    ks = seed_state(seed)
    out = [np.zeros(S + 1, dtype=np.int64) for _ in range(3)] + [np.zeros(S + 1)]
    scratch = np.zeros(N_COST)
    args = (P, tau, tau_v, np.zeros(n_nodes * 16), np.full(n_nodes * 16, -1, dtype=np.int64),
            0, beta, sn, sd, sm, st, n, *out, np.zeros(n_nodes, dtype=np.int64), 1, ks)
    if variant in (K.ACO, K.OUT_TETA):
        k = K.local_out_teta(*args, sp, scratch)
        fn = R.local_out_teta
    else:
        k = K.local_curve(*args, np.zeros(S + 1, dtype=np.int64), np.zeros(S + 1, dtype=np.int64),
                          sp, scratch)
        fn = R.local_curve
    rng = R.Rng(int(seed_state(seed)[0]))
    path, k2 = fn(pb, tau.tolist(), tau_v.tolist(), beta,
                  R.Path.from_arrays(sn, sd, sm, st, n), rng, sp.tolist())
    assert k == k2
    assert int(ks[0]) == rng.x
    if k >= 0:
        np.testing.assert_array_equal(out[0][:k + 1], path.node)
        np.testing.assert_array_equal(out[1][:k + 1], path.dirs)
        np.testing.assert_array_equal(out[2][:k + 1], path.modes)


# ------------------------------------------------------------------------ whole optimizers

# (seeds whose 4 iterations find a feasible path for every algorithm: with the per-ant
# streams, PSO's seed 0 does not)
@pytest.mark.parametrize('seed', [4, 1, 2, 7])
@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_plan_numba_equals_python(problem, algorithm, seed):
    a = plan(problem, algorithm, iterations=4, seed=seed, backend='numba')
    b = plan(problem, algorithm, iterations=4, seed=seed, backend='python')
    assert a.feasible  # the small scenario is solvable in a few iterations
    assert_same_result(a, b)


@pytest.mark.parametrize('algorithm', ALGORITHMS)
@pytest.mark.parametrize('changes', [
    {'heuristic': 'euclidean'},
    {'heuristic': 'geodesic'},
    {'alpha': 1.5, 'alpha_ls': 0.5, 'elitist': True},
    {'max_stop_steps': 0, 'substeps': 5},
    {'max_steps': 30, 'n_deposit': 1, 'goal_tolerance': 12.0, 'stop_duration': 3.5},
    {'turn_spacing': 2},
    {'deposit': 'row', 'island_zones': False, 'ls_clearance': 'islands',
     'turn_energy': [0.0, 0.0, 0.0, 0.0]},
    {'alpha_ls': 2.0, 'elitist': True, 'speed_prior': [5.0, 1.0, 1.0, 1.0]},
    {'escape_outward': True},
], ids=['euclidean', 'geodesic', 'alpha-elitist', 'nostop-substeps5', 'short-limit',
        'turn-spacing-2', 'first-readings', 'ls-alpha2-stops', 'escape-outward'])
def test_plan_numba_equals_python_other_parameters(algorithm, changes):
    problem = build_problem(small_scenario(**changes), energy=ENERGY)
    for seed in (3, 4):
        assert_same_result(plan(problem, algorithm, iterations=3, seed=seed),
                           plan(problem, algorithm, iterations=3, seed=seed, backend='python'))


@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_workspace1_numba_equals_python(algorithm):
    """The shipped workspace with the vessel model's energy table, 2 iterations."""
    from pathlib import Path

    from usv_interfaces_py.scenario import load_scenario

    sc = load_scenario(Path(__file__).resolve().parent.parent / 'config' / 'workspace1.yaml')
    problem = build_problem(sc)
    assert_same_result(plan(problem, algorithm, iterations=2, seed=3),
                       plan(problem, algorithm, iterations=2, seed=3, backend='python'))


def test_an_energy_table_of_its_own_types_as_the_vessel_models():
    """numba compiles a kernel once per argument types: a problem built with a table of its
    own (writable arrays) has the same types as one built with the vessel model's (read-only,
    cached), so the kernel compiled for one serves the other; the caller's table is left as
    it was."""
    import numba

    own = tuple(np.array(a) for a in ENERGY)
    mine = build_problem(small_scenario(), energy=own)
    model = build_problem(small_scenario())
    for a, b in ((mine.power_W, model.power_W), (mine.accel_J, model.accel_J)):
        assert numba.typeof(a) == numba.typeof(b)
    assert all(a.flags.writeable for a in own)


@pytest.mark.parametrize('algorithm', ['aco', 'acols_oc'])
def test_warm_start_numba_equals_python(problem, algorithm):
    first = plan(problem, algorithm, iterations=3, seed=11)
    assert first.feasible
    warm = WarmStart(tau=first.warm.tau, tau_v=first.warm.tau_v, steps=first.steps)
    a = plan(problem, algorithm, iterations=2, seed=12, warm=warm)
    b = plan(problem, algorithm, iterations=2, seed=12, warm=warm, backend='python')
    assert_same_result(a, b)
    assert a.objective <= first.objective  # the seed path is kept unless beaten


def test_python_backend_leaves_inputs_alone(problem):
    warm = plan(problem, 'aco', iterations=2, seed=1).warm
    tau0 = warm.tau.copy()
    plan(problem, 'aco', iterations=2, seed=2, warm=warm, backend='python')
    np.testing.assert_array_equal(warm.tau, tau0)


def test_no_feasible_path_both_backends():
    """A vessel parked over the goal: no ant can finish; both sides say so alike."""
    sc = small_scenario()
    from dataclasses import replace

    from usv_interfaces_py.scenario import Vessel
    sc = replace(sc, vessels=(Vessel(id=1, x=280.0, y=150.0, heading=0.0, speed=0.0,
                                     length=40.0, beam=20.0),))
    problem = build_problem(sc, energy=ENERGY)
    for algorithm in ALGORITHMS:
        a = plan(problem, algorithm, iterations=2, seed=0)
        b = plan(problem, algorithm, iterations=2, seed=0, backend='python')
        assert not a.feasible and a.path.shape == (0, 5)
        assert_same_result(a, b)


# ------------------------------------------------------------ kernel evaluate vs cost.py rows

def _terms_from_rows(problem, rows):
    sc = problem.scenario
    pici, red = cost.sum_pici(rows, problem.vessels, sc.ship_domain,
                              substeps=sc.optimizer.substeps,
                              static_obstacles=sc.static_obstacles)
    terms = {
        'energy': cost.energy_J(rows, problem.power_W, problem.accel_J, problem.speeds,
                                problem.turn_J),
        'time': cost.travel_time_s(rows),
        'pici': pici,
        'dteta': cost.delta_teta(rows),
        'stop': cost.stop_time_s(rows),
        'dist': cost.travel_distance_m(rows),
    }
    terms['of'] = cost.objective(terms['energy'], terms['time'], pici, terms['dteta'],
                                 terms['stop'], sc.weights, problem.s1, problem.s2)
    return terms, red


def _kernel_paths(problem):
    for algorithm in ALGORITHMS:
        for seed in (0, 5):
            r = plan(problem, algorithm, iterations=3, seed=seed)
            if r.feasible:
                yield r.steps


def test_evaluate_kernel_equals_cost_rows(problem):
    P = problem.kernel_args()
    checked = 0
    for steps in _kernel_paths(problem):
        times = np.zeros(steps.n + 1)
        c = np.zeros(N_COST)
        K.evaluate(P, steps.node, steps.dirs, steps.modes, steps.n, times, c)
        assert c[C_FEASIBLE] == 1.0 and c[C_VIOL] == 0.0
        rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, times)
        terms, red = _terms_from_rows(problem, rows)
        assert not red
        assert c[C_ENERGY] == pytest.approx(terms['energy'], rel=1e-12)
        assert c[C_TIME] == pytest.approx(terms['time'], rel=1e-12)
        assert c[C_PICI] == pytest.approx(terms['pici'], rel=1e-9, abs=1e-15)
        assert c[C_DTETA] == pytest.approx(terms['dteta'], rel=1e-12, abs=1e-12)
        assert c[C_STOP] == pytest.approx(terms['stop'], rel=1e-12, abs=1e-12)
        assert c[C_DIST] == pytest.approx(terms['dist'], rel=1e-12)
        assert c[C_OF] == pytest.approx(terms['of'], rel=1e-12)
        checked += 1
    assert checked >= 8


def test_evaluate_kernel_equals_cost_rows_with_zones_and_stops(problem):
    """A hand-made path that waits (stops) and passes through blue/green zones."""
    sc = problem.scenario
    P = problem.kernel_args()
    ny = problem.ny
    start = int(problem.ip[K.I_START])
    ix, iy = divmod(start, ny)
    node, dirs, modes = [start], [0], [2]
    for _ in range(4):  # wait 4 stops, then go east at mixed speeds
        node.append(node[-1])
        dirs.append(0)
        modes.append(0)
    while ix < problem.nx - 1 and not problem.goal_mask[node[-1]]:
        ix += 1
        node.append(ix * ny + iy)
        dirs.append(0)
        modes.append(1 + (ix % 3))
    steps = Steps(np.array(node), np.array(dirs), np.array(modes))
    times = np.zeros(steps.n + 1)
    c = np.zeros(N_COST)
    K.evaluate(P, steps.node, steps.dirs, steps.modes, steps.n, times, c)
    rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, times)
    terms, red = _terms_from_rows(problem, rows)
    assert c[C_STOP] == pytest.approx(4 * sc.optimizer.stop_duration) == terms['stop']
    assert c[C_ENERGY] == pytest.approx(terms['energy'], rel=1e-12)
    assert c[C_PICI] == pytest.approx(terms['pici'], rel=1e-9, abs=1e-15)
    assert c[C_OF] == pytest.approx(terms['of'], rel=1e-12)
    # the straight line crosses static obstacles: infeasible, but every term still agrees
    assert c[C_FEASIBLE] == 0.0
    assert bool(red) == bool(cost.sum_pici(rows, problem.vessels, sc.ship_domain,
                                           substeps=sc.optimizer.substeps)[1])


@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_escape_outward_numba_equals_python_from_inside_a_red_zone(algorithm):
    """A start inside a vessel's red zone: with ``escape_outward`` moves that lead out of it
    are allowed, in both backends alike."""
    from usv_interfaces_py.scenario import Vessel
    sc = small_scenario(escape_outward=True)
    sc = replace(sc, vessels=(Vessel(id=1, x=30.0, y=150.0, heading=math.pi / 2, speed=1.0,
                                     length=20.0, beam=5.0),) + sc.vessels)
    problem = build_problem(sc, energy=ENERGY)
    for seed in (0, 1):
        assert_same_result(plan(problem, algorithm, iterations=3, seed=seed),
                           plan(problem, algorithm, iterations=3, seed=seed, backend='python'))


@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_colreg_roles_numba_equals_python(algorithm):
    """Vessels with COLREG roles (extension ellipses packed after the vessels' rows, a held
    vessel's hull-only row): the kernels and the reference plan alike."""
    from dataclasses import replace
    from pathlib import Path

    from usv_interfaces_py.scenario import load_scenario

    sc = load_scenario(Path(__file__).resolve().parent.parent / 'config' / 'workspace1.yaml')
    roles = ('head_on', 'crossing_give_way', 'stand_on_act', 'stand_on_hold')
    sc = replace(sc, vessels=tuple(replace(v, role=r) for v, r in zip(sc.vessels, roles)))
    problem = build_problem(sc)
    assert_same_result(plan(problem, algorithm, iterations=2, seed=5),
                       plan(problem, algorithm, iterations=2, seed=5, backend='python'))
