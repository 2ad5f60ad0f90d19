"""The planner's output fingerprint (usv_planner.fingerprint): reproducible, and it changes
when what the planner outputs for its fixed inputs changes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from usv_planner.fingerprint import (REPLANS, config_fingerprint, fingerprint_inputs,
                                     output_fingerprint)
from usv_planner.node import PlannerConfig

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'test' / 'data' / 'crossing.yaml')


def _config(**changes) -> PlannerConfig:
    return PlannerConfig.from_values({'scenario': SCENARIO, 'algorithm': 'acols_oc',
                                      'iterations': 10, 'replan_period': 5.0, 'seed': 7,
                                      **changes})


@pytest.fixture(scope='module')
def reference() -> str:
    return config_fingerprint(_config())


def test_same_planner_same_fingerprint(reference):
    assert config_fingerprint(_config()) == reference
    assert len(reference) == 16 and int(reference, 16) >= 0


@pytest.mark.parametrize('changes', [{'seed': 8}, {'algorithm': 'aco'},
                                     {'replace_margin': 0.5}, {'w_time': 2.0}],
                         ids=lambda c: next(iter(c)))
def test_another_planner_another_fingerprint(reference, changes):
    assert config_fingerprint(_config(**changes)) != reference


def test_time_budget_and_record_do_not_enter(reference, tmp_path):
    config = dataclasses.replace(_config(), time_budget=0.5, record=str(tmp_path / 'bag'))
    assert config_fingerprint(config) == reference


def test_inputs_follow_the_plan_then_leave_it():
    base = _config().load_scenario()
    first = fingerprint_inputs(base, 0, 0.0, None)
    assert np.allclose(first['state'][:4], base.start)
    path = np.array([[0.0, 0.0, 0.0, 0.0, 2.0], [10.0, 20.0, 0.0, 0.0, 2.0]])
    on = fingerprint_inputs(base, 1, 5.0, path)
    assert np.allclose(on['state'][:4], [10.0, 0.0, 0.0, 2.0])
    off = fingerprint_inputs(base, REPLANS - 1, 5.0, path)
    assert off['state'][1] < 0.0
    v = base.vessels[0]
    assert np.allclose(on['tracks'][0, [0, 1]], [v.x + 5.0 * on['tracks'][0, 2],
                                                  v.y + 5.0 * on['tracks'][0, 3]])


def test_bad_period_named():
    config = _config()
    with pytest.raises(ValueError, match='period_s'):
        output_fingerprint(config.flight_planner(config.load_scenario()),
                           config.load_scenario(), period_s=0.0)
