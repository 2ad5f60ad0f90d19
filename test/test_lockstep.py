"""The shared replan-time rule (usv_interfaces_py.lockstep): one "after t_k" with one
epsilon, read the same by the planner's schedule and the simulator's lockstep."""

from __future__ import annotations

import math

import pytest

from usv_interfaces_py import convert as cv
from usv_interfaces_py import lockstep as ls
from usv_interfaces_py.diagnostics import make_diagnostic_status


@pytest.mark.parametrize('t, t_k, after', [
    (5.0, 5.0, False), (5.0 + 5e-9, 5.0, False), (5.0 - 5e-9, 5.0, False),
    (5.0 + 0.5 * ls.AFTER_EPS_S, 5.0, False), (5.0 + 2 * ls.AFTER_EPS_S, 5.0, True),
    (5.05, 5.0, True), (4.95, 5.0, False), (-math.inf, 0.0, False), (math.inf, 0.0, True)])
def test_is_after(t, t_k, after):
    assert ls.is_after(t, t_k) is after


@pytest.mark.parametrize('t, period, after, not_before', [
    (0.0, 5.0, 1, 0), (5.0, 5.0, 2, 1), (5.0 - 5e-9, 5.0, 2, 1), (5.0 + 5e-9, 5.0, 2, 1),
    (4.95, 5.0, 1, 1), (5.05, 5.0, 2, 2), (12.5, 5.0, 3, 3)])
def test_first_replans(t, period, after, not_before):
    assert ls.first_replan_after(t, period) == after
    assert ls.is_after(after * period, t) and not ls.is_after((after - 1) * period, t)
    assert ls.first_replan_not_before(t, period) == not_before
    assert not ls.is_after(t, not_before * period)
    assert ls.is_after(t, (not_before - 1) * period)


def test_the_step_sum_drifts_beyond_a_nanosecond():
    """Why the epsilon is a microsecond: 0.05 s steps summed over 4000 s miss k * 0.05 by
    more than the nanosecond of a stamp (so 1e-9 would put a state "at" t_k after it)."""
    t, drift = 0.0, 0.0
    for i in range(1, 80_001):
        t += 0.05
        drift = max(drift, abs(t - i * 0.05))
    assert 1e-9 < drift < ls.AFTER_EPS_S / 10


def test_planner_schedule_and_simulator_lockstep_agree_on_a_drifting_step_sum():
    """The simulator's clock sums dt = 0.05 s steps (drifting by ~1e-9 s) and publishes at
    10 Hz; whenever the rule says the state just published (at the raw sum ``t``) carries
    replan k's inputs, the planner's ReplanSchedule, fed those stamps as the node feeds them
    (ns-rounded header stamps), must be able to run replan k: else the hold waits for a
    report that cannot come."""
    from usv_planner.schedule import ReplanSchedule

    period, dt, rate = 20.0, 0.05, 10.0
    sched = ReplanSchedule(period, goal=(1.0, 1.0))
    track = [[0.0, 0.0, 1.0, 0.0, 100.0, 20.0, 1.0]]
    t, last_pub, k_next, holds = 0.0, -1, 1, 0
    sched.add_odom(0.0, [0.0] * 6)
    sched.add_tracks(0.0, track)
    first = True
    for _ in range(int(4000 / dt)):
        t += dt
        k = math.floor(t * rate + 1e-9)
        if k <= last_pub:
            continue
        last_pub = k
        stamp = cv.stamp_to_sec(cv.ns_to_stamp(cv.sec_to_ns(t)))
        sched.add_odom(stamp, [0.0] * 6)
        sched.add_tracks(stamp, track)
        if first:  # replan 0 (the first plan, before the lockstep starts)
            assert sched.next_job()[0] == 0
            first = False
        if ls.is_after(t, k_next * period):
            job = sched.next_job()
            assert job is not None and job[0] == k_next, (t, k_next)
            assert ls.first_replan_after(t, period) == k_next + 1
            k_next += 1
            holds += 1
    assert holds == int(4000 / period) - 1


@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 1_000_000_000, 123_456_789_012,
                                1_700_000_000_123_456_789, -1])
def test_one_stamp_conversion(ns):
    """Nanoseconds, stamps and seconds convert one way: a clock's ns reads as its stamp."""
    stamp = cv.ns_to_stamp(ns)
    assert cv.ns_to_sec(ns) == cv.stamp_to_sec(stamp)
    assert cv.stamp_to_ns(cv.sec_to_stamp(cv.ns_to_sec(ns))) == cv.sec_to_ns(cv.ns_to_sec(ns))
    if abs(ns) < 2**52:
        assert cv.sec_to_ns(cv.ns_to_sec(ns)) == ns


def test_sec_to_ns_refuses_non_finite():
    with pytest.raises(cv.ConversionError, match='non-finite'):
        cv.sec_to_ns(math.nan)


def test_replan_report_round_trips_the_planner_keys():
    for published in (True, False):
        status = make_diagnostic_status(
            name='usv_planner: planner', level='OK', message='plan published',
            values={ls.REPLAN_INDEX: 7, ls.REPLAN_TIME_S: 140.0, ls.PLAN_START_S: 139.95,
                    ls.PUBLISHED: published})
        values = {kv.key: kv.value for kv in status.values}
        assert ls.replan_report(values) == (7, published, 139.95)
    assert ls.replan_report({ls.PLAN_START_S: '1.0'}) is None
    assert ls.replan_report({ls.REPLAN_INDEX: 'x'}) is None
