"""Properties of every optimizer's output on random small scenarios (hypothesis).

Whatever the scenario, seed and algorithm, a returned path obeys the constraints of SPEC §5:
the yaw limit (same or neighbouring direction of the 16), the four speed modes, one of the 16
grid moves per moving step (a stop keeps position and heading), clear of the static obstacles
(radius + safety distance, eq. 11) and of every red zone (eq. 10), increasing times, and an
end within the goal tolerance. Or ``feasible=False`` with an empty path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from usv_planner import cost
from usv_planner._kernels import I_START
from usv_planner.grid import DIR_LEN, DIRS, EDGE_SAMPLES, are_neighbours, nearest_direction
from usv_planner.optimizers import ALGORITHMS, plan
from usv_planner.problem import PlanningError, build_problem
from usv_interfaces_py.scenario import SPEED_MODES, ScenarioError, scenario_from_dict

ENERGY = (np.array([50.0, 200.0, 600.0, 1500.0]),
          np.array([[0.0, 100.0, 300.0, 700.0], [0.0, 0.0, 200.0, 600.0],
                    [0.0, 0.0, 0.0, 400.0], [0.0, 0.0, 0.0, 0.0]]))
SIZE = 200.0
RES = 10.0
SAFETY = 5.0

obstacle = st.tuples(st.floats(40.0, 160.0), st.floats(10.0, 190.0), st.floats(5.0, 25.0))
vessel = st.fixed_dictionaries({
    'x': st.floats(0.0, SIZE), 'y': st.floats(0.0, SIZE), 'heading_deg': st.floats(-180, 180),
    'speed': st.floats(0.0, 4.0), 'length': st.floats(8.0, 30.0), 'beam': st.floats(3.0, 8.0)})


@st.composite
def scenarios(draw):
    start_y = draw(st.floats(20.0, 180.0))
    goal_y = draw(st.floats(20.0, 180.0))
    obstacles = draw(st.lists(obstacle, max_size=4))
    obstacles = [o for o in obstacles
                 if math.hypot(o[0] - 10.0, o[1] - start_y) > o[2] + SAFETY + RES
                 and math.hypot(o[0] - 190.0, o[1] - goal_y) > o[2] + SAFETY + 3 * RES]
    vessels = [dict(v, id=i + 1) for i, v in enumerate(draw(st.lists(vessel, max_size=3)))]
    data = {
        'bounds': {'x_min': 0.0, 'x_max': SIZE, 'y_min': 0.0, 'y_max': SIZE},
        'grid_resolution': RES,
        'start': {'x': 10.0, 'y': start_y, 'heading_deg': draw(st.floats(-60.0, 60.0)),
                  'speed': draw(st.sampled_from(SPEED_MODES))},
        'goal': {'x': 190.0, 'y': goal_y},
        'static_obstacles': [list(o) for o in obstacles],
        'vessels': vessels,
        'ship_domain': {'r_min': 8.0, 'dislimit': 30.0, 'usv_safety_distance': SAFETY},
        'optimizer': {'population': 6, 'n_q': 1, 'n_best': 2, 'pso_waypoints': 3,
                      'max_stop_steps': draw(st.integers(0, 5)),
                      'turn_spacing': draw(st.sampled_from([1, 1, 2, 3]))},
    }
    return data


def problem_of(data):
    """The problem of a drawn scenario; rejects the draw when the goal is unreachable."""
    try:
        return build_problem(scenario_from_dict(data), energy=ENERGY)
    except (ScenarioError, PlanningError):
        assume(False)


def check_path(problem, result):
    sc = problem.scenario
    rows = result.path
    if not result.feasible:
        assert rows.shape == (0, 5)
        assert math.isnan(result.objective)
        return
    assert rows.ndim == 2 and rows.shape[1] == 5 and len(rows) >= 2
    t, x, y, hdg, v = rows.T
    # start row: the start's grid point at t = 0
    x0, y0 = problem.node_xy(problem.ip[I_START])
    assert (t[0], x[0], y[0]) == (0.0, x0, y0)
    assert np.all(np.diff(t) > 0.0), 'times increase'
    assert set(np.unique(v)) <= set(SPEED_MODES), 'speeds are the four modes'
    dirs = [nearest_direction(h) for h in hdg]
    turns = [k for k in range(1, len(rows)) if dirs[k] != dirs[k - 1]]
    assert all(b - a >= sc.optimizer.turn_spacing for a, b in zip(turns, turns[1:])), \
        'turns closer than turn_spacing rows'
    for k in range(1, len(rows)):
        assert are_neighbours(dirs[k - 1], dirs[k]), f'turn limit at row {k}'
        dx = round((x[k] - x[k - 1]) / RES)
        dy = round((y[k] - y[k - 1]) / RES)
        if v[k] == 0.0:
            assert (dx, dy) == (0, 0) and dirs[k] == dirs[k - 1], f'stop moves at row {k}'
            assert t[k] - t[k - 1] == pytest.approx(sc.optimizer.stop_duration)
        else:
            assert (dx, dy) == tuple(DIRS[dirs[k]]), f'row {k} is not the grid move of its heading'
            assert t[k] - t[k - 1] == pytest.approx(DIR_LEN[dirs[k]] * RES / v[k])
        # clear of static obstacles along the step (eq. 11)
        for f in np.concatenate([[0.0], EDGE_SAMPLES]):
            px = x[k - 1] + f * (x[k] - x[k - 1])
            py = y[k - 1] + f * (y[k] - y[k - 1])
            for ox, oy, r in sc.static_obstacles:
                assert math.hypot(px - ox, py - oy) > r + SAFETY, f'row {k} hits an obstacle'
    assert np.all((x >= 0) & (x <= SIZE) & (y >= 0) & (y <= SIZE))
    _, red = cost.sum_pici(rows, problem.vessels, sc.ship_domain,
                           substeps=sc.optimizer.substeps)
    assert not red, 'a red zone is entered'
    tol = sc.optimizer.goal_tolerance or math.sqrt(5.0) * RES
    assert math.hypot(x[-1] - sc.goal[0], y[-1] - sc.goal[1]) <= tol + 1e-9
    # the reported objective is the path's (row-based cost functions)
    e = cost.energy_J(rows, problem.power_W, problem.accel_J, problem.speeds, problem.turn_J)
    pici, _ = cost.sum_pici(rows, problem.vessels, sc.ship_domain, substeps=sc.optimizer.substeps,
                            static_obstacles=sc.static_obstacles)
    of = cost.objective(e, cost.travel_time_s(rows), pici, cost.delta_teta(rows),
                        cost.stop_time_s(rows), sc.weights, problem.s1, problem.s2)
    assert result.objective == pytest.approx(of, rel=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=scenarios(), algorithm=st.sampled_from(ALGORITHMS),
       seed=st.integers(0, 2**32 - 1), iterations=st.integers(1, 4))
def test_optimizer_paths_obey_the_constraints(data, algorithm, seed, iterations):
    problem = problem_of(data)
    result = plan(problem, algorithm, iterations=iterations, seed=seed)
    event('feasible' if result.feasible else 'no feasible path')
    check_path(problem, result)
    assert result.ants == problem.scenario.optimizer.population * iterations


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=scenarios(), algorithm=st.sampled_from(ALGORITHMS), seed=st.integers(0, 2**32 - 1))
def test_python_reference_equals_kernels_on_random_scenarios(data, algorithm, seed):
    problem = problem_of(data)
    a = plan(problem, algorithm, iterations=2, seed=seed)
    b = plan(problem, algorithm, iterations=2, seed=seed, backend='python')
    assert a.feasible == b.feasible
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.convergence, b.convergence)
    assert (a.ants, a.infeasible_ants) == (b.ants, b.infeasible_ants)


@settings(max_examples=20, deadline=None)
@given(data=scenarios(), seed=st.integers(0, 1000))
def test_same_seed_same_result(data, seed):
    problem = problem_of(data)
    a = plan(problem, 'acols_oc', iterations=2, seed=seed)
    b = plan(problem, 'acols_oc', iterations=2, seed=seed)
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.convergence, b.convergence)
