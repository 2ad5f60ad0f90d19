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

pytestmark = pytest.mark.dds  # rclpy nodes over DDS

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'test' / 'data' / 'headon.yaml'
START = [200.0, 1500.0, 0.0, 5.0, 0.0, 0.0]  # headon.yaml's start, held by the script
GOAL_XY = (2800.0, 1500.0)  # headon.yaml's goal, a grid point
IN_MARGIN = (1400.0, 1900.0)  # outside island 0's R + SD (300 m), inside the planner's margin
GOAL_IN_ISLAND = (1100.0, 2000.0)  # island 0's centre
BLOCK = (1500.0, 1500.0, 200.0)  # an island published on the straight start-goal line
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

    def step(self, *, state=None, tracks=None, cloud=None) -> None:
        from rosgraph_msgs.msg import Clock

        from usv_interfaces_py.convert import array_to_odom, sec_to_stamp, tracks_to_cloud
        from usv_interfaces_py import topics as T

        self.t = round(self.t + STEP, 6)
        stamp = sec_to_stamp(self.t)
        self.pub[T.CLOCK].publish(Clock(clock=stamp))
        state = START if state is None else state
        self.pub[T.ODOM].publish(array_to_odom(state, stamp))
        if cloud is not None:  # a hand-made PointCloud2 as this step's tracks
            cloud.header.stamp = stamp
        else:
            cloud = tracks_to_cloud(self.tracks(self.t) if tracks is None else tracks, stamp)
        self.pub[T.TRACKS].publish(cloud)
        self.spin(0.02)

    def publish_goal(self, x: float, y: float, frame_id: str = 'map') -> None:
        from usv_interfaces_py.convert import goal_to_pose_stamped, sec_to_stamp
        from usv_interfaces_py.topics import GOAL

        self.pub[GOAL].publish(goal_to_pose_stamped(x, y, sec_to_stamp(self.t + 0.1),
                                                    frame_id=frame_id))
        self.spin(0.1)

    def publish_static(self, extra=(), t: float = 0.0) -> None:
        from usv_interfaces_py.convert import static_to_cloud, sec_to_stamp
        from usv_interfaces_py.topics import STATIC

        rows = np.vstack([np.asarray(self.scenario.static_obstacles).reshape(-1, 3),
                          np.asarray(extra, dtype=float).reshape(-1, 3)])
        self.pub[STATIC].publish(static_to_cloud(rows, sec_to_stamp(t)))
        self.spin(0.05)

    def publish_raw(self, topic: str, msg) -> None:
        self.pub[topic].publish(msg)
        self.spin(0.05)

    def refusals(self, topic: str) -> list[str]:
        """Messages of the ERROR statuses that refused a message of ``topic``."""
        return [d.status[0].message for d in self.diags
                if d.status[0].message.startswith(f'{topic} refused: ')]

    def hold(self, seconds: float, **step_kwargs) -> None:
        """Step sim time for ``seconds`` (inputs keep flowing)."""
        for _ in range(round(seconds / STEP)):
            self.step(**step_kwargs)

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


def start_planner(ros_env, bag, *params: str) -> subprocess.Popen:
    """planner_node on SCENARIO in sim time, recording to ``bag``, with ``-p`` ``params``."""
    import os
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION'):
        os.environ[key] = ros_env[key]  # the test's own nodes on the same domain
    args = []
    for p in ('use_sim_time:=true', f'scenario:={SCENARIO}', 'iterations:=15',
              f'replan_period:={PERIOD}', 'seed:=1', f'record:={bag}', *params):
        args += ['-p', p]
    return subprocess.Popen([sys.executable, '-m', 'usv_planner.node', '--ros-args', *args],
                            env=ros_env, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def stop_session(proc: subprocess.Popen, s: Session, context, out: dict) -> None:
    """SIGINT the planner (its output and exit code into ``out``), close the driver."""
    import rclpy

    proc.send_signal(signal.SIGINT)
    try:
        out['stdout'], _ = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out['stdout'], _ = proc.communicate()
    out['returncode'] = proc.returncode
    s.node.destroy_node()
    rclpy.try_shutdown(context=context)


@pytest.fixture(scope='module')
def session(ros_env, tmp_path_factory):
    import rclpy
    from rclpy.context import Context

    bag = tmp_path_factory.mktemp('planner') / 'bag'
    # the script holds the odometry still: every replan from it, grid paths published
    # (commitment and fillets are tested in test_flight.py and over DDS in
    # test_closed_loop.py); the script teleports the odometry (into a margin, to the goal),
    # which the jump rule would refuse: test_planner_hostile.py tests that rule
    proc = start_planner(ros_env, bag, 'commit_horizon:=0.0', 'turn_radius:=0.0',
                         'max_odom_speed:=0.0')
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
        # phase 2: NaN odometry -> refused whole (ERROR), no replan on it
        nan_state = [math.nan, 1500.0, 0.0, 5.0, 0.0, 0.0]
        s.hold(1.6, state=nan_state, tracks=np.zeros((0, 7)))
        s.spin(0.5)
        out['phases']['nan_odom'] = (s.refusals(ODOM), s.diag_for(4))
        # phase 3: empty tracks -> a plan without vessels
        out['phases']['empty_tracks'] = s.run_until_replan(5, tracks=np.zeros((0, 7)))
        # phase 4: odometry inside island 0's safety margin -> an escape plan, WARN
        # (the first replan all of whose inputs are stamped after the phase began: the
        # previous phase may have stepped past replan 6's time while waiting for its report)
        k = math.floor(s.t / PERIOD + 1e-9) + 1
        out['phases']['escape'] = s.run_until_replan(k, state=[*IN_MARGIN, 0.0, 5.0, 0.0, 0.0])
        # phase 5: goal inside a static obstacle -> refused, the previous goal stays
        s.publish_goal(*GOAL_IN_ISLAND)
        out['phases']['goal_in_obstacle'] = s.run_until_replan(
            math.floor(s.t / PERIOD + 1e-9) + 1)
        _hostile_phases(s, out['phases'])
        s.spin(0.5)
    finally:
        stop_session(proc, s, context, out)
    return out


def bad_clouds():
    """The five layouts that crashed the node (issue #12): name -> PointCloud2 of 1 vessel."""
    from sensor_msgs.msg import PointCloud2, PointField

    from usv_interfaces_py.convert import TRACK_FIELDS, sec_to_stamp, tracks_to_cloud

    good = tracks_to_cloud(np.array([[2000.0, 1500.0, -3.0, 0.0, 100.0, 16.0, 1.0]]),
                           sec_to_stamp(0.0))

    def variant(point_step=None, fields=None):
        c = PointCloud2()
        c.header = good.header
        c.height, c.width, c.is_bigendian, c.is_dense = 1, 1, False, True
        c.fields = fields if fields is not None else list(good.fields)
        c.point_step = good.point_step if point_step is None else point_step
        c.row_step = c.point_step
        c.data = bytes(good.data)
        return c

    f32 = PointField.FLOAT32
    fields = [PointField(name=n, offset=4 * i, datatype=f32, count=1)
              for i, n in enumerate(TRACK_FIELDS)]
    beyond = [*fields[:-1], PointField(name='id', offset=40, datatype=f32, count=1)]
    id64 = [*fields[:-1], PointField(name='id', offset=24, datatype=PointField.FLOAT64, count=1)]
    x64 = [PointField(name='x', offset=0, datatype=PointField.FLOAT64, count=1), *fields[1:]]
    return {'point_step 0': variant(point_step=0),
            'point_step smaller than the fields': variant(point_step=20),
            'offset beyond point_step': variant(fields=beyond),
            'FLOAT64 id past point_step': variant(fields=id64),
            'FLOAT64 x over y': variant(fields=x64)}


def _hostile_phases(s: Session, phases: dict) -> None:
    """Issue #12's probes, over DDS against the running node (goal back at GOAL_XY). Each
    probe is stamped after the last replan's time, so the first replan after it is
    ``next_k()``."""
    from usv_interfaces_py.convert import array_to_odom, sec_to_stamp
    from usv_interfaces_py.topics import ODOM, STATIC, TRACKS

    def next_k() -> int:
        return math.floor(s.t / PERIOD + 1e-9) + 1

    s.publish_goal(*GOAL_XY)
    s.run_until_replan(next_k())
    # five crash layouts on /obstacles/tracks, each as the tracks of one step, > 1 s apart
    # (one ERROR a second per topic): each refused whole; the replan after the last one
    # plans on the last valid tracks and says so
    clouds = list(bad_clouds().values())
    for cloud in clouds:
        s.step(cloud=cloud)
        s.spin(1.1)
    phases['bad_layouts'] = (s.refusals(TRACKS), s.run_until_replan(next_k() - 1
                                                                    if s.t % PERIOD < 1e-9
                                                                    else next_k(),
                                                                    cloud=clouds[-1]))
    # an island on the straight line: planned around; then the same map with its x NaN:
    # refused whole, the plans still go around it
    s.publish_static(extra=[BLOCK], t=s.t + 0.1)
    phases['block'] = s.run_until_replan(next_k())
    s.spin(1.1)
    s.publish_static(extra=[(math.nan, BLOCK[1], BLOCK[2])], t=s.t + 0.1)
    k = next_k()
    phases['nan_island'] = (s.refusals(STATIC), s.run_until_replan(k), s.run_until_replan(k + 1))
    # one odometry from the future: refused; the next replans start from later odometry
    s.publish_raw(ODOM, array_to_odom(START, sec_to_stamp(1.0e6)))
    s.spin(0.2)
    k = next_k()
    phases['future_odom'] = (s.refusals(ODOM), s.run_until_replan(k), s.run_until_replan(k + 1))
    # a goal in base_link: refused, the map goal stays
    s.spin(1.1)
    s.publish_goal(100.0, 0.0, frame_id='base_link')
    phases['goal_frame'] = (s.refusals('/goal_pose'), s.run_until_replan(next_k()))
    # the USV at its goal: "goal reached" and no more plans (counted by their stamps: the
    # last plan before may still be on its way, on a loaded machine)
    s.spin(0.3)
    last = float(phases['goal_frame'][1][1]['plan_start_s'])
    at_goal = [*GOAL_XY, 0.0, 0.0, 0.0, 0.0]
    k = next_k()
    phases['goal_reached'] = [s.run_until_replan(j, state=at_goal) for j in (k, k + 1, k + 2)]
    s.spin(0.5)
    phases['plans_after_goal'] = sum(_stamp(p) > last + 1e-6 for p in s.plans)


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
        # the goal itself
        assert math.hypot(path[-1, 1] - GOAL_XY[0], path[-1, 2] - GOAL_XY[1]) < 1e-6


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


def test_nan_odometry_is_refused_and_not_planned_on(session):
    refusals, replan_4 = session['phases']['nan_odom']
    assert refusals and 'x = nan: must be finite' in refusals[0]
    assert replan_4 is None  # no replan ran while every odometry was refused


def test_crash_layouts_are_refused_whole_and_the_node_plans_on(session):
    refusals, (status, values) = session['phases']['bad_layouts']
    assert len(refusals) >= 5, refusals  # one per layout (they were sent > 1 s apart)
    # the replan after them runs on the last valid tracks, and says the newest was refused
    assert status.level == bytes([2]) and values['feasible'] == 'True', status.message
    assert 'the newest /obstacles/tracks was refused' in status.message
    assert round(float(values['plan_start_s']), 6) in _plans_by_stamp(session)


def _clearance(path, island) -> float:
    return float(np.min(np.hypot(path[:, 1] - island[0], path[:, 2] - island[1])) - island[2])


def test_an_island_with_a_nan_is_refused_and_plans_still_avoid_it(session):
    plans = _plans_by_stamp(session)
    status, values = session['phases']['block']
    assert status.level == bytes([0]), status.message
    before = plans[round(float(values['plan_start_s']), 6)]
    assert _clearance(before, BLOCK) > 0  # the valid map was planned around
    refusals, *replans = session['phases']['nan_island']
    assert any('radius' not in r and 'x = nan' in r for r in refusals), refusals
    for status, values in replans:
        assert status.level == bytes([2]), status.message
        assert 'the newest /obstacles/static was refused' in status.message
        path = plans[round(float(values['plan_start_s']), 6)]
        assert _clearance(path, BLOCK) > 0  # still around the island the bad map lost


def test_odometry_from_the_future_is_refused_not_adopted(session):
    refusals, *replans = session['phases']['future_odom']
    assert any('from the future' in r for r in refusals), refusals
    for status, values in replans:
        assert float(values['plan_start_s']) < 1000.0  # later odometry was taken
        assert '/usv/odom' not in status.message and values['feasible'] == 'True', \
            status.message


def test_a_goal_not_in_map_is_refused(session):
    refusals, (status, values) = session['phases']['goal_frame']
    assert refusals and "frame_id 'base_link': must be 'map'" in refusals[-1]
    path = _plans_by_stamp(session).get(round(float(values['plan_start_s']), 6))
    assert path is not None and math.hypot(path[-1, 1] - GOAL_XY[0],
                                           path[-1, 2] - GOAL_XY[1]) < 1e-6


def test_at_the_goal_it_reports_goal_reached_and_stops_planning(session):
    for status, values in session['phases']['goal_reached']:
        assert status.level == bytes([0]) and status.message.startswith('goal reached'), \
            status.message
    assert session['phases']['plans_after_goal'] == 0


def test_empty_tracks_still_plan_and_say_the_vessels_vanished(session):
    status, values = session['phases']['empty_tracks']
    assert status.level == bytes([1]), status.message  # WARN: vessels were tracked before
    assert '/obstacles/tracks is empty after 1 vessel(s) were tracked' in status.message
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


def test_goal_inside_obstacle_is_refused_and_the_previous_goal_stays(session):
    status, values = session['phases']['goal_in_obstacle']
    refusals = session['session'].refusals('/goal_pose')
    assert any('inside charted island 0' in r for r in refusals), refusals
    assert status.level == bytes([0]) and values['published'] == 'True', status.message
    path = _plans_by_stamp(session)[round(float(values['plan_start_s']), 6)]
    assert math.hypot(path[-1, 1] - GOAL_XY[0], path[-1, 2] - GOAL_XY[1]) < 1e-6
    for path in _plans_by_stamp(session).values():
        assert math.hypot(path[-1, 1] - GOAL_IN_ISLAND[0],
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
    assert counts['/goal_pose'] == 4
    # the bag holds every plan the planner published: each replan whose diagnostics say
    # published (read from the bag, so none is lost to DDS); a subscriber of the latched
    # /plan (KEEP_LAST 1) is owed the latest plan, not every one (under load two plans in
    # quick succession can reach it as one), so what it got is a subset ending on the last
    bagged = sorted(round(t, 6) for t in plan_stamps)
    published = []
    with files[0].open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=['/diagnostics']):
            for st in msg.status:
                kv = {v.key: v.value for v in st.values}
                if kv.get('published') == 'True':
                    published.append(round(float(kv['plan_start_s']), 6))
    assert bagged == sorted(published)
    received = sorted(_plans_by_stamp(session))
    assert set(received) <= set(bagged) and received[-1] == bagged[-1], (received, bagged)


def test_bad_parameter_exits_2_with_one_line(ros_env, tmp_path):
    garbage = tmp_path / 'garbage.yaml'
    garbage.write_text('planner_node: [unclosed\n')
    unknown = tmp_path / 'unknown.yaml'
    unknown.write_text('planner_node:\n  ros__parameters:\n    algoritm: aco\n')
    a_file = tmp_path / 'a_file'
    a_file.write_text('x')
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(bytes(range(256)))
    no_vessel = tmp_path / 'no_vessel.yaml'
    no_vessel.write_text(SCENARIO.read_text().replace('vessel_params: cybership2.yaml',
                                                      'vessel_params: no_such_vessel.yaml'))
    for args, needle in ((['-p', 'iterations:=0'], 'parameter iterations = 0'),
                         (['-p', 'algorithm:=ants'], 'parameter algorithm = \'ants\''),
                         (['-p', 'goal_x:=5.0'], 'goal_y'),
                         (['-p', 'scenario:=/no/such.yaml'], 'parameter scenario'),
                         # a grid the 88 m ship cannot fly (SPEC §6): refused, naming the
                         # grid, the radius it implies and the vessel's radius
                         (['-p', f'scenario:={SCENARIO}', '-p', 'grid_resolution:=10.0'],
                          'grid_resolution 10 m implies turns of 21.6 m radius'),
                         (['-p', 'tracking_allowance:=-5.0'], 'parameter tracking_allowance'),
                         # issue #12: unknown keys, unreadable params files, a missing
                         # vessel_params file: one line, exit 2
                         (['-p', 'seedd:=3'], "parameter seedd = 3: unknown parameter of "
                          "planner_node; did you mean 'seed'?"),
                         (['--params-file', '/no/such/params.yaml'],
                          "--params-file = '/no/such/params.yaml': cannot be read"),
                         (['--params-file', str(garbage)], 'is not YAML (line 2)'),
                         (['--params-file', str(unknown)], "parameter algoritm = 'aco': unknown "
                          "parameter of planner_node; did you mean 'algorithm'?"),
                         (['-p', f'scenario:={no_vessel}'], 'no_such_vessel.yaml'),
                         # issue #20: outputs checked before the run, binary files, a goal
                         # parameter inside an island (headon.yaml's island 0)
                         (['-p', 'record:=/proc/usv_bag'], "parameter record = '/proc/usv_bag'"),
                         (['-p', f'record:={a_file / "bag"}'], 'is a file, not a directory'),
                         (['--params-file', str(binary)], 'is not a text (UTF-8) file'),
                         (['-p', f'scenario:={binary}'], 'is not a text (UTF-8) file'),
                         (['-p', f'scenario:={SCENARIO}', '-p', 'goal_x:=1100.0', '-p',
                           'goal_y:=2000.0'], 'inside charted island 0')):
        proc = subprocess.run([sys.executable, '-m', 'usv_planner.node', '--ros-args', *args],
                              env=ros_env, cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and needle in lines[0], proc.stderr
