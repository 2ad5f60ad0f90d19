"""The kernels' objective against an independent evaluator written from the equations
(issue #10: ``usv_planner.reference`` shares the kernels' precomputed inputs, so it cannot
catch a wrong reading; ``independent_objective`` recomputes every term from the raw scenario).

Checked paths: the best paths of ACO, ACOLS O/C and PSO on both shipped workspaces, and
hand-made paths on a small scenario built so that they wait (stops), change speed, turn at
three speeds, and cross blue and green zones of four vessels (one on each branch of eq.
12-14) and of three islands, two of whose rings overlap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from independent_objective import PAPER_SPEED_MODES, objective_from_equations, \
    vessel_domain_extents
from usv_interfaces_py.scenario import (SPEED_MODES, load_scenario, scenario_from_dict,
                                        vessel_params_path)
from usv_interfaces_py.vessel import load_vessel_params
from usv_planner.cost import (C_DIST, C_DTETA, C_ENERGY, C_FEASIBLE, C_OF, C_PICI, C_STOP,
                              C_TIME)
from usv_planner.grid import DIRS
from usv_planner.optimizers import Steps, evaluate_steps, plan, steps_to_rows
from usv_planner.problem import build_problem
from usv_sim.energy import speed_mode_energy

CONFIG = Path(__file__).resolve().parent.parent / 'config'
TERMS = ('objective', 'energy_J', 'travel_time_s', 'sum_PiCi', 'delta_teta', 'stop_time_s',
         'distance_m')
_COST_INDEX = {'objective': C_OF, 'energy_J': C_ENERGY, 'travel_time_s': C_TIME,
               'sum_PiCi': C_PICI, 'delta_teta': C_DTETA, 'stop_time_s': C_STOP,
               'distance_m': C_DIST}


def vessel_energy(scenario):
    """The vessel model's table (steady power [W] per mode, speed-change energy [J])."""
    return speed_mode_energy(load_vessel_params(vessel_params_path(scenario)), SPEED_MODES)


def assert_terms_agree(kernel: dict, mine: dict, label: str):
    bad = []
    for key in TERMS:
        tol = {'rel': 1e-9, 'abs': 1e-15} if key == 'sum_PiCi' else {'rel': 1e-9, 'abs': 0.0}
        if key in ('delta_teta', 'stop_time_s') and kernel[key] == 0.0:
            tol['abs'] = 1e-12
        if not kernel[key] == pytest.approx(mine[key], **tol):
            bad.append(f'{label}: {key}: kernel {kernel[key]!r}, equations {mine[key]!r}')
    assert not bad, '\n'.join(bad)


def test_speed_modes_are_the_papers():
    assert tuple(SPEED_MODES) == PAPER_SPEED_MODES


# --------------------------------------------------------------- optimizers on the workspaces

@pytest.fixture(scope='module', params=['workspace1', 'workspace2'])
def workspace(request):
    scenario = load_scenario(CONFIG / f'{request.param}.yaml')
    return request.param, scenario, build_problem(scenario), vessel_energy(scenario)


@pytest.mark.parametrize('algorithm', ['aco', 'acols_oc', 'pso'])
def test_best_path_of_each_optimizer_agrees(workspace, algorithm):
    name, scenario, problem, (power_W, accel_J) = workspace
    result = plan(problem, algorithm, iterations=300, seed=1)
    assert result.feasible
    mine = objective_from_equations(scenario, result.path, power_W, accel_J)
    label = f'{name} {algorithm} seed 1'
    assert_terms_agree(result.terms(), mine, label)
    # the path's stamps are the times its lengths and speeds give
    np.testing.assert_allclose(result.path[:, 0], mine['times'], rtol=1e-9, atol=1e-9)
    assert mine['e_ref'] == pytest.approx(problem.e_ref, rel=1e-12)
    assert mine['t_ref'] == pytest.approx(problem.t_ref, rel=1e-12)
    assert not mine['red']


# ----------------------------------------------------------------------- hand-made paths

def hand_scenario():
    """400 m x 300 m, 10 m grid; the USV goes east along y = 150 (start x 20, goal x 380).

    Domains (t = 10 s, r_min 10 m, Dislimit 25 m, SD 10 m, side_ratio 0.5, time margin 4 s):
    vessel 1 at 3 m/s has V t = 30 m >= Dislimit (eq. 13's 2 Dislimit - V t branch, eq. 14's
    r_min branch) and crosses southward at x = 190 while the USV waits at x = 160, 30 m off
    its track (blue, not red); vessel 2 at 1 m/s (V t < Dislimit, side clamped up to r_min)
    and vessel 3 at anchor (V = 0: fore r_min, stern 0, literal eq. 14) overlap on the path
    near x = 330 (green, and the sum over vessels counts); vessel 4 at 6 m/s (r_fore < r_min,
    side clamped down to Dislimit) runs west 72 m north of the path (green). Islands: 1 and 2
    have overlapping green rings at x ~ 113-117 (the largest ring, not a sum), 3 puts the path
    in its blue ring (33 m from its centre: ring R + 1.5 SD = 35 m, wall R + SD = 30 m).
    """
    return scenario_from_dict({
        'name': 'independent_objective',
        'bounds': {'x_min': 0, 'x_max': 400, 'y_min': 0, 'y_max': 300},
        'grid_resolution': 10.0,
        'start': {'x': 20, 'y': 150, 'heading_deg': 0, 'speed': 5.0},
        'goal': {'x': 380, 'y': 150},
        'static_obstacles': [[100, 186, 20], [130, 114, 20], [250, 117, 20]],
        'vessels': [
            {'id': 1, 'x': 190, 'y': 285, 'heading_deg': -90, 'speed': 3.0, 'length': 20,
             'beam': 5},
            {'id': 2, 'x': 394, 'y': 41, 'heading_deg': 135, 'speed': 1.0, 'length': 16,
             'beam': 4},
            {'id': 3, 'x': 330, 'y': 190, 'heading_deg': 0, 'speed': 0.0, 'length': 20,
             'beam': 6},
            {'id': 4, 'x': 605, 'y': 222, 'heading_deg': 180, 'speed': 6.0, 'length': 30,
             'beam': 6},
        ],
        'ship_domain': {'t_sample': 10.0, 'r_min': 10.0, 'dislimit': 25.0,
                        'usv_safety_distance': 10.0, 'side_ratio': 0.5, 'time_margin_s': 4.0},
        'optimizer': {'stop_duration': 4.0, 'population': 8, 'n_q': 2, 'n_best': 2},
    })


#: Moves (direction index, speed mode) and stops ('S'), from the start: a knight-step
#: detour (turns at 7.5, 5 and 2.5 m/s), a wait for vessel 1, a restart and mixed speeds.
def hand_moves(n_stops: int):
    return ([(0, 3), (1, 3), (0, 2), (15, 1), (0, 1)] + [(0, 2)] * 7 + ['S'] * n_stops
            + [(0, 1), (0, 1), (0, 3), (0, 3), (0, 2), (0, 1)] + [(0, 2)] * 6 + [(0, 3)] * 6
            + [(0, 2)] * 3)


def hand_steps(problem, moves) -> Steps:
    node, dirs, modes = [problem.node_of(20.0, 150.0)], [0], [2]
    for move in moves:
        if move == 'S':
            node.append(node[-1])
            dirs.append(dirs[-1])
            modes.append(0)
            continue
        d, mode = move
        ix, iy = divmod(node[-1], problem.ny)
        node.append(int((ix + DIRS[d][0]) * problem.ny + iy + DIRS[d][1]))
        dirs.append(d)
        modes.append(mode)
    return Steps(np.array(node, dtype=np.int64), np.array(dirs, dtype=np.int64),
                 np.array(modes, dtype=np.int64))


@pytest.fixture(scope='module')
def hand():
    scenario = hand_scenario()
    return scenario, build_problem(scenario), vessel_energy(scenario)


def test_domain_extents_worked_by_hand(hand):
    """Eq. 12-14 + readings, worked by hand for the hand scenario's four vessels."""
    dom = hand[0].ship_domain
    # vessel 1: V t = 30 >= 25: r_fore = 2*25 - 30 = 20 >= r_min; stern r_min; side 0.5*30
    assert vessel_domain_extents(3.0, 20, 5, dom) == pytest.approx(
        (20 + 10 + 10 + 12, 10 + 10 + 10 + 12, 15 + 2.5 + 10))
    # vessel 2: V t = 10 < 25: fore = stern = 10; side 0.5*10 = 5 -> r_min 10
    assert vessel_domain_extents(1.0, 16, 4, dom) == pytest.approx(
        (10 + 8 + 10 + 4, 10 + 8 + 10 + 4, 10 + 2 + 10))
    # vessel 3 at anchor: fore r_min, stern V t = 0 (eq. 14 has no floor), side r_min
    assert vessel_domain_extents(0.0, 20, 6, dom) == pytest.approx(
        (10 + 10 + 10, 0 + 10 + 10, 10 + 3 + 10))
    # vessel 4: V t = 60: r_fore = -10 -> r_min; stern r_min; side 30 -> Dislimit 25
    assert vessel_domain_extents(6.0, 30, 6, dom) == pytest.approx(
        (10 + 15 + 10 + 24, 10 + 15 + 10 + 24, 25 + 3 + 10))


def test_hand_path_with_stops_speed_changes_and_zones_agrees(hand):
    scenario, problem, (power_W, accel_J) = hand
    steps = hand_steps(problem, hand_moves(6))
    cost, times = evaluate_steps(problem, steps)
    assert cost[C_FEASIBLE] == 1.0  # clear of the islands' walls and of every red zone
    rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, times)
    mine = objective_from_equations(scenario, rows, power_W, accel_J)
    kernel = {key: float(cost[i]) for key, i in _COST_INDEX.items()}
    assert_terms_agree(kernel, mine, 'hand-made path, 6 stops')
    np.testing.assert_allclose(times, mine['times'], rtol=1e-9, atol=1e-9)

    # not vacuous: every ingredient of the objective is exercised
    s = mine['samples']
    assert mine['stop_time_s'] == 6 * scenario.optimizer.stop_duration
    assert len(set(steps.modes.tolist())) == 4 and mine['delta_teta'] > 0
    assert not mine['red'] and s['vessel_blue'] > 0 and s['vessel_green'] > 0
    assert all(p > 0 for p in mine['pici_per_vessel'])  # all four vessels' zones are met
    assert s['vessel_overlap'] > 0  # the sum over vessels matters
    assert s['island_blue'] > 0 and s['island_green'] > 0 and mine['pici_islands'] > 0
    assert s['island_overlap'] > 0  # the largest ring, not a sum, matters
    assert s['near_boundary'] == 0  # no sample where the two sides could round apart


def test_hand_path_into_a_red_zone_agrees(hand):
    """Without the wait the USV runs into vessel 1's domain: infeasible, p_red counted."""
    scenario, problem, (power_W, accel_J) = hand
    steps = hand_steps(problem, hand_moves(0))
    cost, times = evaluate_steps(problem, steps)
    assert cost[C_FEASIBLE] == 0.0
    rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, times)
    mine = objective_from_equations(scenario, rows, power_W, accel_J)
    assert mine['red'] and mine['samples']['vessel_red'] > 0
    assert mine['sum_PiCi'] > 1.0  # red samples at p_red = 1
    kernel = {key: float(cost[i]) for key, i in _COST_INDEX.items()}
    assert_terms_agree(kernel, mine, 'hand-made path, no stops (red)')


def test_the_comparison_has_teeth(hand):
    """Another reading of the domain on the same path (no time margin; side_ratio 1) gives a
    Sigma P_i C_i that the tolerance rejects."""
    from dataclasses import replace

    scenario, problem, (power_W, accel_J) = hand
    steps = hand_steps(problem, hand_moves(6))
    cost, times = evaluate_steps(problem, steps)
    rows = steps_to_rows(problem, steps.node, steps.dirs, steps.modes, times)
    for change in ({'time_margin_s': 0.0}, {'side_ratio': 1.0}):
        other = replace(scenario, ship_domain=replace(scenario.ship_domain, **change))
        pici = objective_from_equations(other, rows, power_W, accel_J)['sum_PiCi']
        assert not float(cost[C_PICI]) == pytest.approx(pici, rel=1e-9, abs=1e-15), change


# ------------------------------------------------------------ COLREG roles (SPEC §8)

ROLES = ('head_on', 'crossing_give_way', 'stand_on_act', 'stand_on_hold')


@pytest.mark.parametrize('head_on', ['head_on', 'head_on_wide'])
@pytest.mark.parametrize('algorithm', ['aco', 'acols_oc'])
def test_best_path_with_colreg_roles_agrees(algorithm, head_on):
    """Workspace 1 with a COLREG role on each of its four vessels (their planning domains:
    extension ellipses and a held vessel's hull-only domain) scores the same by the
    equations as by the kernels."""
    from dataclasses import replace

    scenario = load_scenario(CONFIG / 'workspace1.yaml')
    scenario = replace(scenario, vessels=tuple(
        replace(v, role=role) for v, role in zip(scenario.vessels, (head_on, *ROLES[1:]))))
    problem = build_problem(scenario)
    assert len(problem.vessels) == len(scenario.vessels) + 3  # three extension rows
    power_W, accel_J = vessel_energy(scenario)
    result = plan(problem, algorithm, iterations=300, seed=2)
    assert result.feasible
    mine = objective_from_equations(scenario, result.path, power_W, accel_J)
    assert_terms_agree(result.terms(), mine, f'workspace1 with roles {algorithm}')
    assert not mine['red']


@pytest.mark.parametrize('algorithm', ['aco', 'acols_oc'])
@pytest.mark.parametrize('mode', [1, 2])
def test_a_stand_on_speed_hold_plans_one_speed_mode_and_agrees(algorithm, mode):
    """A held stand-on's speed hold (usv_planner.colregs.Roles.apply: the speed_prior of one
    mode) gives a plan in that mode alone, no stop, that scores the same by the equations."""
    from usv_planner.colregs import Roles

    scenario = load_scenario(CONFIG / 'workspace1.yaml')
    held = Roles({v.id: 'stand_on_hold' for v in scenario.vessels}, (), mode).apply(scenario)
    result = plan(build_problem(held), algorithm, iterations=200, seed=1)
    assert result.feasible
    assert np.all(result.path[1:, 4] == SPEED_MODES[mode]), np.unique(result.path[1:, 4])
    power_W, accel_J = vessel_energy(held)
    mine = objective_from_equations(held, result.path, power_W, accel_J)
    assert_terms_agree(result.terms(), mine, f'workspace1 held at mode {mode} {algorithm}')
