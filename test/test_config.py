"""The planner's parameters are declared once (usv_planner.parameters): the node's config,
config/planner.yaml, the library classes and the Python API's planner all follow that table."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
import yaml

from usv_interfaces_py.params import ConfigError
from usv_planner.config import PlannerConfig, planner_for, resolve_scenario_path
from usv_planner.flight import FlightParams
from usv_planner.parameters import DEFAULTS, PARAMETERS, default
from usv_planner.replanner import Replanner
from usv_interfaces_py.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def _same(a, b) -> bool:
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) \
        or a == b


def test_config_fields_are_the_table():
    assert [f.name for f in fields(PlannerConfig)] == [p.name for p in PARAMETERS]
    config = PlannerConfig.defaults()
    for p in PARAMETERS:
        assert _same(getattr(config, p.name), p.default), p.name


def test_planner_yaml_lists_every_parameter_with_its_default():
    text = (ROOT / 'config' / 'planner.yaml').read_text()
    values = dict(yaml.safe_load(text)['planner_node']['ros__parameters'])
    assert values.pop('use_sim_time') is True
    assert list(values) == [p.name for p in PARAMETERS]
    for p in PARAMETERS:
        v = values[p.name]
        if p.name == 'scenario':  # a path relative to the repository: the same file
            assert Path(resolve_scenario_path(v)).resolve() == Path(p.default).resolve()
            continue
        assert _same(v, p.default) and type(v) is type(p.default), p.name
    PlannerConfig.from_values({**values, 'scenario': DEFAULTS['scenario']})  # valid as a whole


def test_library_defaults_are_the_nodes():
    """FlightParams and Replanner take their defaults from the table (a user of the Python API
    plans with the node's iterations and schedule-slip margin, not the scenario's budget)."""
    fp = FlightParams()
    assert fp.commit_horizon_s == default('commit_horizon')
    assert fp.replace_margin == default('replace_margin')
    assert fp.deviation_m == default('deviation_limit')
    assert fp.colregs is default('colregs')
    rp = Replanner(load_scenario(ROOT / 'config' / 'workspace1.yaml'))
    assert rp.algorithm == default('algorithm') and rp.iterations == default('iterations')
    assert rp.time_margin_s == default('time_margin')
    assert rp.escape_scale == default('escape_scale')


def test_planner_for_is_the_node_planner():
    """planner_for builds what PlannerConfig.flight_planner builds for planner_node: the
    vessel's planning margin and fillet radius included; overrides by parameter name."""
    fp = planner_for('config/workspace1.yaml', seed=4, iterations=7)
    cfg = PlannerConfig.from_values({'scenario': resolve_scenario_path('config/workspace1.yaml'),
                                     'seed': 4, 'iterations': 7})
    ref = cfg.flight_planner(cfg.load_scenario())
    assert fp.params == ref.params and fp.params.turn_radius_m > 0
    for name in ('algorithm', 'iterations', 'seed', 'margin_m', 'time_margin_s',
                 'escape_scale', 'time_budget_s'):
        assert getattr(fp.replanner, name) == getattr(ref.replanner, name), name
    assert fp.replanner.iterations == 7 and fp.replanner.seed == 4
    assert fp.replanner.margin_m > default('tracking_allowance')  # + half the hull
    sc = fp.replanner.base
    x, y, yaw, u = sc.start
    flight = fp.replan(0.0, [x, y, yaw, u, 0.0, 0.0], None, None, sc.goal)
    assert flight.ok and flight.outcome == 'nominal'
    assert np.all(np.isfinite(flight.path))


def test_planner_for_names_a_bad_parameter():
    with pytest.raises(ConfigError, match='iterations'):
        planner_for('config/workspace1.yaml', iterations=0)
    with pytest.raises(ConfigError, match='algoritm'):
        planner_for('config/workspace1.yaml', algoritm='aco')
