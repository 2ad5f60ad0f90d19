"""Replanner (ROS-free): feasible plans, warm start, input validation, seeds, path rules."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_planner.grid import are_neighbours, nearest_direction
from usv_planner.replanner import (Replanner, ReplannerError, path_heading_ok,
                                   rows_to_steps)
from usv_interfaces_py.domain import domain_axes
from usv_interfaces_py.scenario import SPEED_MODES, load_scenario

ROOT = Path(__file__).resolve().parent.parent
HEADON = ROOT / 'test' / 'data' / 'headon.yaml'


def tracks_of(scenario, t: float = 0.0) -> np.ndarray:
    rows = []
    for v in scenario.vessels:
        vx, vy = v.speed * math.cos(v.heading), v.speed * math.sin(v.heading)
        rows.append([v.x + vx * t, v.y + vy * t, vx, vy, v.length, v.beam, v.id])
    return np.array(rows, dtype=np.float64).reshape(-1, 7)


@pytest.fixture(scope='module')
def scenario():
    return load_scenario(HEADON)


@pytest.fixture
def replanner(scenario):
    rp = Replanner(scenario, algorithm='acols_oc', iterations_per_replan=20, seed=3)
    rp.warmup()
    return rp


# headon.yaml: 3 km x 3 km on 100 m cells, start (200, 1500), goal (2800, 1500), islands
# (1100, 2000, 250) and (2000, 950, 250), safety distance 50 m, goal tolerance 75 m
START = [200.0, 1500.0, 0.0, 5.0, 0.0, 0.0]


def goal_tol(scenario) -> float:
    """How far from the goal a plan may end [m] (0 in the file = one knight step)."""
    tol = scenario.optimizer.goal_tolerance
    return tol if tol > 0 else math.sqrt(5) * scenario.grid_resolution


def test_feasible_plan_in_absolute_time(replanner, scenario):
    r = replanner.plan(10.0, START, tracks_of(scenario, 10.0), None, scenario.goal)
    assert r.ok, r.error
    assert r.path[0, 0] == pytest.approx(10.0)
    assert np.all(np.diff(r.path[:, 0]) > 0)
    assert r.path[0, 1:3].tolist() == [200.0, 1500.0]
    assert math.hypot(r.path[-1, 1] - 2800.0, r.path[-1, 2] - 1500.0) <= goal_tol(scenario) + 1e-9
    assert math.isfinite(r.objective) and r.terms['energy_J'] > 0
    assert r.seed == 3 and r.index == 0


def test_turn_limit_and_speed_modes(replanner, scenario):
    r = replanner.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    assert r.ok
    dirs = [nearest_direction(h) for h in r.path[:, 3]]
    assert all(are_neighbours(a, b) for a, b in zip(dirs, dirs[1:]))
    assert set(np.round(r.path[:, 4], 9)) <= set(SPEED_MODES)
    # speed from consecutive poses is the step's speed mode (stops: zero length)
    seg = np.hypot(np.diff(r.path[:, 1]), np.diff(r.path[:, 2])) / np.diff(r.path[:, 0])
    assert np.allclose(seg, r.path[1:, 4])


def test_warm_start_needs_fewer_iterations(scenario):
    """What warm start is for: a replan a few steps on reaches, in one iteration, an
    objective that a cold start of the same problem does not reach in one iteration."""
    rp = Replanner(scenario, iterations_per_replan=40, seed=11)
    first = rp.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    assert first.ok
    row = first.path[3]
    state = [row[1], row[2], row[3], row[4], 0.0, 0.0]
    rp.iterations = 1
    warm = rp.plan(row[0], state, tracks_of(scenario, row[0]), None, scenario.goal,
                   memory=first.memory)
    cold = [Replanner(scenario, iterations_per_replan=1, seed=s).plan(
        row[0], state, tracks_of(scenario, row[0]), None, scenario.goal) for s in range(5)]
    assert warm.ok and warm.warm_path and warm.warm_path_feasible
    best_cold = min(c.objective for c in cold if c.ok) if any(c.ok for c in cold) else math.inf
    assert warm.objective < best_cold


def test_warm_path_suffix_from_current_node(replanner, scenario):
    first = replanner.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    row = first.path[3]
    state = [row[1], row[2], row[3], row[4], 0.0, 0.0]
    second = replanner.plan(row[0], state, tracks_of(scenario, row[0]), None, scenario.goal,
                            index=1, memory=first.memory)
    assert second.ok and second.warm_path
    assert second.path[0, 1:3].tolist() == row[1:3].tolist()
    # without the first replan's memory it is a cold start
    cold = replanner.plan(row[0], state, tracks_of(scenario, row[0]), None, scenario.goal,
                          index=1)
    assert not cold.warm_path


def test_plan_is_pure(replanner, scenario):
    """The replanner keeps nothing between calls: the same inputs and memory give the same
    plan, whatever was planned in between."""
    first = replanner.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    row = first.path[3]
    state = [row[1], row[2], row[3], row[4], 0.0, 0.0]
    args = (row[0], state, tracks_of(scenario, row[0]), None, scenario.goal)
    a = replanner.plan(*args, index=1, memory=first.memory)
    replanner.plan(0.0, START, tracks_of(scenario), None, (2800.0, 2500.0), index=7)
    b = replanner.plan(*args, index=1, memory=first.memory)
    assert np.array_equal(a.path, b.path) and a.objective == b.objective
    assert a.warm_path and a.memory.steps is not None
    # the memory handed on is the new run's (its pheromone), not the one it was given
    assert not np.array_equal(a.memory.tau, first.memory.tau)


def test_deterministic_with_seed(scenario):
    def run():
        rp = Replanner(scenario, iterations_per_replan=15, seed=5)
        out = [rp.plan(0.0, START, tracks_of(scenario), None, scenario.goal)]
        row = out[0].path[2]
        out.append(rp.plan(row[0], [row[1], row[2], row[3], row[4], 0, 0],
                           tracks_of(scenario, row[0]), None, scenario.goal, index=1,
                           memory=out[0].memory))
        return out

    a, b = run(), run()
    for ra, rb in zip(a, b):
        assert np.array_equal(ra.path, rb.path) and ra.objective == rb.objective
    # and the seed matters: other seeds give other runs (few iterations, so not all converge)
    others = [Replanner(scenario, iterations_per_replan=2, seed=s).plan(
        0.0, START, tracks_of(scenario), None, scenario.goal) for s in range(6, 11)]
    assert [o.seed for o in others] == list(range(6, 11))
    few = Replanner(scenario, iterations_per_replan=2, seed=5).plan(
        0.0, START, tracks_of(scenario), None, scenario.goal)
    assert any(o.objective != few.objective or not np.array_equal(o.path, few.path)
               for o in others)


@pytest.mark.parametrize('state, needle', [
    ([math.nan, 1500.0, 0.0, 5.0, 0.0, 0.0], 'odometry is not finite'),
    ([200.0, 1500.0, math.inf, 5.0, 0.0, 0.0], 'odometry is not finite'),
    # 50 cells out: beyond the OUTSIDE_CELLS (20) a lead-in is planned from
    ([-5000.0, 1500.0, 0.0, 5.0, 0.0, 0.0], 'outside the planning bounds'),
    ([1100.0, 2000.0, 0.0, 5.0, 0.0, 0.0], 'inside static obstacle'),
])
def test_bad_odometry_rejected(replanner, scenario, state, needle):
    r = replanner.plan(0.0, state, tracks_of(scenario), None, scenario.goal)
    assert not r.ok and len(r.path) == 0
    assert needle in r.error


@pytest.mark.parametrize('goal, needle', [
    ((1100.0, 2000.0), 'inside static obstacle 0'),
    ((4000.0, 1500.0), 'outside the planning bounds'),
    ((math.nan, 1.0), 'not finite'),
    (None, 'no goal'),
])
def test_bad_goal_rejected(replanner, scenario, goal, needle):
    r = replanner.plan(0.0, START, tracks_of(scenario), None, goal)
    assert not r.ok and len(r.path) == 0 and needle in r.error


def test_escape_from_a_safety_margin(scenario):
    """A USV that drifted into an island's safety margin (280 m from the centre of a 250 m
    island, margin 300 m; its grid point (1400, 2000) 300 m) gets an escape plan, marked and
    warned about, with only that island shrunk; with escape off it gets none."""
    state = [1380.0, 2000.0, 0.0, 5.0, 0.0, 0.0]
    off = Replanner(scenario, iterations_per_replan=20, seed=3, escape_scale=0.0)
    r = off.plan(0.0, state, tracks_of(scenario), None, scenario.goal)
    assert not r.ok and 'inside static obstacle 0' in r.error and not r.escape
    on = Replanner(scenario, iterations_per_replan=20, seed=3)
    r = on.plan(0.0, state, tracks_of(scenario), None, scenario.goal)
    assert r.ok and r.escape
    assert 'escape plan (USV position (1380.0, 2000.0) is inside static obstacle 0' in \
        r.warnings[-1]
    radii = r.scenario.static_obstacles[:, 2]
    assert radii[0] < 250.0 and radii[1] == 250.0
    assert np.array_equal(r.inputs_scenario.static_obstacles, scenario.static_obstacles)
    # the domains are the planning ones (the schedule-slip margin), not shrunk by the escape
    assert r.scenario.ship_domain == replace(scenario.ship_domain,
                                             time_margin_s=on.time_margin_s)
    assert np.all(np.hypot(r.path[:, 1] - 1100.0, r.path[:, 2] - 2000.0) > 250.0)
    assert math.hypot(r.path[-1, 1] - 2800.0, r.path[-1, 2] - 1500.0) <= goal_tol(scenario) + 1e-9
    again = Replanner(scenario, iterations_per_replan=20, seed=3).plan(
        0.0, state, tracks_of(scenario), None, scenario.goal)
    assert np.array_equal(again.path, r.path)  # same seed, same escape plan
    problem = on.problem_for(state, tracks_of(scenario), None, scenario.goal)
    assert on.score(problem, r.path) == pytest.approx(r.objective, rel=1e-12)
    normal = on.plan(1.0, START, tracks_of(scenario, 1.0), None, scenario.goal)
    assert normal.ok and not normal.escape
    assert np.array_equal(normal.scenario.static_obstacles, scenario.static_obstacles)


def test_escape_from_a_vessel_domain(scenario):
    """A vessel 150 m abeam (its domain reaches 212.5 m to the side, 100 m at a quarter of
    its size): no feasible plan from inside its red zone, but an escape plan with the domains
    at a quarter of their size."""
    tracks = np.array([[200.0, 1350.0, 3.0, 0.0, 150.0, 25.0, 7]])
    d = scenario.ship_domain
    side = domain_axes(3.0, 150.0, 25.0, d)[2]
    quarter = domain_axes(3.0, 150.0, 25.0, replace(d, t_sample=0.25 * d.t_sample,
                                                    r_min=0.25 * d.r_min,
                                                    dislimit=0.25 * d.dislimit))[2]
    assert quarter < 150.0 < side  # the premise: inside the domain, outside a quarter of it
    off = Replanner(scenario, iterations_per_replan=20, seed=3, escape_scale=0.0)
    r = off.plan(0.0, START, tracks, None, scenario.goal)
    assert not r.ok and 'red zone) of vessel 7' in r.error
    rp = Replanner(scenario, iterations_per_replan=20, seed=3)
    r = rp.plan(0.0, START, tracks, None, scenario.goal)
    assert r.ok and r.escape and 'red zone) of vessel 7: domains sized at 0.25' in r.warnings[-1]
    assert r.scenario.ship_domain.t_sample == pytest.approx(0.25 * scenario.ship_domain.t_sample)
    assert r.scenario.ship_domain.usv_safety_distance == scenario.ship_domain.usv_safety_distance
    problem = rp.problem_for(START, tracks, None, scenario.goal)
    assert rp.score(problem, r.path) == pytest.approx(r.objective, rel=1e-12)


def test_no_escape_when_the_way_is_blocked(scenario):
    """A wall of islands with 50 m gaps (less than twice the 50 m safety distance) blocks the
    goal: an error, not an escape plan through a gap."""
    wall = np.array([[1500.0, y, 250.0] for y in range(0, 3001, 550)])
    rp = Replanner(scenario, iterations_per_replan=20, seed=3)
    r = rp.plan(0.0, START, None, wall, scenario.goal)
    assert not r.ok and not r.escape and 'cannot be reached' in r.error


def test_plan_from_just_outside_the_bounds(scenario):
    """A USV that overshot the edge of the planning area by 400 m (4 cells), still pointing
    out and stopped, is led back in: row 0 is its own position, row 1 the grid point inside,
    headings continuous from there, vessels predicted for when it gets there; 3000 m out (30
    cells, beyond OUTSIDE_CELLS) is an error."""
    rp = Replanner(scenario, iterations_per_replan=20, seed=3)
    tracks = tracks_of(scenario, 50.0)
    state = [1500.0, -400.0, -math.pi / 2, 0.0, 0.0, 0.0]
    r = rp.plan(50.0, state, tracks, None, scenario.goal)
    assert r.ok and r.escape and 'outside the planning bounds' in r.warnings[-1]
    assert r.path[0, :3].tolist() == [50.0, 1500.0, -400.0]
    assert r.path[1, 1:3].tolist() == [1500.0, 0.0]
    assert r.path[0, 3] == pytest.approx(math.pi / 2) and r.path[0, 4] == SPEED_MODES[1]
    dt = 400.0 / SPEED_MODES[1]
    assert r.path[1, 0] == pytest.approx(50.0 + dt)
    assert path_heading_ok(r.path)
    assert r.scenario.vessels[0].x == pytest.approx(tracks[0, 0] + tracks[0, 2] * dt)
    assert np.all(np.diff(r.path[:, 0]) > 0) and len(r.path) > 5
    problem = rp.problem_for(state, tracks, None, scenario.goal, now_s=50.0)
    assert rp.score(problem, r.path) == pytest.approx(r.objective, rel=1e-12)
    far = rp.plan(51.0, [1500.0, -3000.0, math.pi / 2, 5.0, 0.0, 0.0], None, None,
                    scenario.goal)
    assert not far.ok and 'outside the planning bounds' in far.error
    off = Replanner(scenario, iterations_per_replan=20, seed=3, escape_scale=0.0)
    assert not off.plan(50.0, state, None, None, scenario.goal).ok


def test_no_escape_from_bad_input(scenario):
    rp = Replanner(scenario, iterations_per_replan=20, seed=3)
    r = rp.plan(0.0, [math.nan, 1500.0, 0.0, 5.0, 0.0, 0.0], None, None, scenario.goal)
    assert not r.ok and not r.escape and 'odometry is not finite' in r.error
    with pytest.raises(ReplannerError, match='escape_scale'):
        Replanner(scenario, escape_scale=1.5)


def test_a_nan_track_refuses_the_set_fail_closed(replanner, scenario):
    """One input policy (usv_planner.inputs): a set with one bad row is refused whole, never
    planned on in part (the replanner once dropped the row and planned on the rest)."""
    tracks = np.vstack([tracks_of(scenario), [np.nan, 1, 0, 0, 10, 3, 9]])
    r = replanner.plan(0.0, START, tracks, None, scenario.goal)
    assert not r.ok and r.n_dropped_tracks == 0 and r.path.shape == (0, 5)
    assert r.error == 'tracks refused: row 1 x = nan: must be finite'
    sc, error, _, _ = replanner.scenario_for(START, None, [[1500.0, 1500.0, -1.0]],
                                             scenario.goal)
    assert sc is None and 'static obstacles refused: row 0 radius = -1' in error
    assert replanner.plan(0.0, START, tracks[:1], None, scenario.goal).ok


def test_empty_tracks_and_static_override(replanner, scenario):
    r = replanner.plan(0.0, START, np.zeros((0, 7)), np.array([[1500.0, 1500.0, 200.0]]),
                         scenario.goal)
    assert r.ok and r.scenario.vessels == ()
    sd = scenario.ship_domain.usv_safety_distance
    assert np.all(np.hypot(r.path[:, 1] - 1500.0, r.path[:, 2] - 1500.0) > 200.0 + sd)


def test_tracks_moved_to_the_replan_time(replanner, scenario):
    r = replanner.plan(5.0, START, tracks_of(scenario, 3.0), None, scenario.goal,
                         tracks_stamp_s=3.0)
    v = r.scenario.vessels[0]
    # headon.yaml's vessel: x 2900 at t = 0, 3 m/s due west; tracks of t = 3 moved to t = 5
    assert v.x == pytest.approx(2900.0 - 3.0 * 5.0) and v.heading == pytest.approx(math.pi)


def test_score_reproduces_the_objective(replanner, scenario):
    r = replanner.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    problem = replanner.problem_for(START, tracks_of(scenario), None, scenario.goal)
    assert replanner.score(problem, r.path) == pytest.approx(r.objective, rel=1e-12)
    steps = rows_to_steps(problem, r.path)
    assert steps.node[0] == problem.node_of(200.0, 1500.0)


def test_time_budget_runs_chunks(scenario):
    rp = Replanner(scenario, time_budget_s=0.3, seed=1)
    r = rp.plan(0.0, START, tracks_of(scenario), None, scenario.goal)
    # the first chunk is 5 iterations: more means the budget chained further chunks
    assert r.ok and r.iterations > 5


def test_bad_arguments(scenario):
    with pytest.raises(ReplannerError, match='algorithm'):
        Replanner(scenario, algorithm='ants')
    with pytest.raises(ReplannerError, match='iterations_per_replan'):
        Replanner(scenario, iterations_per_replan=0)


def test_replanner_imports_no_rclpy():
    code = ('import sys, usv_planner.replanner, usv_planner.schedule, usv_planner.escape; '
            'assert "rclpy" not in sys.modules, [m for m in sys.modules if "rclpy" in m]')
    subprocess.run([sys.executable, '-c', code], check=True, cwd=ROOT)
