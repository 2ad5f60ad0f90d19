"""planner_node over DDS against issue #20's second hostile round: inputs that read well but
cannot be true. One planner process (default plausibility rules; short ``track_expiry`` and
``max_tracks`` so their cases fit in a short session) runs a scripted session; the tests
check what it published. The case each test answers is in docs/reliability.md. Timeouts only
guard against hangs; no test asserts on timing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from test_planner_node import (BLOCK, GOAL_XY, PERIOD, SCENARIO, START, Session, _clearance,
                               start_planner, stop_session)
from usv_interfaces_py.scenario import load_scenario

pytestmark = pytest.mark.dds  # rclpy nodes over DDS

MAX_TRACKS = 5
TRACK_EXPIRY = 3.0


def _straight_line_crosses(island) -> bool:
    return abs(island[1] - START[1]) < island[2] and START[0] < island[0] < GOAL_XY[0]


@pytest.fixture(scope='module')
def hostile(ros_env, tmp_path_factory):
    import rclpy
    from rclpy.context import Context

    from usv_interfaces_py.convert import (array_to_odom, sec_to_stamp, static_to_cloud,
                                           tracks_to_cloud)
    from usv_interfaces_py.topics import GOAL, ODOM, STATIC, TRACKS

    bag = tmp_path_factory.mktemp('hostile') / 'bag'
    proc = start_planner(ros_env, bag, 'commit_horizon:=0.0', 'turn_radius:=0.0',
                         f'max_tracks:={MAX_TRACKS}', f'track_expiry:={TRACK_EXPIRY}',
                         'max_input_age:=1.0')
    context = Context()
    rclpy.init(context=context)
    s = Session(context, load_scenario(SCENARIO))
    out = {'session': s, 'phases': {}, 'bag': bag, 'pid': proc.pid}
    ph = out['phases']

    def next_k() -> int:
        return math.floor(s.t / PERIOD + 1e-9) + 1

    try:
        s.wait_for_subscribers(ODOM, TRACKS, GOAL)
        s.spin(0.5)
        # case 2: before the first odometry, tracks stamped 1e6 s and odometry stamped 1e6 s
        s.publish_raw(TRACKS, tracks_to_cloud(s.tracks(0.0), sec_to_stamp(1.0e6)))
        s.publish_raw(ODOM, array_to_odom(START, sec_to_stamp(1.0e6)))
        s.spin(0.3)
        s.publish_goal(*GOAL_XY)
        replans = [s.run_until_replan(1), s.run_until_replan(2)]
        ph['future_first'] = (s.refusals(TRACKS), s.refusals(ODOM), *replans)
        # frames: tracks, static and odometry in base_link / odom, each refused
        s.spin(1.1)
        s.step(cloud=tracks_to_cloud(s.tracks(s.t + 0.2), sec_to_stamp(0.0),
                                     frame_id='base_link'))
        s.publish_raw(STATIC, static_to_cloud(np.asarray([BLOCK]), sec_to_stamp(s.t),
                                              frame_id='odom'))
        s.publish_raw(ODOM, array_to_odom(START, sec_to_stamp(s.t + 0.1), frame_id='odom'))
        # (a refusal's ERROR precedes the next replan's report on /diagnostics)
        s.run_until_replan(next_k())
        ph['frames'] = (s.refusals(TRACKS), s.refusals(STATIC), s.refusals(ODOM))
        # case 4: is_bigendian flipped on valid tracks
        s.spin(1.1)
        flipped = tracks_to_cloud(s.tracks(s.t + 0.2), sec_to_stamp(0.0))
        flipped.is_bigendian = True
        s.step(cloud=flipped)
        replan = s.run_until_replan(next_k(), cloud=flipped)
        ph['bigendian'] = (s.refusals(TRACKS), replan)
        # case 1: an island on the line is charted; then an empty static cloud, and an empty
        # one stamped 0: the island stays charted, every plan goes around it
        s.publish_static(extra=[BLOCK], t=s.t + 0.1)
        ph['block'] = s.run_until_replan(next_k())
        s.publish_raw(STATIC, static_to_cloud(np.zeros((0, 3)), sec_to_stamp(s.t + 0.1)))
        s.publish_raw(STATIC, static_to_cloud(np.zeros((0, 3)), sec_to_stamp(0.0)))
        k = next_k()
        ph['after_empty_static'] = [s.run_until_replan(j) for j in (k, k + 1)]
        # a goal in the charted island: refused, the previous goal stays
        s.spin(1.1)
        s.publish_goal(BLOCK[0], BLOCK[1])
        replan = s.run_until_replan(next_k())
        ph['goal_in_island'] = (s.refusals(GOAL), replan)
        # case 5: 10,000 tracks (plus the real one): the nearest MAX_TRACKS planned on, and
        # the node goes on replanning
        rng = np.random.default_rng(3)
        crowd = np.column_stack([rng.uniform(-50_000, 50_000, 10_000),
                                 rng.uniform(-60_000, -40_000, 10_000),
                                 rng.uniform(-3, 3, (10_000, 2)), np.full(10_000, 50.0),
                                 np.full(10_000, 10.0), np.arange(100, 10_100)])

        def crowded(t):
            return np.vstack([s.tracks(t), crowd])

        k = next_k()
        ph['crowd'] = [s.run_until_replan(j, tracks=crowded(s.t)) for j in (k, k + 1)]
        # tracks age out: refused tracks (base_link) for longer than track_expiry
        bad = tracks_to_cloud(s.tracks(s.t), sec_to_stamp(0.0), frame_id='base_link')
        s.hold(TRACK_EXPIRY + 2 * PERIOD, cloud=bad)
        ph['expired'] = s.run_until_replan(next_k(), cloud=bad)
        # case 3: odometry ratcheted forward 59 s a message, 125 m a message
        s.run_until_replan(next_k())
        t0, n_odom = s.t, len(s.refusals(ODOM))
        s.spin(1.1)
        for i in range(1, 41):
            state = [START[0] + 125.0 * i, *START[1:]]
            s.publish_raw(ODOM, array_to_odom(state, sec_to_stamp(t0 + 59.0 * i)))
        s.spin(0.5)
        ph['ratchet_t0'] = t0
        s.hold(61.0)  # sim time catches up with the one ratcheted message the clock allows
        ph['after_ratchet'] = [s.run_until_replan(j) for j in (next_k(), next_k() + 1)]
        ph['ratchet_refusals'] = s.refusals(ODOM)[n_odom:]
        s.spin(0.5)
    finally:
        stop_session(proc, s, context, out)
    return out


def _plan(h, values):
    from usv_interfaces_py.convert import path_to_array

    stamp = round(float(values['plan_start_s']), 6)
    for p in h['session'].plans:
        if round(p.header.stamp.sec + p.header.stamp.nanosec * 1e-9, 6) == stamp:
            return path_to_array(p)
    raise AssertionError(f'no plan stamped {stamp}')


def test_inputs_from_the_future_before_the_first_odometry_are_refused(hostile):
    tracks_refusals, odom_refusals, *replans = hostile['phases']['future_first']
    assert any('from the future' in r for r in tracks_refusals), tracks_refusals
    assert any('from the future' in r for r in odom_refusals), odom_refusals
    for status, values in replans:  # not blind: the vessel is planned on
        assert status.level == bytes([0]) and values['tracks'] == '1', status.message
        assert float(values['plan_start_s']) < 100.0


def test_every_report_carries_the_run_id(hostile):
    import re

    diags = hostile['session'].diags
    ids = {kv.value for d in diags for kv in d.status[0].values if kv.key == 'run_id'}
    assert len(ids) == 1 and len(diags) > 10
    assert re.fullmatch(rf'headon:\d{{8}}T\d{{6}}Z:{hostile["pid"]}', ids.pop())


def test_frames_are_checked_on_every_topic(hostile):
    tracks, static, odom = hostile['phases']['frames']
    assert any("frame_id 'base_link': must be 'map'" in r for r in tracks), tracks
    assert any("frame_id 'odom': must be 'map'" in r for r in static), static
    assert any("frame_id 'odom': must be 'map'" in r for r in odom), odom


def test_a_flipped_byte_order_is_refused_not_planned_as_tiny_vessels(hostile):
    refusals, (status, values) = hostile['phases']['bigendian']
    assert refusals and ('length' in refusals[-1] or 'id' in refusals[-1]), refusals
    assert status.level == bytes([2]) and 'planning on the last valid tracks' in status.message
    assert values['tracks'] == '1'  # the real vessel, from the last valid set


def test_an_empty_or_zero_stamped_static_cloud_does_not_erase_the_chart(hostile):
    assert _straight_line_crosses(BLOCK)
    status, values = hostile['phases']['block']
    assert _clearance(_plan(hostile, values), BLOCK) > 0
    for status, values in hostile['phases']['after_empty_static']:
        assert values['published'] == 'True', status.message
        assert _clearance(_plan(hostile, values), BLOCK) > 0  # still around the island


def test_a_goal_in_a_charted_island_is_refused_and_the_old_goal_kept(hostile):
    refusals, (status, values) = hostile['phases']['goal_in_island']
    assert any('inside charted island' in r for r in refusals), refusals
    path = _plan(hostile, values)
    assert math.hypot(path[-1, 1] - GOAL_XY[0], path[-1, 2] - GOAL_XY[1]) < 1e-6


def test_ten_thousand_tracks_are_capped_and_reported(hostile):
    for status, values in hostile['phases']['crowd']:
        assert status.level == bytes([1]), status.message
        assert f'planned on the {MAX_TRACKS} of 10001 vessels nearest by time to CPA' \
            in status.message
        assert values['tracks'] == str(MAX_TRACKS) and values['tracks_received'] == '10001'
        assert values['published'] == 'True'


def test_tracks_age_out(hostile):
    status, values = hostile['phases']['expired']
    assert status.level == bytes([2]) and 'tracks expired' in status.message, status.message
    assert values['tracks'] == '0'


def test_ratcheted_odometry_is_refused_and_plans_start_at_the_ship(hostile):
    refusals = hostile['phases']['ratchet_refusals']
    assert len([r for r in refusals if 'from the future' in r]) >= 1, refusals
    for status, values in hostile['phases']['after_ratchet']:
        assert values['published'] == 'True', status.message
        path = _plan(hostile, values)
        # one ratcheted message is within max_stamp_jump of the clock (125 m off); no more
        assert math.hypot(path[0, 1] - START[0], path[0, 2] - START[1]) <= 125.0 + 1e-6


def test_the_hostile_session_exits_cleanly(hostile):
    assert hostile['returncode'] == 0, hostile['stdout']
    assert 'Traceback' not in hostile['stdout']
