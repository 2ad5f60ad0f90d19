"""simulator_node as a real process over DDS (per-run ROS_DOMAIN_ID from conftest), no mocks.

The node runs as ``python -m usv_sim.node --ros-args -p ...``; this process subscribes and
publishes with its own rclpy node in a private context. Waits are generous and nothing
asserts on timing.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from usv_interfaces_py import convert as cv
from usv_interfaces_py import topics
from usv_interfaces_py.scenario import load_scenario

pytestmark = pytest.mark.dds  # the node as a process, over DDS

ROOT = Path(__file__).resolve().parent.parent
WS1 = ROOT / 'config' / 'workspace1.yaml'
VESSEL_PARAMS = ROOT / 'config' / 'cybership2.yaml'
TIMEOUT_S = 30.0
PUBLISH_RATE = 10.0  # [Hz sim] passed to the node where the hold's clock step matters
HOLD_T = 1.0 / PUBLISH_RATE  # [s sim] the clock stands here while it holds for a plan
SUMMARY_KEYS = {'reached_goal', 'travel_time_s', 'distance_m', 'energy_J', 'sum_PiCi',
                'delta_teta', 'stop_time_s', 'red_zone_entries', 'static_contacts',
                'min_distance_m', 'collisions', 'groundings', 'margin_intrusions',
                'red_zone_time_s', 'cpa', 'events', 'safe'}
PUBLISHED = {topics.CLOCK, topics.ODOM, topics.TRACKS, topics.STATIC, topics.POWER,
             topics.DIAGNOSTICS, topics.SCENE}


# --- helpers -----------------------------------------------------------------------------
class SimProcess:
    """``python -m usv_sim.node`` with ``-p name:=value`` for each keyword; logs in tmp."""

    def __init__(self, tmp_path: Path, env: dict[str, str], **params):
        self.log = tmp_path / f'sim_{time.monotonic_ns()}.log'
        args = []
        for k, v in params.items():
            args += ['-p', f'{k}:={_ros_value(v)}']
        self._log_file = self.log.open('w')
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'usv_sim.node', '--ros-args', *args], cwd=ROOT, env=env,
            stdout=self._log_file, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait(self, timeout: float = TIMEOUT_S) -> int:
        return self.proc.wait(timeout=timeout)

    def output(self) -> str:
        self._log_file.flush()
        return self.log.read_text()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._log_file.close()


def _ros_value(v) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    return str(v)


@pytest.fixture
def start_sim(tmp_path, ros_env):
    procs: list[SimProcess] = []

    def start(**params) -> SimProcess:
        p = SimProcess(tmp_path, ros_env, **params)
        procs.append(p)
        return p

    yield start
    for p in procs:
        p.close()


class Listener:
    """A test node keeping the latest (and all) messages of the simulator's topics."""

    def __init__(self, context, name='sim_test_listener'):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import PointCloud2
        from std_msgs.msg import Float64MultiArray
        from visualization_msgs.msg import MarkerArray

        self.node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.msgs: dict[str, list] = {t: [] for t in PUBLISHED}
        for topic, cls in ((topics.CLOCK, Clock), (topics.ODOM, Odometry),
                           (topics.TRACKS, PointCloud2), (topics.STATIC, PointCloud2),
                           (topics.POWER, Float64MultiArray),
                           (topics.DIAGNOSTICS, DiagnosticArray),
                           (topics.SCENE, MarkerArray)):
            self.node.create_subscription(cls, topic, self.msgs[topic].append,
                                          topics.qos_for(topic))
        self.plan_pub = self.node.create_publisher(PathMsg, topics.PLAN,
                                                   topics.qos_for(topics.PLAN))

    def spin_until(self, predicate, timeout=TIMEOUT_S) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def latest(self, topic):
        return self.msgs[topic][-1] if self.msgs[topic] else None

    def sim_time(self) -> float:
        clock = self.latest(topics.CLOCK)
        return -1.0 if clock is None else cv.stamp_to_sec(clock.clock)

    def odom(self) -> np.ndarray:
        return cv.odom_to_array(self.latest(topics.ODOM))

    def diagnostics(self) -> dict[str, str]:
        arr = self.latest(topics.DIAGNOSTICS)
        return {kv.key: kv.value for kv in arr.status[0].values}

    def publish_plan(self, rows) -> None:
        self.plan_pub.publish(cv.array_to_path(np.asarray(rows, dtype=float)))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def listener(rclpy_context):
    lst = Listener(rclpy_context)
    yield lst
    lst.close()


def straight_plan(t0: float, start, goal, speed: float = 5.0, n: int = 10) -> np.ndarray:
    """Rows (t, x, y, heading, speed) on the straight line start -> goal at ``speed``."""
    (x0, y0), (x1, y1) = start, goal
    d = math.hypot(x1 - x0, y1 - y0)
    f = np.linspace(0.0, 1.0, n)
    heading = math.atan2(y1 - y0, x1 - x0)
    return np.column_stack([t0 + f * d / speed, x0 + f * (x1 - x0), y0 + f * (y1 - y0),
                            np.full(n, heading), np.full(n, speed)])


def decoded_topics(bag_dir: Path) -> dict[str, list]:
    """Every message of the bag, decoded by mcap-ros2-support (independent of rosbags)."""
    (path,) = bag_dir.glob('*.mcap')
    out: dict[str, list] = {}
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


# --- tests -------------------------------------------------------------------------------
def test_publishes_clock_start_pose_static_and_tracks(start_sim, listener):
    """Readiness (SPEC §7): without a plan the node publishes everything but holds: the
    clock moves one publish period on and stands there, the USV at its start state; the
    first plan makes the clock run."""
    scenario = load_scenario(WS1)
    sim = start_sim(scenario=str(WS1), real_time_factor=50.0, publish_rate=PUBLISH_RATE,
                    wait_for_plan=1000.0)
    # every topic but the scene, which is published at t = 0 and then every scene_period of
    # sim time: a subscriber matched after t = 0 has no scene before the held clock runs on
    # (the bag holds it: test_scene_markers_in_the_bag_match_the_scenario)
    held = PUBLISHED - {topics.SCENE}
    assert listener.spin_until(lambda: all(listener.msgs[t] for t in held)), sim.output()
    assert listener.spin_until(lambda: listener.sim_time() >= HOLD_T - 1e-9), sim.output()
    # it stands at one publish period, re-publishing (at 50x a running clock would be
    # hundreds of seconds on by the time ten more /clock messages have come)
    n_clock = len(listener.msgs[topics.CLOCK])
    assert listener.spin_until(lambda: len(listener.msgs[topics.CLOCK]) >= n_clock + 10), \
        sim.output()
    clock = [cv.stamp_to_sec(m.clock) for m in listener.msgs[topics.CLOCK]]
    assert max(clock) == pytest.approx(HOLD_T, abs=1e-9) and clock == sorted(clock)
    assert listener.sim_time() == pytest.approx(HOLD_T, abs=1e-9)
    assert all(cv.stamp_to_sec(m.header.stamp) <= HOLD_T + 1e-9
               for m in listener.msgs[topics.ODOM])

    x, y, yaw, u, v, r = listener.odom()
    sx, sy, syaw, su = scenario.start
    assert (x, y) == pytest.approx((sx, sy), abs=1e-6)  # held at the start until a plan
    assert yaw == pytest.approx(syaw, abs=1e-6)
    assert u == pytest.approx(su, abs=1e-6)
    odom = listener.latest(topics.ODOM)
    assert (odom.header.frame_id, odom.child_frame_id) == (topics.MAP_FRAME, topics.BASE_FRAME)
    # stamps are sim time: the odom stamp is not ahead of the clock
    assert cv.stamp_to_sec(odom.header.stamp) <= listener.sim_time() + 1e-9

    static = cv.cloud_to_static(listener.msgs[topics.STATIC][0])
    np.testing.assert_allclose(static, scenario.static_obstacles, rtol=1e-6)

    tracks = cv.cloud_to_tracks(listener.latest(topics.TRACKS))
    assert tracks.shape == (len(scenario.vessels), 7)
    assert sorted(tracks[:, 6].astype(int)) == sorted(v.id for v in scenario.vessels)
    sizes = {v.id: (v.length, v.beam) for v in scenario.vessels}
    for row in tracks:
        assert tuple(row[4:6]) == pytest.approx(sizes[int(row[6])])

    power, energy = cv.msg_to_power(listener.latest(topics.POWER))
    assert math.isfinite(power) and energy == 0.0  # holding: no energy used yet
    diag = listener.diagnostics()
    assert {'sim_time_s', 'energy_J', 'sum_PiCi', 'goal_distance_m', 'collisions',
            'groundings', 'margin_intrusions'} <= diag.keys()
    assert {f'zone_vessel_{v.id}' for v in scenario.vessels} <= diag.keys()
    assert float(diag['goal_distance_m']) == pytest.approx(
        math.dist(scenario.start[:2], scenario.goal), rel=1e-6)
    assert diag['plan'] == 'holding for the first plan'
    assert (int(diag['collisions']), int(diag['groundings'])) == (0, 0)
    assert sim.alive()

    # the first plan makes the clock run
    listener.publish_plan(straight_plan(listener.sim_time(), scenario.start[:2],
                                        scenario.goal))
    assert listener.spin_until(lambda: listener.sim_time() > HOLD_T + 5.0), sim.output()
    assert listener.spin_until(lambda: listener.diagnostics()['plan'] == 'following'), \
        sim.output()
    assert listener.diagnostics()['plans_received'] == '1'
    assert sim.alive()


def test_late_static_subscriber_gets_transient_local_obstacles(start_sim, rclpy_context):
    scenario = load_scenario(WS1)
    first = Listener(rclpy_context, 'sim_test_first')
    try:
        start_sim(scenario=str(WS1), real_time_factor=50.0)
        assert first.spin_until(lambda: len(first.msgs[topics.CLOCK]) > 20)
    finally:
        first.close()
    late = Listener(rclpy_context, 'sim_test_late')  # joins after the single publication
    try:
        assert late.spin_until(lambda: late.msgs[topics.STATIC])
        np.testing.assert_allclose(cv.cloud_to_static(late.msgs[topics.STATIC][0]),
                                   scenario.static_obstacles, rtol=1e-6)
    finally:
        late.close()


def test_follows_a_straight_plan_and_survives_a_nan_plan(start_sim, listener):
    scenario = load_scenario(WS1)
    start, goal = scenario.start[:2], scenario.goal
    sim = start_sim(scenario=str(WS1), real_time_factor=50.0, publish_rate=PUBLISH_RATE,
                    wait_for_plan=1000.0)
    # held for the first plan: the clock stands one publish period on
    assert listener.spin_until(lambda: listener.msgs[topics.ODOM]
                               and listener.sim_time() >= HOLD_T - 1e-9), sim.output()
    # pose stamps are absolute sim time: plan from now
    listener.publish_plan(straight_plan(listener.sim_time(), start, goal))
    d0 = math.dist(start, goal)

    def goal_distance() -> float:
        return math.dist(listener.odom()[:2], goal)

    assert listener.spin_until(lambda: goal_distance() < d0 - 1500.0), sim.output()
    x, y = listener.odom()[:2]
    assert x > start[0] + 1000.0
    assert abs(y - start[1]) < 30.0  # along the line y = 5000 (LOS cross-track bounded)

    bad = straight_plan(listener.sim_time(), (x, y), goal)
    bad[3, 1] = math.nan
    listener.publish_plan(bad)
    assert listener.spin_until(
        lambda: int(listener.diagnostics().get('plans_rejected', 0)) >= 1), sim.output()
    diag = listener.diagnostics()
    assert 'pose 3 x' in diag['last_plan_rejection'] and 'finite' in diag['last_plan_rejection']
    # the node lives on and keeps following the last good plan
    d1 = goal_distance()
    assert listener.spin_until(lambda: goal_distance() < d1 - 500.0), sim.output()
    assert sim.alive()
    assert 'plan refused' in sim.output()


def test_latched_plan_published_before_start_reaches_the_goal(start_sim, listener, tmp_path):
    """Open water at ship scale (SPEC §6: 100 m cells for the 88 m ship): a /plan published
    before the node starts (transient local) takes the USV to the goal; the node exits 0 with
    end_reason 'goal', judged safe (the one vessel passes 4.5 km off the line)."""
    scenario_file = tmp_path / 'open_water.yaml'
    scenario_file.write_text(yaml.safe_dump({
        'name': 'open_water',
        'bounds': {'x_min': 0, 'x_max': 10000, 'y_min': 0, 'y_max': 10000},
        'grid_resolution': 100.0, 'start': {'x': 500.0, 'y': 5000.0, 'heading_deg': 0.0,
                                            'speed': 5.0},
        'goal': {'x': 6500.0, 'y': 5000.0}, 'vessel_params': str(VESSEL_PARAMS),
        'vessels': [{'id': 7, 'x': 5000.0, 'y': 9500.0, 'heading_deg': 180.0, 'speed': 2.0,
                     'length': 200.0, 'beam': 33.0}]}))
    listener.publish_plan(straight_plan(0.0, (500.0, 5000.0), (6500.0, 5000.0)))
    summary = tmp_path / 'out' / 'summary.json'
    # as fast as possible, DDS discovery takes many sim seconds: hold until the plan is in
    sim = start_sim(scenario=str(scenario_file), real_time_factor=0.0, time_limit=6000.0,
                    wait_for_plan=2000.0, summary_path=str(summary))
    assert sim.wait(timeout=150) == 0, sim.output()
    data = json.loads(summary.read_text())
    assert data['end_reason'] == 'goal' and data['reached_goal'] is True
    assert 600.0 < data['travel_time_s'] - data['first_plan_s'] < 3000.0  # 6 km at ~5 m/s
    assert data['min_distance_m'].keys() == {'7'}
    assert data['safe'] is True
    assert (data['collisions'], data['groundings'], data['margin_intrusions']) == (0, 0, 0)


def test_bad_parameter_exits_2_with_one_line(start_sim):
    sim = start_sim(dt=-1.0)
    assert sim.wait() == 2
    lines = sim.output().strip().splitlines()
    assert len(lines) == 1, lines
    assert 'dt' in lines[0] and '-1' in lines[0] and 'Traceback' not in lines[0]


@pytest.mark.parametrize('params, words', [
    ({'publish_rate': 100.0}, ['publish_rate', '100']),  # > 1/dt
    ({'real_time_factor': 'fast'}, ['real_time_factor', 'fast', 'double']),
    ({'seed': -3}, ['seed', '-3']),
])
def test_other_bad_parameters_exit_2(start_sim, params, words):
    sim = start_sim(**params)
    assert sim.wait() == 2
    lines = sim.output().strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), lines


def test_unknown_parameter_and_unreadable_params_file_exit_2_with_one_line(start_sim,
                                                                          tmp_path, ros_env):
    sim = start_sim(real_time_factr=3.0)
    assert sim.wait() == 2
    lines = sim.output().strip().splitlines()
    assert len(lines) == 1 and "unknown parameter of simulator_node; did you mean " \
        "'real_time_factor'?" in lines[0], lines
    garbage = tmp_path / 'garbage.yaml'
    garbage.write_text('simulator_node: [unclosed\n')
    for path, words in ((tmp_path / 'missing.yaml', 'cannot be read'),
                        (garbage, 'is not YAML')):
        proc = subprocess.run([sys.executable, '-m', 'usv_sim.node', '--ros-args',
                               '--params-file', str(path)], cwd=ROOT, env=ros_env,
                              capture_output=True, text=True, timeout=TIMEOUT_S)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert str(path) in lines[0] and words in lines[0], lines


def test_bad_scenario_exits_2_naming_file_and_field(start_sim, tmp_path):
    data = yaml.safe_load(WS1.read_text())
    data['grid_resolution'] = -5.0
    bad = tmp_path / 'bad_scenario.yaml'
    bad.write_text(yaml.safe_dump(data))
    sim = start_sim(scenario=str(bad))
    assert sim.wait() == 2
    lines = sim.output().strip().splitlines()
    assert len(lines) == 1, lines
    assert str(bad) in lines[0] and 'grid_resolution' in lines[0]


def test_grid_the_vessel_cannot_fly_exits_2_naming_resolution_and_turning_radius(start_sim,
                                                                                  tmp_path):
    """SPEC §6: 10 m cells (the old 1 km worlds) for the 88 m CyberShip II at 1:70 are
    refused at startup with one line."""
    from usv_interfaces_py.vessel import load_vessel_params
    from usv_sim.manoeuvring import steady_turn_radius

    small = tmp_path / 'small_grid.yaml'
    small.write_text(yaml.safe_dump({
        'name': 'small_grid', 'bounds': {'x_min': 0, 'x_max': 1000, 'y_min': 0, 'y_max': 1000},
        'grid_resolution': 10.0, 'start': {'x': 50.0, 'y': 500.0, 'heading_deg': 0.0,
                                           'speed': 5.0},
        'goal': {'x': 650.0, 'y': 500.0}, 'vessel_params': str(VESSEL_PARAMS),
        'vessels': [{'id': 7, 'x': 500.0, 'y': 950.0, 'heading_deg': 180.0, 'speed': 2.0,
                     'length': 40.0, 'beam': 8.0}]}))
    sim = start_sim(scenario=str(small))
    assert sim.wait() == 2
    lines = sim.output().strip().splitlines()
    assert len(lines) == 1, lines
    radius = steady_turn_radius(load_vessel_params(VESSEL_PARAMS), 5.0)
    assert str(small) in lines[0] and 'grid_resolution 10 m' in lines[0]
    assert f'turns on {radius:.1f} m' in lines[0] and 'Traceback' not in lines[0]


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_record_is_complete_after_signal(start_sim, listener, tmp_path, sig):
    scenario = load_scenario(WS1)
    bag_dir = tmp_path / 'bag'
    sim = start_sim(scenario=str(WS1), real_time_factor=50.0, publish_rate=PUBLISH_RATE,
                    record=str(bag_dir))
    # held (default wait_for_plan) one publish period on until the plan
    assert listener.spin_until(lambda: listener.msgs[topics.ODOM]
                               and listener.sim_time() >= HOLD_T - 1e-9), sim.output()
    listener.publish_plan(straight_plan(listener.sim_time(), scenario.start[:2], scenario.goal))
    assert listener.spin_until(lambda: listener.diagnostics().get('plans_received') == '1'
                               if listener.msgs[topics.DIAGNOSTICS] else False), sim.output()
    assert listener.spin_until(lambda: listener.sim_time() > HOLD_T + 3.0), sim.output()
    assert sim.alive()
    sim.proc.send_signal(sig)
    assert sim.wait() == 0, sim.output()

    msgs = decoded_topics(bag_dir)
    assert set(msgs) == PUBLISHED | {topics.PLAN}
    assert len(msgs[topics.STATIC]) == 1 and len(msgs[topics.PLAN]) == 1
    clock = [cv.stamp_to_sec(m.clock) for _, m in msgs[topics.CLOCK]]
    # /clock goes out at the publish rate, not every 0.05 s step: > 3 s of running clock
    # at 10 Hz, and no gap wider than one publish period once it runs
    assert len(clock) > 30 and clock == sorted(clock)
    running = np.diff([c for c in clock if c > HOLD_T + 1e-9])
    assert len(running) > 25 and running.max() <= 1.0 / PUBLISH_RATE + 1e-6, running.max()
    # the plan came in while the clock stood at one publish period (the hold)
    assert msgs[topics.PLAN][0][0] == round(HOLD_T * 1e9)
    # bag log times are sim time: each odom's log time is its stamp
    for log_time, m in msgs[topics.ODOM]:
        assert log_time == cv.stamp_to_ns(m.header.stamp)
    plan_rows = cv.path_to_array(msgs[topics.PLAN][0][1])
    assert plan_rows[-1, 1:3] == pytest.approx(scenario.goal)
    meta = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap'
    assert info['message_count'] == sum(len(v) for v in msgs.values())
    summary = json.loads((bag_dir / 'summary.json').read_text())
    assert SUMMARY_KEYS <= summary.keys() and summary['end_reason'] == 'interrupted'
    assert summary['first_plan_s'] == pytest.approx(HOLD_T)


def test_wait_for_live_holds_the_clock_until_the_bridge_matched(start_sim, listener):
    """usv_demo --foxglove: the clock stays at t = 0 while the planner's side is matched but the
    live bridge is not (without it the hold ends a second after the match), and moves on once
    a bridge has matched every topic of the simulator's it serves: a bridge matched after
    the clock started lost the run's first 30-80 s of sim time."""
    from usv_tools.live import LiveBridge

    start_sim(scenario=str(WS1), real_time_factor=50.0, publish_rate=PUBLISH_RATE,
              wait_for_live=True)
    assert listener.spin_until(lambda: listener.msgs[topics.ODOM])
    t_matched = time.monotonic()
    # the planner's inputs matched: without wait_for_live the clock would move on after 1 s
    listener.spin_until(lambda: listener.sim_time() > 0.0 or time.monotonic() > t_matched + 4.0)
    assert listener.sim_time() == 0.0
    with LiveBridge(port=0) as bridge:
        assert listener.spin_until(lambda: listener.sim_time() >= HOLD_T - 1e-9)
        # it has been served from t = 0 on
        assert bridge.counts[topics.ODOM] >= 1


def test_time_limit_exits_0_with_summary(start_sim, tmp_path):
    bag_dir = tmp_path / 'run'
    # no plan and no wait for one: the clock runs from the start (the USV brakes)
    sim = start_sim(scenario=str(WS1), real_time_factor=0.0, time_limit=20.0,
                    record=str(bag_dir), tracker_sigma_pos=2.0, seed=3, wait_for_plan=0.0)
    assert sim.wait() == 0, sim.output()
    summary = json.loads((bag_dir / 'summary.json').read_text())
    assert SUMMARY_KEYS <= summary.keys()
    assert summary['end_reason'] == 'time_limit' and summary['reached_goal'] is False
    assert summary['sim_time_s'] == pytest.approx(20.0) and summary['first_plan_s'] is None
    assert set(summary['min_distance_m']) == {'1', '2', '3', '4'}
    msgs = decoded_topics(bag_dir)
    assert PUBLISHED <= set(msgs)
    last_clock = cv.stamp_to_sec(msgs[topics.CLOCK][-1][1].clock)
    assert last_clock == pytest.approx(20.0)
    assert len(msgs[topics.ODOM]) == pytest.approx(201, abs=1)  # 10 Hz over 20 s, plus t=0


def test_without_exit_on_finish_writes_summary_and_keeps_running(start_sim, listener,
                                                                  tmp_path):
    summary = tmp_path / 'summary.json'
    # `dt:=1`-style integers are accepted for double parameters
    # no plan: wait_for_plan 0 so that the clock runs to time_limit
    sim = start_sim(scenario=str(WS1), real_time_factor=50.0, time_limit=5,
                    exit_on_finish=False, summary_path=str(summary), wait_for_plan=0.0)
    deadline = time.monotonic() + TIMEOUT_S
    while not summary.exists() and time.monotonic() < deadline and sim.alive():
        time.sleep(0.1)
    assert summary.exists(), sim.output()
    assert listener.spin_until(lambda: listener.sim_time() > 10.0), sim.output()
    assert sim.alive()
    sim.proc.send_signal(signal.SIGTERM)
    assert sim.wait() == 0, sim.output()
    data = json.loads(summary.read_text())
    assert data['end_reason'] == 'time_limit' and data['sim_time_s'] == pytest.approx(5.0)


def test_unwritable_outputs_and_binary_files_exit_2_before_the_run(start_sim, tmp_path,
                                                                   ros_env):
    """Issue #20: record/summary_path checked at start (not after the run), binary params
    and scenario files: one line naming the parameter or file, exit 2."""
    a_file = tmp_path / 'a_file'
    a_file.write_text('x')
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(bytes(range(256)))
    for params, words in (({'record': '/proc/usv_bag'}, ['record', '/proc/usv_bag']),
                          ({'record': str(a_file / 'bag')}, ['record', 'is a file']),
                          ({'summary_path': str(tmp_path)}, ['summary_path', 'is a directory']),
                          ({'summary_path': '/proc/summary.json'}, ['summary_path',
                                                                    'cannot be created']),
                          ({'scenario': str(binary)}, [str(binary), 'not a text (UTF-8) file'])):
        sim = start_sim(**params)
        assert sim.wait() == 2, (params, sim.output())
        lines = sim.output().strip().splitlines()
        assert len(lines) == 1 and all(w in lines[0] for w in words), (params, lines)
    proc = subprocess.run([sys.executable, '-m', 'usv_sim.node', '--ros-args', '--params-file',
                           str(binary)], cwd=ROOT, env=ros_env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert str(binary) in lines[0] and 'not a text (UTF-8) file' in lines[0], lines
    assert not list(tmp_path.glob('*.tmp'))  # no stray file beside a summary path


def test_scene_markers_in_the_bag_match_the_scenario(start_sim, listener, tmp_path):
    """/scene/markers (issue #21 item 2), read back from the simulator's bag by
    mcap-ros2-support: every island with its margin at the scenario's position and radius,
    the USV's hull where /usv/odom puts it, every vessel's hull and its three zones, the
    plan in force and the flown track."""
    from usv_interfaces_py.domain import domain_axes, domain_outline

    scenario = load_scenario(WS1)
    bag_dir = tmp_path / 'bag'
    sim = start_sim(scenario=str(WS1), real_time_factor=0.0, time_limit=60.0,
                    record=str(bag_dir), scene_period=10.0)
    assert listener.spin_until(lambda: bool(listener.msgs[topics.ODOM])), sim.output()
    plan = straight_plan(listener.sim_time(), scenario.start[:2], scenario.goal)
    listener.publish_plan(plan)
    assert sim.wait(timeout=120) == 0, sim.output()
    msgs = decoded_topics(bag_dir)
    scenes = msgs[topics.SCENE]
    # every 10 s of sim time over 60 s (at t = 0 and at the end too)
    assert len(scenes) >= 7
    odom = {log_time: m for log_time, m in msgs[topics.ODOM]}
    isl = np.asarray(scenario.static_obstacles)
    sd = scenario.ship_domain.usv_safety_distance
    n_vessels = len(scenario.vessels)
    for log_time, scene in scenes:
        by_ns: dict[str, list] = {}
        for m in scene.markers:
            assert m.header.frame_id == 'map'
            by_ns.setdefault(m.ns, []).append(m)
        islands = by_ns['scene/islands']
        assert len(islands) == len(isl)
        for m, (x, y, r) in zip(islands, isl):
            assert (m.pose.position.x, m.pose.position.y) == pytest.approx((x, y))
            assert m.scale.x == pytest.approx(2 * r)
        for m, (x, y, r) in zip(by_ns['scene/island_margins'], isl):
            pts = np.array([(p.x, p.y) for p in m.points])
            assert np.hypot(pts[:, 0] - x, pts[:, 1] - y) == pytest.approx(r + sd)
        assert len(by_ns['scene/vessels']) == n_vessels
        assert sorted(m.text for m in by_ns['scene/vessel_labels']) == \
            sorted(f'V{v.id}' for v in scenario.vessels)
        for zone in ('red', 'blue', 'green'):
            assert len(by_ns[f'scene/domain/{zone}']) == n_vessels
        # the red zone of each vessel is the one domain geometry at its hull's pose
        for hull, red in zip(by_ns['scene/vessels'], by_ns['scene/domain/red']):
            yaw = 2 * math.atan2(hull.pose.orientation.z, hull.pose.orientation.w)
            v = next(v for v in scenario.vessels
                     if (v.length, v.beam) == pytest.approx((hull.scale.x, hull.scale.y)))
            axes = domain_axes(v.speed, v.length, v.beam, scenario.ship_domain)
            ref = domain_outline(hull.pose.position.x, hull.pose.position.y, yaw, axes, 1.0,
                                 n_points=len(red.points) - 1)
            got = np.array([(p.x, p.y) for p in red.points])
            assert got == pytest.approx(ref, abs=1e-6)
        (usv,) = by_ns['scene/usv']
        if log_time in odom:
            pose = cv.odom_to_array(odom[log_time])
            assert (usv.pose.position.x, usv.pose.position.y) == pytest.approx(pose[:2])
    last = {m.ns: m for m in scenes[-1][1].markers}
    plan_pts = np.array([(p.x, p.y) for p in last['scene/plan'].points])
    assert plan_pts[-1] == pytest.approx(scenario.goal)
    track = np.array([(p.x, p.y) for p in last['scene/track'].points])
    assert len(track) >= 5 and track[0] == pytest.approx(scenario.start[:2])
    assert np.all(np.diff(track[:, 0]) > 0)  # it flew east along the plan


def test_lockstep_counts_only_its_own_runs_reports_and_validated_plans(ros_env):
    """Issue #20: an orphaned planner on the same domain released another run's holds (any
    status named like the planner's counted, and a plan's stamp counted before the plan was
    validated). With ``run_id`` only reports carrying it count; a refused plan's stamp is
    not a valid plan's."""
    import os

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Path as PathMsg
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from usv_interfaces_py import topics as T
    from usv_interfaces_py.convert import array_to_path, make_diagnostic_array, sec_to_stamp
    from usv_sim.node import SimulatorNode, build_simulation

    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION'):
        os.environ[key] = ros_env[key]
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '-p', 'run_id:=ws1:20260101T000000Z:42',
                                      '-p', f'scenario:={WS1}'])
    try:
        sim_node = SimulatorNode(context=context)
        sim_node.setup(build_simulation(sim_node.config))
        pub_node = rclpy.create_node('orphan', context=context)
        diag = pub_node.create_publisher(DiagnosticArray, T.DIAGNOSTICS, 10)
        plan = pub_node.create_publisher(PathMsg, T.PLAN, T.qos_for(T.PLAN))
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(sim_node)
        ex.add_node(pub_node)

        def report(k, run_id):
            values = {'replan_index': k, 'published': True, 'plan_start_s': 30.0}
            if run_id is not None:
                values[T.RUN_ID_KEY] = run_id
            return make_diagnostic_array(name=T.PLANNER_STATUS, level='OK', message='',
                                         values=values, stamp=sec_to_stamp(30.0))

        end = time.monotonic() + 60.0
        while diag.get_subscription_count() < 1 or plan.get_subscription_count() < 1:
            assert time.monotonic() < end
            ex.spin_once(timeout_sec=0.05)
        diag.publish(report(9, 'ws1:20260101T000000Z:7'))  # an orphan of another run
        diag.publish(report(8, None))  # a planner without a run id
        diag.publish(report(5, 'ws1:20260101T000000Z:42'))
        # a plan the simulator refuses (not in map), stamped as the report says
        rows = np.array([[30.0, 0.0, 0.0, 0.0, 5.0], [60.0, 150.0, 0.0, 0.0, 5.0]])
        plan.publish(array_to_path(rows, stamp=sec_to_stamp(30.0), frame_id='odom'))
        while sim_node._report[0] != 5 or sim_node._plans_received < 1:
            assert time.monotonic() < end, sim_node._report
            ex.spin_once(timeout_sec=0.05)
        assert sim_node._report == (5, True, 30.0)  # 9 and 8 did not count
        assert sim_node._plans_rejected == 1
        assert sim_node._last_plan_stamp == -math.inf  # the refused plan is no valid plan
        assert sim_node._refused_plan_stamp == 30.0
    finally:
        rclpy.try_shutdown(context=context)


def test_a_plan_in_ends_the_wait_for_subscribers(start_sim, rclpy_context, tmp_path):
    """Issue #20: with nothing subscribed to /obstacles/tracks the simulator held its clock
    for wait_for_plan (600 s wall) even after a valid plan had arrived. A plan in ends the
    wait: the run goes to its time limit at once (the guard is half wait_for_plan)."""
    import rclpy
    from nav_msgs.msg import Path as PathMsg

    node = rclpy.create_node('plan_only', context=rclpy_context)  # publishes /plan only
    pub = node.create_publisher(PathMsg, topics.PLAN, topics.qos_for(topics.PLAN))
    sc = load_scenario(WS1)
    pub.publish(cv.array_to_path(straight_plan(0.0, sc.start[:2], sc.goal)))
    summary = tmp_path / 'summary.json'
    sim = start_sim(scenario=str(WS1), real_time_factor=0.0, time_limit=30.0,
                    wait_for_plan=600.0, summary_path=str(summary))
    try:
        assert sim.wait(timeout=300.0) == 0, sim.output()
    finally:
        node.destroy_node()
    data = json.loads(summary.read_text())
    assert data['first_plan_s'] is not None and data['sim_time_s'] >= 30.0 - 1e-6, data
