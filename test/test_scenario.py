"""Scenario files: the shipped workspaces load, and wrong scenarios are refused with a
ScenarioError that names the field (STYLE: errors say what to fix)."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from usv_interfaces_py.scenario import ScenarioError, load_scenario, scenario_from_dict

CONFIG = Path(__file__).resolve().parent.parent / 'config'


@pytest.mark.parametrize('name, n_static, n_vessels, population', [
    ('workspace1', 9, 4, 30),
    ('workspace2', 15, 7, 50),
])
def test_workspaces_load(name, n_static, n_vessels, population):
    sc = load_scenario(CONFIG / f'{name}.yaml')
    assert sc.name == name
    assert sc.static_obstacles.shape == (n_static, 3)
    assert len(sc.vessels) == n_vessels
    assert sc.optimizer.population == population
    assert sc.bounds == (0.0, 10000.0, 0.0, 10000.0)
    assert sc.grid_resolution == 100.0
    assert sc.start[:2] == (500.0, 5000.0) and sc.goal == (9500.0, 5000.0)
    assert np.all(sc.static_obstacles[:, 2] > 0)
    assert len({v.id for v in sc.vessels}) == n_vessels
    # headings are radians in the Scenario, degrees in the file
    raw = yaml.safe_load((CONFIG / f'{name}.yaml').read_text())
    for v, rv in zip(sc.vessels, raw['vessels']):
        assert v.heading == pytest.approx(math.radians(rv['heading_deg']))
    # the paper's §6.1 parameters
    opt = sc.optimizer
    assert (opt.alpha, opt.beta_start, opt.beta_end, opt.evaporation, opt.q, opt.tau0) == \
        (1.0, 1.0, 2.0, 0.5, 0.5, 0.5)
    assert sc.source == str(CONFIG / f'{name}.yaml')


def test_workspaces_build_a_problem():
    from usv_planner.problem import build_problem

    energy = (np.array([50.0, 200.0, 600.0, 1500.0]), np.zeros((4, 4)))
    for name in ('workspace1', 'workspace2'):
        sc = load_scenario(CONFIG / f'{name}.yaml')
        p = build_problem(sc, energy=energy)
        # at least the straight start-goal line, minus the goal tolerance (plans end within
        # it; 0 = one knight step)
        straight = math.hypot(sc.goal[0] - sc.start[0], sc.goal[1] - sc.start[1])
        tol = sc.optimizer.goal_tolerance or math.sqrt(5.0) * sc.grid_resolution
        assert p.lower_bound_m >= straight - tol
        assert p.vessels.shape[0] == len(p.scenario.vessels)


BASE = {
    'name': 'base',
    'bounds': {'x_min': 0.0, 'x_max': 300.0, 'y_min': 0.0, 'y_max': 300.0},
    'grid_resolution': 10.0,
    'start': {'x': 20.0, 'y': 150.0, 'heading_deg': 0.0, 'speed': 5.0},
    'goal': {'x': 280.0, 'y': 150.0},
    'static_obstacles': [[150.0, 150.0, 30.0]],
    'vessels': [{'id': 1, 'x': 150.0, 'y': 20.0, 'heading_deg': 90.0, 'speed': 3.0,
                 'length': 20.0, 'beam': 5.0}],
    'optimizer': {'population': 10},
}


def test_base_is_valid():
    sc = scenario_from_dict(copy.deepcopy(BASE))
    assert sc.static_obstacles.shape == (1, 3)


def _bad(path, value):
    """BASE with the value at ``path`` (a tuple of keys/indices) replaced, or removed if
    value is the Ellipsis."""
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is Ellipsis:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


@pytest.mark.parametrize('path, value, field, words', [
    # start (or goal) inside a static obstacle's radius + safety distance
    (('static_obstacles',), [[25.0, 150.0, 10.0]], 'start', 'inside static_obstacles[0]'),
    (('static_obstacles',), [[150.0, 150.0, 30.0], [270.0, 155.0, 5.0]], 'goal',
     'inside static_obstacles[1]'),
    # out of bounds
    (('goal', 'x'), 301.0, 'goal.x', 'outside bounds'),
    (('start', 'y'), -1.0, 'start.y', 'outside bounds'),
    # negative or zero sizes
    (('static_obstacles',), [[150.0, 150.0, -5.0]], 'static_obstacles[0].radius', '> 0'),
    (('vessels', 0, 'length'), -20.0, 'vessels[0].length', '> 0'),
    (('grid_resolution',), 0.0, 'grid_resolution', '> 0'),
    (('start', 'speed'), -1.0, 'start.speed', '>= 0'),
    # NaN and infinity
    (('goal', 'y'), float('nan'), 'goal.y', 'finite'),
    (('vessels', 0, 'speed'), float('inf'), 'vessels[0].speed', 'finite'),
    (('static_obstacles',), [[150.0, float('nan'), 30.0]], 'static_obstacles[0][1]', 'finite'),
    # unknown keys
    (('colour',), 'red', 'scenario.colour', 'unknown key'),
    (('start', 'yaw'), 0.0, 'start.yaw', 'unknown key'),
    (('optimizer', 'populaton'), 10, 'optimizer.populaton', 'unknown key'),
    (('vessels', 0, 'draught'), 3.0, 'vessels[0].draught', 'unknown key'),
    (('ship_domain',), {'r_mim': 3.0}, 'ship_domain.r_mim', 'unknown key'),
    # wrong types
    (('goal', 'x'), '280', 'goal.x', 'must be a number'),
    (('start', 'x'), True, 'start.x', 'must be a number'),
    (('optimizer', 'population'), 10.5, 'optimizer.population', 'integer'),
    (('optimizer', 'elitist'), 'yes', 'optimizer.elitist', 'true or false'),
    (('static_obstacles',), [[1.0, 2.0]], 'static_obstacles[0]', 'list of 3 numbers'),
    (('static_obstacles',), {'a': 1}, 'static_obstacles', 'must be a list'),
    (('vessels',), 'none', 'vessels', 'must be a list'),
    (('bounds',), [0, 300, 0, 300], 'bounds', 'must be a mapping'),
    # missing and inconsistent
    (('goal',), Ellipsis, 'scenario.goal', 'missing'),
    (('vessels', 0, 'beam'), Ellipsis, 'vessels[0].beam', 'missing'),
    (('bounds', 'x_max'), -10.0, 'bounds.x_max', 'must be > x_min'),
    (('optimizer', 'heuristic'), 'astar', 'optimizer.heuristic', 'must be'),
    (('optimizer', 'n_best'), 5, 'optimizer.n_best', 'n_q * n_best'),
    (('optimizer', 'evaporation'), 1.5, 'optimizer.evaporation', '[0, 1]'),
    (('ship_domain',), {'blue_scale': 2.5}, 'ship_domain.green_scale', 'blue_scale'),
])
def test_bad_scenarios_are_refused_naming_the_field(path, value, field, words):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_bad(path, value), source='bad.yaml')
    err = info.value
    assert err.field == field
    assert words in str(err)
    assert str(err).startswith(f'bad.yaml: {field} = ')


def test_duplicate_vessel_id():
    data = copy.deepcopy(BASE)
    data['vessels'].append(dict(data['vessels'][0]))
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.field == 'vessels[1].id'


def test_not_a_mapping():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict([1, 2, 3])
    assert info.value.field == 'scenario'


def test_yaml_file_with_nan_names_file_and_field(tmp_path):
    text = (CONFIG / 'workspace1.yaml').read_text().replace('goal: {x: 9500.0, y: 5000.0}',
                                                            'goal: {x: .nan, y: 5000.0}')
    assert '.nan' in text  # the replace found the goal line
    f = tmp_path / 'ws.yaml'
    f.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.field == 'goal.x'
    assert str(f) in str(info.value)


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ScenarioError, match='cannot be read'):
        load_scenario(tmp_path / 'missing.yaml')
    f = tmp_path / 'broken.yaml'
    f.write_text('bounds: {x_min: 0, x_max: [\n')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(f)


def test_scenario_error_is_a_value_error():
    assert issubclass(ScenarioError, ValueError)
