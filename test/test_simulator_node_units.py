"""simulator_node pieces without DDS: the config object, config/simulator.yaml, plan checks,
and Simulation.hold (the core's wait-for-the-first-plan step)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from usv_interfaces_py import convert as cv
from usv_interfaces_py.scenario import load_scenario
from usv_interfaces_py.params import ConfigError
from usv_sim.node_config import PARAMETERS, SimulatorConfig
from usv_interfaces_py.vessel import load_vessel_params
from usv_sim.simulation import PlanError, Simulation

ROOT = Path(__file__).resolve().parent.parent


def test_simulator_yaml_lists_every_parameter_with_its_default():
    data = yaml.safe_load((ROOT / 'config' / 'simulator.yaml').read_text())
    values = data['simulator_node']['ros__parameters']
    assert list(values) == [p.name for p in PARAMETERS]
    for p in PARAMETERS:
        assert values[p.name] == p.default and type(values[p.name]) is type(p.default), p.name
    text = (ROOT / 'config' / 'simulator.yaml').read_text().splitlines()
    for i, line in enumerate(text):  # every parameter has a comment right above it
        key = line.strip().split(':')[0]
        if key in values and key not in ('tracker_sigma_vel',):
            assert text[i - 1].strip().startswith('#'), key
    assert SimulatorConfig.from_values(values) == SimulatorConfig.defaults()


def test_every_parameter_is_described_and_typed():
    names = [p.name for p in PARAMETERS]
    assert len(names) == len(set(names))
    for p in PARAMETERS:
        assert p.description and type(p.default) in (bool, int, float, str)
        if p.min is not None:
            assert p.min <= p.default <= p.max


@pytest.mark.parametrize('name, value, words', [
    ('dt', -1.0, ['dt', '-1.0']),
    ('dt', 0.0, ['dt', '0.0', '[0.001, 1]']),
    ('time_limit', 0.0, ['time_limit', '> 0']),
    ('publish_rate', 30.0, ['publish_rate', '1/dt']),
    ('real_time_factor', 'x', ['real_time_factor', 'double']),
    ('real_time_factor', math.nan, ['real_time_factor', 'finite']),
    ('exit_on_finish', 1, ['exit_on_finish', 'bool']),
    ('seed', 1.5, ['seed', 'integer']),
    ('tracker_sigma_pos', -0.1, ['tracker_sigma_pos', '-0.1']),
    ('nonsense', 1, ['nonsense', 'unknown']),
])
def test_bad_values_name_the_parameter(name, value, words):
    with pytest.raises(ConfigError) as err:
        SimulatorConfig.from_values({name: value})
    assert all(w in str(err.value) for w in words), str(err.value)
    assert '\n' not in str(err.value)


def test_config_accepts_integers_for_doubles_and_derives_paths(tmp_path):
    cfg = SimulatorConfig.from_values({'dt': 1, 'publish_rate': 1, 'real_time_factor': 0})
    assert cfg.dt == 1.0 and isinstance(cfg.dt, float) and cfg.as_fast_as_possible
    assert cfg.summary_file is None and cfg.goal_tolerance_m is None
    rec = SimulatorConfig.from_values({'record': str(tmp_path / 'bag')})
    assert rec.summary_file == tmp_path / 'bag' / 'summary.json'
    assert SimulatorConfig.from_values({'summary_path': 's.json', 'record': str(
        tmp_path / 'b')}).summary_file == Path('s.json')
    with pytest.raises(ConfigError, match='record'):
        SimulatorConfig.from_values({'record': str(tmp_path)})  # exists


# --- plan checks -------------------------------------------------------------------------
def _path(rows, frame='map'):
    msg = cv.array_to_path(np.asarray(rows, dtype=float), frame_id=frame)
    return msg


GOOD = [[10.0, 0.0, 0.0, 0.0, 5.0], [12.0, 10.0, 0.0, 0.0, 5.0], [20.0, 10.0, 0.0, 0.0, 0.0],
        [22.0, 20.0, 0.0, 0.0, 5.0]]


def test_plan_rows_keep_absolute_stamps():
    from usv_sim.node import plan_rows_from_path

    rows = plan_rows_from_path(_path(GOOD))
    np.testing.assert_allclose(rows[:, 0], [10.0, 12.0, 20.0, 22.0])
    np.testing.assert_allclose(rows[:, 4], [5.0, 5.0, 0.0, 5.0])  # a stop, then on


@pytest.mark.parametrize('mutate, words', [
    (lambda r: r[:0], ['empty']),
    (lambda r: r.__setitem__((1, 2), math.nan) or r, ['pose 1 y', 'finite']),
    (lambda r: r.__setitem__((2, 1), math.inf) or r, ['pose 2 x', 'finite']),
    (lambda r: r.__setitem__((2, 0), 11.0) or r, ['pose 2', 'back in time']),
    (lambda r: r.__setitem__((1, 0), 10.0) or r, ['pose 1', 'same stamp']),
])
def test_bad_plans_are_refused_with_the_reason(mutate, words):
    from usv_sim.node import plan_rows_from_path

    rows = mutate(np.array(GOOD))
    with pytest.raises(PlanError) as err:
        plan_rows_from_path(_path(rows))
    assert all(w in str(err.value) for w in words), str(err.value)


def test_plan_in_another_frame_is_refused():
    from usv_sim.node import plan_rows_from_path

    with pytest.raises(PlanError, match='odom'):
        plan_rows_from_path(_path(GOOD, frame='odom'))


# --- Simulation.hold ---------------------------------------------------------------------
def test_hold_freezes_the_usv_while_time_and_traffic_run():
    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    sim = Simulation(sc, load_vessel_params())
    pose0, nu0 = sim.pose.copy(), sim.body_velocity.copy()
    v0 = sim.vessels()
    for _ in range(200):
        sim.hold()
    assert sim.time == pytest.approx(10.0)
    np.testing.assert_allclose(sim.pose, pose0)
    np.testing.assert_allclose(sim.body_velocity, nu0)
    assert sim.energy_J == 0.0
    moved = np.hypot(*(sim.vessels()[:, 1:3] - v0[:, 1:3]).T)
    np.testing.assert_allclose(moved, [v.speed * 10.0 for v in sc.vessels], rtol=1e-9)
    # released, it moves on from the held state
    sim.step()
    assert sim.pose[0] > pose0[0] and sim.energy_J > 0.0


# --- plans the ship cannot fly (issue #12) ------------------------------------------------
def _ws1_sim() -> Simulation:
    sc = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    return Simulation(sc, load_vessel_params(ROOT / 'config' / 'cybership2.yaml'))


def _plan(*xy_t) -> np.ndarray:
    from usv_interfaces_py.convert import array_to_path, path_to_array

    rows = np.array([[t, x, y, 0.0, 0.0] for x, y, t in xy_t])
    return path_to_array(array_to_path(rows))


@pytest.mark.parametrize('plan, kwargs, words', [
    (lambda x0, y0: _plan((x0, y0, 0.0), (1.0e6, y0, 2.0e5)), {}, ['off the map', 'limit 176 m']),
    (lambda x0, y0: _plan((x0, y0, 0.0), (x0 + 1.0e3, y0, 0.1)), {}, ['m/s', 'top speed 8.44']),
    (lambda x0, y0: _plan((x0, y0, 0.0), (x0 + 500, y0, 100.0)), {'now': 300.0},
     ['ends at 100.000 s', 'limit 60 s']),
    (lambda x0, y0: _plan((x0, y0, 200.0), (x0 + 500, y0, 400.0)), {'now': 300.0,
                                                                     'stamp_s': 200.0},
     ['plan stamped 200.000 s', '100.000 s before']),
])
def test_plans_the_ship_cannot_fly_are_refused(plan, kwargs, words):
    sim = _ws1_sim()
    x0, y0 = sim.pose[:2]
    from usv_sim.cybership2 import _T

    sim.ship.state[_T] = kwargs.pop('now', 0.0)
    with pytest.raises(PlanError) as err:
        sim.check_flyable(plan(x0, y0), max_age_s=60.0, **kwargs)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_a_flyable_plan_passes_and_a_refused_one_keeps_the_last_good_plan():
    sim = _ws1_sim()
    x0, y0 = sim.pose[:2]
    good = _plan((x0, y0, 0.0), (x0 + 500.0, y0, 100.0))
    sim.set_plan(good)
    with pytest.raises(PlanError):
        sim.set_plan(_plan((x0, y0, 0.0), (x0 + 1.0e3, y0, 0.1)))
    np.testing.assert_array_equal(sim.plan, good)


def test_replan_report_reads_the_planner_status_as_the_planner_writes_it():
    """Lockstep reads (replan index, published, plan start) from the planner's /diagnostics
    status, formatted by the same helper the planner node uses; a status without them (an
    older or foreign planner) gives None, so the holds time out instead of misreading."""
    from usv_interfaces_py.diagnostics import make_diagnostic_status
    from usv_sim.node import _replan_report

    for published in (True, False):
        status = make_diagnostic_status(
            name='usv_planner: planner', level='OK', message='plan published',
            values={'replan_index': 7, 'replan_time_s': 140.0, 'plan_start_s': 139.95,
                    'published': published})
        assert _replan_report(status) == (7, published, 139.95)
    bare = make_diagnostic_status(name='usv_planner: planner', level='OK', message='x',
                                  values={'plan_start_s': 1.0})
    assert _replan_report(bare) is None


def test_lockstep_parameters_are_validated():
    assert SimulatorConfig.defaults().lockstep_period == 0.0
    with pytest.raises(ConfigError, match='lockstep_period'):
        SimulatorConfig.from_values({'lockstep_period': -1.0})
    with pytest.raises(ConfigError, match='lockstep_timeout'):
        SimulatorConfig.from_values({'lockstep_timeout': -5.0})
