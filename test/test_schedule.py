"""usv_planner.schedule: when a replan runs and on which inputs (sim time, refusals)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_planner.schedule import ReplanSchedule


def test_schedule_waits_for_both_streams():
    s = ReplanSchedule(2.0, goal=(1.0, 2.0))
    s.add_odom(1.0, np.zeros(6))
    s.add_tracks(1.0, np.zeros((0, 7)))
    assert s.next_job() is None  # k = 1 (t = 2.0): nothing after 2.0 yet
    s.add_odom(2.0, np.ones(6))
    s.add_odom(2.5, np.full(6, 2.0))
    assert s.next_job() is None  # tracks still at 1.0
    s.add_tracks(2.5, np.zeros((0, 7)))
    k, job = s.next_job()
    assert k == 1 and job['now_s'] == 2.0 and job['state'][0] == 1.0
    assert job['tracks_stamp_s'] == 1.0 and job['goal'] == (1.0, 2.0)


def test_schedule_without_tracker_uses_timeout():
    s = ReplanSchedule(1.0, input_timeout_s=0.5)
    s.add_odom(0.0, np.zeros(6))
    s.add_odom(0.2, np.zeros(6))
    assert s.next_job() is None
    s.add_odom(0.6, np.zeros(6))
    k, job = s.next_job()
    assert k == 0 and job['tracks'] is None and job['goal'] is None


def test_schedule_goal_by_stamp():
    s = ReplanSchedule(1.0, input_timeout_s=0.0)
    s.add_goal(2.5, (5.0, 5.0))
    for t in (0.0, 1.5, 2.2, 3.1):
        s.add_odom(t, np.zeros(6))
    goals = []
    while (job := s.next_job()) is not None:
        goals.append((job[0], job[1]['goal']))
    assert goals == [(0, None), (1, None), (2, None), (3, (5.0, 5.0))]


def _track(x=100.0, speed=3.0, length=100.0):
    return np.array([[x, 0.0, speed, 0.0, length, 16.0, 1.0]])


def test_schedule_refuses_a_track_set_with_one_bad_row_and_keeps_the_last_valid_one():
    s = ReplanSchedule(1.0, goal=(1.0, 2.0))
    s.add_odom(0.5, np.zeros(6))
    assert s.add_tracks(0.5, _track()) is None
    bad = np.vstack([_track(200.0), _track(300.0, length=math.nan)])
    assert 'row 1 length = nan' in s.add_tracks(0.8, bad)
    s.add_odom(1.1, np.zeros(6))
    s.add_tracks(1.1, _track(400.0))
    k, job = s.next_job()  # replan 1 at t = 1: the newest tracks <= 1 were refused
    assert k == 1 and job['tracks_refused']
    assert job['tracks_stamp_s'] == 0.5 and job['tracks'][0, 0] == 100.0  # never a partial set


@pytest.mark.parametrize('row, words', [
    ([0, 0, 40.0, 0, 100, 16, 1], 'speed = 40 m/s'),
    ([0, 0, 1, 0, 0.0, 16, 1], 'length = 0 m'),
    ([0, 0, 1, 0, 900, 16, 1], 'length = 900 m'),
    ([0, 0, 1, 0, 100, -2, 1], 'beam = -2 m'),
    ([1e9, 0, 1, 0, 100, 16, 1], 'beyond 1e+07 m'),
    ([0, 0, 1, 0, 100, 16, math.inf], 'id = inf'),
])
def test_impossible_tracks_are_refused_with_the_bound(row, words):
    s = ReplanSchedule(1.0)
    why = s.add_tracks(1.0, np.array([row], dtype=float))
    assert why is not None and words in why, why


def test_a_refused_first_track_set_leaves_no_tracks_and_says_so():
    s = ReplanSchedule(1.0)
    s.add_odom(0.5, np.zeros(6))
    assert s.add_tracks(0.5, None, error='PointCloud2 lacks field(s)') is not None
    s.add_odom(1.5, np.zeros(6))
    s.add_tracks(1.5, _track())
    _, job = s.next_job()
    assert job['tracks'] is None and job['tracks_refused']


def test_static_with_a_nan_island_is_refused_and_the_last_valid_map_stays():
    s = ReplanSchedule(1.0, input_timeout_s=0.0)
    s.add_odom(0.1, np.zeros(6))
    assert s.add_static(0.1, [[500.0, 500.0, 100.0]]) is None
    assert 'row 0 x = nan' in s.add_static(0.2, [[math.nan, 400.0, 50.0], [1.0, 1.0, 1.0]])
    assert 'radius = -1 m' in s.add_static(0.3, [[1.0, 1.0, -1.0]])
    s.add_odom(1.5, np.zeros(6))
    _, job = s.next_job()
    assert job['static_refused'] and job['static'].tolist() == [[500.0, 500.0, 100.0]]


def test_odometry_from_the_future_is_refused_not_adopted():
    s = ReplanSchedule(1.0, input_timeout_s=0.0, max_stamp_jump_s=60.0)
    assert s.add_odom(0.1, np.zeros(6)) is None
    assert 'from the future' in s.add_odom(1.0e6, np.ones(6))
    assert s.add_odom(0.2, np.zeros(6)) is None  # later odometry is still taken
    assert 'older than the last accepted' in s.add_odom(0.15, np.zeros(6))
    assert 'speed 1e+06 m/s' in s.add_odom(0.3, [0, 0, 0, 1e6, 0, 0])
    assert 'x = nan' in s.add_odom(0.3, [math.nan, 0, 0, 0, 0, 0])
    assert 'from the future' in s.add_tracks(500.0, _track())
    s.add_odom(1.2, np.zeros(6))
    k, job = s.next_job()
    assert job['now_s'] == 0.2


def test_goals_must_be_in_map_and_inside_the_bounds():
    s = ReplanSchedule(1.0, bounds=(0.0, 1000.0, 0.0, 1000.0))
    assert "frame_id 'base_link': must be 'map'" in s.add_goal(0.0, (10.0, 10.0),
                                                               frame_id='base_link')
    assert "frame_id ''" in s.add_goal(0.0, (10.0, 10.0), frame_id='')
    assert 'outside the scenario bounds' in s.add_goal(0.0, (2000.0, 10.0))
    assert 'must be finite' in s.add_goal(0.0, (math.nan, 10.0))
    assert s.add_goal(0.0, (900.0, 900.0)) is None and s.goals[-1][1] == (900.0, 900.0)
