"""Recorded encounters (test/data) replayed into a fresh planner reproduce its plans."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from usv_interfaces_py.replay import bag_custom_data
from usv_tools.replay import (_planner_config, main, planner_fingerprint, recorded_replans,
                              replay_bag)

ROOT = Path(__file__).resolve().parent.parent
BAGS = [ROOT / 'test' / 'data' / name for name in ('headon', 'crossing', 'overtaking')]


@pytest.mark.parametrize('bag', BAGS, ids=lambda p: p.name)
def test_bag_is_small_and_complete(bag):
    assert (bag / 'metadata.yaml').exists()
    assert sum(f.stat().st_size for f in bag.iterdir()) < 1_000_000
    config, scenario_yaml = _planner_config(bag)
    assert config['seed'] == 7 and scenario_yaml


STALE = ('the planner plans differently from the one that recorded the bags in test/data '
         '(output fingerprint, usv_planner.fingerprint): if that is intended, re-record them '
         'with scripts/make_test_bags.py and commit them\n')


def _fingerprints(bag):
    config, _ = _planner_config(bag)
    params = {**config, 'scenario': str(ROOT / config['scenario'])}
    return bag_custom_data(bag).get('usv_planner.output_fingerprint'), planner_fingerprint(params)


@pytest.mark.parametrize('bag', BAGS, ids=lambda p: p.name)
def test_bag_was_recorded_by_this_planner(bag):
    """The bag's output fingerprint is this planner's (no DDS: the fast tier catches a
    changed planner before the replay does)."""
    recorded, now = _fingerprints(bag)
    assert recorded is not None and now == recorded, \
        STALE + f'{bag.name}: recorded {recorded}, this planner {now}'


@pytest.mark.parametrize('bag', BAGS, ids=lambda p: p.name)
def test_replay_reproduces_recorded_plans(bag, ros_env):
    # 12x the recorded timing: the schedule is stamp-driven (the plans do not depend on the
    # pace) and the planner plans in its own thread; its inputs are refused as from the
    # future only 60 s of sim time (5 s wall here) ahead of its clock
    report = replay_bag(bag, rate=12.0, env=ros_env)
    assert report.comparisons, report.summary()
    assert report.same_planner, STALE + report.summary()
    assert report.ok, report.summary()
    assert report.identical == len(report.comparisons), report.summary()
    assert report.extra_plans == 0
    assert report.planner_returncode == 0


def test_recorded_inputs_rebuild_every_plan():
    bag = BAGS[0]
    config, _ = _planner_config(bag)
    jobs = recorded_replans(bag, config)
    from usv_interfaces_py.bag import read_messages
    stamps = [round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 6)
              for _, _, _, m in read_messages(bag, ('/plan',))]
    assert stamps and all(t in jobs for t in stamps)


def test_cli_mismatch_with_another_seed_exits_1(ros_env, tmp_path, monkeypatch):
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    out = tmp_path / 'report.json'
    code = main([str(BAGS[1]), '--rate', '12', '--tolerance', '0', '--json', str(out),
                 '--planner-args', '-p', 'seed:=12345'])
    data = json.loads(out.read_text())
    assert code == 1 and not data['ok']
    assert any(not p['identical'] for p in data['plans'])


@pytest.mark.parametrize('argv', [['/no/such/bag'], [str(BAGS[0]), '--rate', '-1'],
                                  [str(BAGS[0]), '--tolerance', '-0.1'], ['--bogus']])
def test_cli_bad_input_exits_2(argv, capsys):
    assert main(argv) == 2
