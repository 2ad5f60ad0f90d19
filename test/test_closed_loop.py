"""Closed loop over DDS: real simulator_node and planner_node processes (issue #4, item 4).

The planner is stopped mid-run and a new one started; the simulator keeps flying the last
plan meanwhile, and the new planner picks up from the ship's state. Both nodes record, and
their bags are read back by an independent reader (mcap + mcap-ros2-support).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from usv_interfaces_py.process import ros_args
from usv_planner.flight import OUTCOMES
from usv_tools.demo import _stop

from usv_interfaces_py.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'test' / 'data' / 'closed_loop.yaml'
START_X, GOAL = load_scenario(SCENARIO).start[0], load_scenario(SCENARIO).goal
PUBLISH_RATE = 10.0


def read_mcap(bag: Path) -> tuple[Counter, dict[str, list]]:
    """Topic counts and decoded messages of a rosbag2 MCAP bag, with mcap-ros2-support."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    files = sorted(bag.glob('*.mcap'))
    assert files, f'no .mcap in {bag}'
    counts: Counter = Counter()
    msgs: dict[str, list] = {}
    for f in files:
        with open(f, 'rb') as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, channel, _, msg in reader.iter_decoded_messages():
                counts[channel.topic] += 1
                msgs.setdefault(channel.topic, []).append(msg)
    return counts, msgs


def plan_receipt_delays(bag: Path) -> list[float]:
    """For every /plan in a bag: its log time (the recorder's receive time) minus its header
    stamp [s], read with the mcap library."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = []
    for f in sorted(bag.glob('*.mcap')):
        with open(f, 'rb') as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, _, message, msg in reader.iter_decoded_messages(topics=['/plan']):
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                out.append(message.log_time * 1e-9 - stamp)
    return out


def planner(tmp_path: Path, name: str, env: dict) -> subprocess.Popen:
    cmd = [sys.executable, '-m', 'usv_planner.node'] + ros_args({
        'scenario': str(SCENARIO), 'use_sim_time': True, 'algorithm': 'acols_oc',
        'iterations': 30, 'replan_period': 10.0, 'seed': 3, 'goal_x': GOAL[0],
        'goal_y': GOAL[1],
        'record': str(tmp_path / name)})
    return subprocess.Popen(cmd, env=env, stdout=open(tmp_path / f'{name}.log', 'w'),
                            stderr=subprocess.STDOUT)


def sim_clock(context) -> tuple:
    """A node in the test process that remembers the latest /clock [s]."""
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock

    import rclpy
    node = rclpy.create_node('closed_loop_probe', context=context)
    latest = {'t': 0.0}
    node.create_subscription(
        Clock, '/clock', lambda m: latest.__setitem__('t', m.clock.sec + 1e-9 * m.clock.nanosec),
        qos_profile_sensor_data)
    return node, latest


def spin_until(node, context, predicate, wall_timeout: float) -> bool:
    from rclpy.executors import SingleThreadedExecutor
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    end = time.monotonic() + wall_timeout
    try:
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
            if predicate():
                return True
        return False
    finally:
        ex.remove_node(node)


@pytest.fixture
def run(tmp_path, ros_env, rclpy_context):
    """Planner 1 until ~40 s sim, SIGTERM, planner 2 from ~50 s sim to the end."""
    summary = tmp_path / 'summary.json'
    p1 = planner(tmp_path, 'planner1', ros_env)
    sim_cmd = [sys.executable, '-m', 'usv_sim.node'] + ros_args({
        'scenario': str(SCENARIO), 'real_time_factor': 20.0, 'time_limit': 900.0,
        'exit_on_finish': True, 'record': str(tmp_path / 'simulator'),
        'summary_path': str(summary), 'wait_for_plan': 60.0, 'publish_rate': PUBLISH_RATE})
    sim = subprocess.Popen(sim_cmd, env=ros_env, stdout=open(tmp_path / 'sim.log', 'w'),
                           stderr=subprocess.STDOUT)
    probe, clock = sim_clock(rclpy_context)
    procs = [p1, sim]
    try:
        assert spin_until(probe, rclpy_context, lambda: clock['t'] > 40.0, 180.0), \
            (tmp_path / 'sim.log').read_text()[-2000:]
        killed_at = clock['t']
        assert _stop(p1, signal.SIGTERM) == 0, (tmp_path / 'planner1.log').read_text()[-2000:]
        assert spin_until(probe, rclpy_context, lambda: clock['t'] > killed_at + 10.0, 60.0)
        restarted_at = clock['t']
        p2 = planner(tmp_path, 'planner2', ros_env)
        procs.append(p2)
        sim.wait(timeout=300)
        _stop(p2, signal.SIGINT)
    finally:
        for p in procs:
            _stop(p, signal.SIGKILL, timeout=5)
        probe.destroy_node()
    return {'dir': tmp_path, 'summary': json.loads(summary.read_text()), 'sim_rc': sim.returncode,
            'killed_at': killed_at, 'restarted_at': restarted_at}


@pytest.mark.slow
@pytest.mark.dds
def test_closed_loop_with_a_planner_restart(run):
    s = run['summary']
    assert run['sim_rc'] == 0
    assert s['reached_goal'] is True, s
    assert s['safe'] is True, s  # judged on the hulls: no collision, grounding, intrusion, red
    assert s['red_zone_entries'] == 0 and s['static_contacts'] == 0, s

    sim_counts, sim_msgs = read_mcap(run['dir'] / 'simulator')
    assert {'/clock', '/usv/odom', '/obstacles/tracks', '/obstacles/static', '/usv/power',
            '/diagnostics', '/plan'} <= set(sim_counts)
    expected_odom = s['sim_time_s'] * PUBLISH_RATE
    assert 0.9 * expected_odom <= sim_counts['/usv/odom'] <= 1.1 * expected_odom + 2
    assert sim_counts['/obstacles/static'] == 1

    p1_counts, p1_msgs = read_mcap(run['dir'] / 'planner1')
    p2_counts, p2_msgs = read_mcap(run['dir'] / 'planner2')
    for counts in (p1_counts, p2_counts):
        assert {'/clock', '/usv/odom', '/obstacles/tracks', '/plan', '/plan/markers',
                '/diagnostics'} <= set(counts)
        assert counts['/plan'] >= 1
    # the simulator received every plan both planners published
    assert sim_counts['/plan'] == p1_counts['/plan'] + p2_counts['/plan']

    def first_stamp(msg) -> float:
        return msg.poses[0].header.stamp.sec + 1e-9 * msg.poses[0].header.stamp.nanosec

    # planner 2 planned from where the ship was after the restart, not from the start
    assert all(first_stamp(m) < run['killed_at'] + 2.0 for m in p1_msgs['/plan'])
    assert min(first_stamp(m) for m in p2_msgs['/plan']) >= run['restarted_at'] - 2.0
    x0 = p2_msgs['/plan'][0].poses[0].pose.position.x
    assert x0 > START_X + 150.0, 'the restarted planner should start from the ship, well past ' \
        'the start'


@pytest.mark.slow
@pytest.mark.dds
def test_demo_on_workspace_1_is_a_safe_arrival(tmp_path, ros_env):
    """The README's main job over DDS (usv_demo: both nodes as processes, both recording) on
    workspace 1: exit 0 only for a safe arrival, judged on the hulls (SPEC §7)."""
    out = tmp_path / 'demo'
    proc = subprocess.run([sys.executable, '-m', 'usv_tools.demo', '--scenario',
                           str(ROOT / 'config' / 'workspace1.yaml'), '--out', str(out)],
                          env=ros_env, capture_output=True, text=True, timeout=900)
    summary = json.loads((out / 'summary.json').read_text())
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert summary['reached_goal'] is True and summary['safe'] is True, summary
    assert summary['collisions'] == summary['groundings'] == 0
    assert summary['margin_intrusions'] == summary['red_zone_entries'] == 0
    assert (out / 'trajectory.png').stat().st_size > 10_000
    sim_counts, sim_msgs = read_mcap(out / 'simulator')
    planner_counts, _ = read_mcap(out / 'planner')
    assert sim_counts['/plan'] == planner_counts['/plan'] >= 1
    # the ship held at the start until the first plan: the first plan starts at t < 1 s
    first = sim_msgs['/plan'][0].poses[0].header.stamp
    assert first.sec + 1e-9 * first.nanosec < 1.0
    # lockstep (usv_demo's default): the simulator's clock held at each replan until the
    # planner had reported it, so every plan took effect at the sim time it was planned for
    # (its receipt time in the simulator's bag, which is sim time, within a publish period or
    # two of its header stamp), not the replan's wall time x 100 later
    delays = plan_receipt_delays(out / 'simulator')
    assert len(delays) == sim_counts['/plan']
    assert max(delays) < 0.25, sorted(delays)[-5:]
    lock = summary['lockstep']
    assert lock['period_s'] == 20.0 and lock['timeouts'] == 0
    assert lock['holds'] >= summary['replans'] - 1, (lock, summary['replans'])


def test_demo_nodes_get_a_domain_of_their_own_unless_one_is_set():
    """Two usv_demo runs on one machine must not hear each other (found when two ran at once:
    one simulator refused the other planner's plans, 200 m off its map): without
    ROS_DOMAIN_ID, a run reserves a domain with domain_coordinator, which then hands that
    domain to no one else (the test suite's own included) while it is held."""
    import contextlib

    from domain_coordinator import domain_id
    from usv_tools.demo import node_env, reserve_domain

    with contextlib.ExitStack() as stack:
        mine = reserve_domain(stack)
        with domain_id() as other:
            assert other != mine and 1 <= mine <= 100
        env = node_env({'PATH': '/bin', 'ROS_DOMAIN_ID': ''}, mine)
        assert env['ROS_DOMAIN_ID'] == str(mine)
        assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert node_env({'ROS_DOMAIN_ID': '7'}, 12)['ROS_DOMAIN_ID'] == '7'


@pytest.mark.parametrize('case, passed', [('headon_v2p5', 'port'),
                                          ('crossing_starboard_v2p5', 'port')])
def test_demo_keeps_the_colregs(tmp_path, ros_env, case, passed):
    """usv_demo over DDS on a head-on and on a crossing from starboard (the USV gives way):
    a safe arrival with no hard COLREG violation -- head-on passed port to port after a
    first alteration to starboard; the crossing passed astern of the vessel -- and the
    planner's /diagnostics (read back from its bag by mcap-ros2) gave the vessel that role."""
    out = tmp_path / 'demo'
    proc = subprocess.run([sys.executable, '-m', 'usv_tools.demo', '--scenario',
                           str(ROOT / 'config' / 'encounters' / f'{case}.yaml'), '--out',
                           str(out)], env=ros_env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['safe'] is True
    (enc,) = [e for e in summary['colregs'] if e['risk']]
    kind = 'head_on' if case.startswith('headon') else 'crossing_give_way'
    assert enc['kind'] == kind
    assert enc['violations'] == [] and summary['colreg_violations'] == 0, enc
    assert enc['passed'] == passed and enc['first_alteration'] == 'starboard', enc
    if kind == 'crossing_give_way':
        assert enc['crossed'] == 'astern', enc
    assert 'COLREG V1' in proc.stdout
    _, msgs = read_mcap(out / 'planner')
    roles, outcomes = set(), []
    for m in msgs['/diagnostics']:
        for st in m.status:
            roles.update(kv.value for kv in st.values if kv.key == 'colreg_roles')
            outcomes += [kv.value for kv in st.values if kv.key == 'outcome']
    assert any(f'1:{kind}' in r for r in roles), roles
    # every replan names its outcome in the bag; the first plans from the USV's own state
    assert outcomes and set(outcomes) <= set(OUTCOMES) and outcomes[0] == 'nominal', outcomes

@pytest.mark.slow
@pytest.mark.dds
def test_demo_outcome_is_the_same_as_fast_as_possible_and_at_100x(tmp_path, ros_env):
    """usv_demo's default pace (as fast as the loop goes) and --real-time-factor 100 give the
    same run: in lockstep each plan takes effect at the sim time it was planned for, so the
    pace changes nothing but the wall time (same travel time, same events and figures)."""
    runs = {}
    for name, extra in (('fast', []), ('100x', ['--real-time-factor', '100'])):
        out = tmp_path / name
        proc = subprocess.run([sys.executable, '-m', 'usv_tools.demo', '--scenario',
                               str(SCENARIO), '--out', str(out),
                               '--iterations', '20', *extra],
                              env=ros_env, capture_output=True, text=True, timeout=600)
        assert (out / 'summary.json').exists(), proc.stderr[-3000:]
        runs[name] = json.loads((out / 'summary.json').read_text())
    fast, paced = runs['fast'], runs['100x']
    assert fast['reached_goal'] and fast['lockstep']['timeouts'] == 0, fast
    assert paced['lockstep']['timeouts'] == 0, paced
    for key in ('reached_goal', 'travel_time_s', 'events', 'collisions', 'groundings',
                'margin_intrusions', 'red_zone_entries', 'distance_m', 'energy_J',
                'sum_PiCi', 'cpa', 'replans', 'first_plan_s', 'safe'):
        assert fast[key] == paced[key], (key, fast[key], paced[key])
    # the sim time the pace would take at 100x is a floor for that run, not for the fast one
    assert paced['wall_time_s'] > fast['travel_time_s'] / 100.0
