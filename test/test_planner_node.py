"""planner_node over DDS: a real node subprocess driven by scripted odometry and tracks.

One planner process runs a scripted session (module fixture); the tests check what it
published and recorded. Timeouts only guard against hangs; no test asserts on timing.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usv_planner.grid import are_neighbours, nearest_direction
from usv_interfaces_py.scenario import SPEED_MODES, load_scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'test' / 'data' / 'headon.yaml'
START = [200.0, 1500.0, 0.0, 5.0, 0.0, 0.0]  # headon.yaml's start, held by the script
GOAL_XY = (2800.0, 1500.0)  # headon.yaml's goal, a grid point
IN_MARGIN = (1400.0, 1900.0)  # outside island 0's R + SD (300 m), inside the planner's margin
GOAL_IN_ISLAND = (1100.0, 2000.0)  # island 0's centre
PERIOD = 1.0
STEP = 0.2
HANG_S = 60.0  # guard against a hung session, not a performance requirement


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Session:
    """Publishes /clock, odometry, tracks, static obstacles and goals; collects outputs."""

    def __init__(self, context, scenario) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry, Path as PathMsg
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import PointCloud2
        from visualization_msgs.msg import MarkerArray

        from usv_interfaces_py import topics as T

        self.scenario = scenario
        self.node = rclpy.create_node('planner_test_driver', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        n = self.node
        self.pub = {
            T.CLOCK: n.create_publisher(Clock, T.CLOCK, T.qos_for(T.CLOCK)),
            T.ODOM: n.create_publisher(Odometry, T.ODOM, T.qos_for(T.ODOM)),
            T.TRACKS: n.create_publisher(PointCloud2, T.TRACKS, T.qos_for(T.TRACKS)),
            T.STATIC: n.create_publisher(PointCloud2, T.STATIC, T.qos_for(T.STATIC)),
            T.GOAL: n.create_publisher(PoseStamped, T.GOAL, T.qos_for(T.GOAL)),
        }
        self.plans: list = []
        self.diags: list = []
        self.markers: list = []
        plan_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
        n.create_subscription(PathMsg, T.PLAN, self.plans.append, plan_qos)
        n.create_subscription(DiagnosticArray, T.DIAGNOSTICS, self.diags.append, 100)
        n.create_subscription(MarkerArray, T.MARKERS, self.markers.append, 100)
        self.t = 0.0

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_for_subscribers(self, *topics: str) -> None:
        end = time.monotonic() + HANG_S
        while not all(self.pub[t].get_subscription_count() > 0 for t in topics):
            assert time.monotonic() < end, f'planner never subscribed to {topics}'
            self.spin(0.05)

    def tracks(self, t: float) -> np.ndarray:
        rows = []
        for v in self.scenario.vessels:
            vx, vy = v.speed * math.cos(v.heading), v.speed * math.sin(v.heading)
            rows.append([v.x + vx * t, v.y + vy * t, vx, vy, v.length, v.beam, v.id])
        return np.array(rows).reshape(-1, 7)

    def step(self, *, state=None, tracks=None) -> None:
        from rosgraph_msgs.msg import Clock

        from usv_interfaces_py.convert import array_to_odom, sec_to_stamp, tracks_to_cloud
        from usv_interfaces_py import topics as T

        self.t = round(self.t + STEP, 6)
        stamp = sec_to_stamp(self.t)
        self.pub[T.CLOCK].publish(Clock(clock=stamp))
        state = START if state is None else state
        self.pub[T.ODOM].publish(array_to_odom(state, stamp))
        self.pub[T.TRACKS].publish(tracks_to_cloud(self.tracks(self.t) if tracks is None
                                                   else tracks, stamp))
        self.spin(0.02)

    def publish_goal(self, x: float, y: float) -> None:
        from usv_interfaces_py.convert import goal_to_pose_stamped, sec_to_stamp
        from usv_interfaces_py.topics import GOAL

        self.pub[GOAL].publish(goal_to_pose_stamped(x, y, sec_to_stamp(self.t + 0.1)))
        self.spin(0.1)

    def publish_static(self) -> None:
        from usv_interfaces_py.convert import static_to_cloud, sec_to_stamp
        from usv_interfaces_py.topics import STATIC

        self.pub[STATIC].publish(static_to_cloud(self.scenario.static_obstacles,
                                                 sec_to_stamp(0.0)))

    def diag_for(self, k: int):
        for d in self.diags:
            values = {kv.key: kv.value for kv in d.status[0].values}
            if values.get('replan_index') == str(k):
                return d.status[0], values
        return None

    def run_until_replan(self, k: int, **step_kwargs) -> tuple:
        """Step sim time until the planner has reported replan ``k`` (at ``k * PERIOD``)."""
        end = time.monotonic() + HANG_S
        while self.diag_for(k) is None:
            assert time.monotonic() < end, f'no diagnostics for replan {k}'
            if self.t < (k + 1) * PERIOD:
                self.step(**step_kwargs)
            else:
                self.spin(0.05)
        return self.diag_for(k)


@pytest.fixture(scope='module')
def session(ros_env, tmp_path_factory):
    import rclpy
    from rclpy.context import Context

    import os
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION'):
        os.environ[key] = ros_env[key]
    bag = tmp_path_factory.mktemp('planner') / 'bag'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'usv_planner.node', '--ros-args', '-p', 'use_sim_time:=true',
         '-p', f'scenario:={SCENARIO}', '-p', 'iterations:=15', '-p', f'replan_period:={PERIOD}',
         '-p', 'seed:=1', '-p', f'record:={bag}',
         # the script holds the odometry still: every replan from it, grid paths published
         # (commitment and fillets are tested in test_flight.py and over DDS in
         # test_closed_loop.py)
         '-p', 'commit_horizon:=0.0', '-p', 'turn_radius:=0.0'],
        env=ros_env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = Context()
    rclpy.init(context=context)
    s = Session(context, load_scenario(SCENARIO))
    out = {'session': s, 'bag': bag, 'phases': {}}
    try:
        from usv_interfaces_py.topics import GOAL, ODOM, TRACKS
        s.wait_for_subscribers(ODOM, TRACKS, GOAL)
        s.spin(0.5)
        s.publish_static()
        # phase 0: no goal yet -> WARN (the first odometry is at 0.2 s: replan 1 is first)
        out['phases']['no_goal'] = s.run_until_replan(1)
        # phase 1: a goal -> plans
        s.publish_goal(*GOAL_XY)
        out['phases']['plan'] = [s.run_until_replan(k) for k in (2, 3)]
        # phase 2: NaN odometry -> ERROR, no plan
        nan_state = [math.nan, 1500.0, 0.0, 5.0, 0.0, 0.0]
        out['phases']['nan_odom'] = s.run_until_replan(4, state=nan_state)
        # phase 3: empty tracks -> a plan without vessels
        out['phases']['empty_tracks'] = s.run_until_replan(5, tracks=np.zeros((0, 7)))
        # phase 4: odometry inside island 0's safety margin -> an escape plan, WARN
        out['phases']['escape'] = s.run_until_replan(6, state=[*IN_MARGIN, 0.0, 5.0, 0.0, 0.0])
        # phase 5: goal inside a static obstacle -> ERROR
        s.publish_goal(*GOAL_IN_ISLAND)
        out['phases']['goal_in_obstacle'] = s.run_until_replan(7)
        s.spin(0.5)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out['stdout'], _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            out['stdout'], _ = proc.communicate()
        out['returncode'] = proc.returncode
        s.node.destroy_node()
        rclpy.try_shutdown(context=context)
    return out


def _plans_by_stamp(session) -> dict[float, np.ndarray]:
    from usv_interfaces_py.convert import path_to_array

    return {round(_stamp(p), 6): path_to_array(p) for p in session['session'].plans}


def test_no_goal_is_reported_not_planned(session):
    status, values = session['phases']['no_goal']
    assert status.level == bytes([1]) and 'waiting for a goal' in status.message
    assert round(float(values['plan_start_s']), 6) not in _plans_by_stamp(session)


def test_plan_appears_after_goal(session):
    plans = _plans_by_stamp(session)
    for status, values in session['phases']['plan']:
        assert status.level == bytes([0]), status.message
        assert values['feasible'] == 'True' and values['algorithm'] == 'acols_oc'
        assert float(values['runtime_s']) >= 0 and values['iterations'] == '15'
        for key in ('objective', 'energy_J', 'travel_time_s', 'sum_PiCi', 'delta_teta'):
            assert math.isfinite(float(values[key]))
        t = round(float(values['plan_start_s']), 6)
        assert t in plans
        path = plans[t]
        assert path[0, 0] == pytest.approx(t)
        assert math.hypot(path[-1, 1] - GOAL_XY[0], path[-1, 2] - GOAL_XY[1]) < 1e-6  # the goal itself


def test_plans_obey_turn_limit_and_speed_modes(session):
    plans = _plans_by_stamp(session)
    assert plans
    for path in plans.values():
        dirs = [nearest_direction(h) for h in path[:, 3]]
        assert all(are_neighbours(a, b) for a, b in zip(dirs, dirs[1:]))
        speeds = path[1:, 4]  # speed of each step from consecutive poses
        assert np.all(np.min(np.abs(speeds[:, None] - np.array(SPEED_MODES)), axis=1) < 1e-6)
        assert np.all(np.diff(path[:, 0]) > 0)


def test_plans_have_map_frame_and_markers(session):
    s = session['session']
    assert all(p.header.frame_id == 'map' for p in s.plans)
    namespaces = {m.ns for arr in s.markers for m in arr.markers}
    assert {'static_obstacles', 'predicted_tracks', 'ship_domain/red'} <= namespaces


def test_nan_odometry_is_an_error_without_plan(session):
    status, values = session['phases']['nan_odom']
    assert status.level == bytes([2])
    assert 'odometry is not finite' in status.message
    assert round(float(values['plan_start_s']), 6) not in _plans_by_stamp(session)


def test_empty_tracks_still_plan(session):
    status, values = session['phases']['empty_tracks']
    assert status.level == bytes([0]), status.message
    assert values['tracks'] == '0'
    assert round(float(values['plan_start_s']), 6) in _plans_by_stamp(session)


def test_inside_a_margin_gets_an_escape_plan(session):
    status, values = session['phases']['escape']
    assert status.level == bytes([1]), status.message
    assert (f'escape plan (USV position ({IN_MARGIN[0]:.1f}, {IN_MARGIN[1]:.1f}) is inside '
            'static obstacle 0') in status.message
    assert values['escape'] == 'True' and values['feasible'] == 'True'
    path = _plans_by_stamp(session)[round(float(values['plan_start_s']), 6)]
    assert path[0, 1:3].tolist() == list(IN_MARGIN)  # a grid point: the plan starts there
    assert math.hypot(path[-1, 1] - GOAL_XY[0], path[-1, 2] - GOAL_XY[1]) < 1e-6


def test_goal_inside_obstacle_is_an_error_without_plan(session):
    status, values = session['phases']['goal_in_obstacle']
    assert status.level == bytes([2])
    assert 'inside static obstacle' in status.message
    start = float(values['plan_start_s'])
    for t, path in _plans_by_stamp(session).items():
        assert t < start or math.hypot(path[-1, 1] - GOAL_IN_ISLAND[0],
                                       path[-1, 2] - GOAL_IN_ISLAND[1]) > 250.0


def test_node_exits_cleanly_on_sigint(session):
    assert session['returncode'] == 0, session['stdout']
    assert 'Traceback' not in session['stdout']


def test_recorded_bag_read_back_with_mcap_ros2(session):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = session['bag']
    files = list(bag.glob('*.mcap'))
    assert len(files) == 1 and (bag / 'metadata.yaml').exists()
    counts: dict[str, int] = {}
    plan_stamps = []
    with files[0].open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/plan':
                plan_stamps.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
    for topic in ('/clock', '/usv/odom', '/obstacles/tracks', '/obstacles/static',
                  '/goal_pose', '/plan', '/plan/markers', '/diagnostics'):
        assert counts.get(topic, 0) > 0, (topic, counts)
    assert counts['/goal_pose'] == 2
    assert sorted(round(t, 6) for t in plan_stamps) == sorted(_plans_by_stamp(session))


def test_bad_parameter_exits_2_with_one_line(ros_env):
    for args, needle in ((['-p', 'iterations:=0'], 'parameter iterations = 0'),
                         (['-p', 'algorithm:=ants'], 'parameter algorithm = \'ants\''),
                         (['-p', 'goal_x:=5.0'], 'goal_y'),
                         (['-p', 'scenario:=/no/such.yaml'], 'parameter scenario'),
                         # a grid the 88 m ship cannot fly (SPEC §6): refused, naming the
                         # grid, the radius it implies and the vessel's radius
                         (['-p', f'scenario:={SCENARIO}', '-p', 'grid_resolution:=10.0'],
                          'grid_resolution 10 m implies turns of 21.6 m radius'),
                         (['-p', 'tracking_allowance:=-5.0'], 'parameter tracking_allowance')):
        proc = subprocess.run([sys.executable, '-m', 'usv_planner.node', '--ros-args', *args],
                              env=ros_env, cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and needle in lines[0], proc.stderr
