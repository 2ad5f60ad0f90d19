"""The plausibility rules (usv_interfaces_py.plausibility) and how the replan schedule applies
them (issue #20): each case of a message that reads well but cannot be true."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_interfaces_py.convert import cloud_to_tracks, sec_to_stamp, tracks_to_cloud
from usv_interfaces_py.plausibility import (JUMP_FLOOR_M, check_frame, check_position_jump,
                                            check_stamp_ahead, goal_in_island, merge_chart,
                                            nearest_tracks, time_to_cpa)
from usv_planner.inputs import check_tracks
from usv_planner.schedule import ReplanSchedule

STATE = [0.0, 0.0, 0.0, 5.0, 0.0, 0.0]
TRACK = [2000.0, 0.0, -5.0, 0.0, 88.0, 16.0, 1.0]


def test_stamp_ahead_of_the_own_clock_is_from_the_future():
    assert check_stamp_ahead('tracks', 70.0, 5.0, 60.0).startswith('tracks stamped 70 s')
    assert check_stamp_ahead('tracks', 65.0, 5.0, 60.0) is None
    assert check_stamp_ahead('tracks', 1e6, None, 60.0) is None  # no clock: nothing to judge
    assert 'not finite' in check_stamp_ahead('odometry', math.nan, 0.0, 60.0)


def test_frames_and_jumps_and_goals_in_islands():
    assert check_frame('/obstacles/tracks', 'map') is None
    assert "frame_id 'base_link': must be 'map'" in check_frame('/obstacles/tracks', 'base_link')
    assert check_position_jump((0, 0), 0.0, (30 * 2 + JUMP_FLOOR_M, 0), 2.0,
                               max_speed_mps=30.0) is None
    why = check_position_jump((0, 0), 0.0, (5000.0, 0), 2.0, max_speed_mps=30.0)
    assert 'cannot move that far' in why and '5000.0 m' in why
    assert check_position_jump((0, 0), 0.0, (5000.0, 0), 2.0, max_speed_mps=0.0) is None
    islands = [[1000.0, 1000.0, 200.0]]
    assert 'inside charted island 0' in goal_in_island((1100.0, 1100.0), islands, 100.0)
    assert goal_in_island((1400.0, 1000.0), islands, 100.0) is None


def test_the_chart_only_grows():
    a = merge_chart(None, [[1, 2, 3], [4, 5, 6]])
    assert merge_chart(a, np.zeros((0, 3))).tolist() == a.tolist()
    assert merge_chart(a, [[4, 5, 6], [7, 8, 9]]).tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]


def test_nearest_tracks_by_time_to_cpa():
    head_on = [3000.0, 0.0, -5.0, 0.0, 88.0, 16.0, 1.0]   # meets the USV in 300 s
    away = [-500.0, 0.0, -5.0, 0.0, 88.0, 16.0, 2.0]       # astern, drawing away
    far = [20000.0, 0.0, -5.0, 0.0, 88.0, 16.0, 3.0]
    rows = np.array([far, away, head_on])
    keys = time_to_cpa(rows, STATE)
    assert keys[2] == pytest.approx(300.0) and keys[1] == pytest.approx(100.0)
    assert nearest_tracks(rows, STATE, 2)[:, 6].tolist() == [2.0, 1.0]
    assert len(nearest_tracks(rows, STATE, 5)) == 3


def test_flipped_byte_order_is_refused_not_read_as_tiny_hulls():
    cloud = tracks_to_cloud(np.array([TRACK, [0.0, 100.0, 1.0, 2.0, 30.0, 8.0, 2.0]]),
                            sec_to_stamp(1.0))
    assert check_tracks(cloud_to_tracks(cloud)) is None
    cloud.is_bigendian = True
    rows = cloud_to_tracks(cloud)
    why = check_tracks(rows)
    assert why is not None and ('length' in why or 'id' in why or 'speed' in why), why


def _sched(**kw) -> ReplanSchedule:
    return ReplanSchedule(1.0, input_timeout_s=0.0, goal=(900.0, 0.0), **kw)


def test_tracks_from_the_future_before_the_first_odometry_do_not_blind_the_run():
    s = _sched()
    assert 'from the future' in s.add_tracks(1.0e6, [TRACK], clock_s=0.0)
    assert s.add_odom(0.2, STATE, clock_s=0.2) is None
    assert s.add_tracks(0.2, [TRACK], clock_s=0.2) is None  # not "older than 1e6 s"
    assert s.add_odom(1.2, STATE, clock_s=1.2) is None
    assert s.add_tracks(1.2, [TRACK], clock_s=1.2) is None
    k, job = s.next_job()
    assert k == 1 and job['tracks'].shape == (1, 7)


def test_first_odometry_from_the_future_is_refused():
    s = _sched()
    assert 'from the future' in s.add_odom(1.0e6, STATE, clock_s=0.0)
    assert s.add_odom(0.2, STATE, clock_s=0.2) is None and s.odom_mark == 0.2


def test_ratcheted_odometry_is_refused_against_the_clock():
    s = _sched(max_stamp_jump_s=60.0)
    assert s.add_odom(0.2, STATE, clock_s=0.2) is None
    assert s.add_odom(59.0, STATE, clock_s=0.4) is None  # within 60 s of the clock
    assert 'from the future' in s.add_odom(118.0, STATE, clock_s=0.6)
    assert s.odom_mark == 59.0


def test_a_position_jump_is_refused_until_the_new_positions_agree():
    s = _sched(max_jump_speed_mps=30.0, reanchor_s=2.0)
    assert s.add_odom(0.0, STATE) is None
    far = [5000.0, 0.0, 0.0, 5.0, 0.0, 0.0]
    assert 'cannot move that far' in s.add_odom(0.2, far)
    assert s.add_odom(0.4, STATE) is None  # the real ship again: taken
    for t in (0.6, 1.0, 1.6, 2.8):  # a consistent reset: refused for 2 s, then taken
        why = s.add_odom(t, [5000.0 + 5 * t, 0.0, 0.0, 5.0, 0.0, 0.0])
        assert (why is None) == (t == 2.8), (t, why)


def test_an_empty_or_zero_stamped_static_cloud_erases_no_island():
    island = [[500.0, 0.0, 100.0]]
    s = _sched(chart=[[300.0, 300.0, 50.0]])
    assert s.add_odom(0.2, STATE) is None
    assert s.add_static(0.1, island) is None
    assert s.add_odom(1.1, STATE) is None
    assert s.next_job()[1]['static'].tolist() == [[300.0, 300.0, 50.0], *island]
    assert s.add_static(0.0, np.zeros((0, 3))) is None  # zero-stamped and empty
    assert s.add_static(1.5, np.zeros((0, 3))) is None
    assert s.add_odom(2.1, STATE) is None
    job = s.next_job()[1]
    assert job['static'].tolist() == [[300.0, 300.0, 50.0], *island]
    assert not job['static_refused'] and s.static == []  # folded into the chart: pruned


def test_a_goal_inside_a_charted_island_is_refused_and_the_old_goal_stays():
    s = _sched(chart=[[500.0, 0.0, 100.0]], safety_distance_m=50.0)
    assert 'inside charted island 0' in s.add_goal(0.0, (560.0, 0.0))
    assert s.add_static(0.0, [[2000.0, 0.0, 100.0]]) is None
    assert 'inside charted island 1' in s.add_goal(0.0, (2000.0, 0.0))
    assert s.add_odom(0.0, STATE) is None and s.add_odom(1.1, STATE) is None
    assert s.next_job()[1]['goal'] == (900.0, 0.0)


def test_schedule_buffers_are_pruned():
    s = _sched()
    for i in range(200):
        t = 0.1 * i
        s.add_odom(t, STATE)
        s.add_tracks(t, [TRACK])
        s.add_static(t, [[500.0, 0.0, 100.0]])
        s.add_goal(t, (900.0, 0.0))
        while s.next_job() is not None:
            pass
    assert len(s.odom) <= 12 and len(s.tracks) <= 12
    assert len(s.static) <= 12 and len(s.goals) <= 12
    assert s.chart.tolist() == [[500.0, 0.0, 100.0]]
